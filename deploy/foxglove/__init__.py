# SPDX-License-Identifier: Apache-2.0
"""coloco runs in Foxglove's own schemas (``foxglove.SceneUpdate``, ``foxglove.FrameTransforms``,
``foxglove.Log``, JSON numeric series): the scene builder, MCAP export, the WebSocket view and the layout.

- :mod:`~coloco.deploy.foxglove.scene` — :class:`SceneBuilder`: one logged message in, Foxglove messages out.
- :mod:`~coloco.deploy.foxglove.log_source` — a finished run log fed through the builder, in time order.
- :mod:`~coloco.deploy.foxglove.sink` — emissions onto the channels of a ``foxglove.Context``.
- :mod:`~coloco.deploy.foxglove.export` / :mod:`~coloco.deploy.foxglove.view` — ``coloco export --format
  foxglove`` and ``coloco view``.
- :mod:`~coloco.deploy.foxglove.layout` — the shipped ``layout.json``.

docs/LOGS.md ("Viewing a run in Foxglove") lists every topic.
"""
