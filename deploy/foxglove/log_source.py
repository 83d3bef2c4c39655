# SPDX-License-Identifier: Apache-2.0
"""A finished (or truncated) run log fed through a :class:`~coloco.deploy.foxglove.scene.SceneBuilder`."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from coloco.bus.envelope import DecodeError
from coloco.bus.log_reader import iter_events, iter_sent
from coloco.bus.messages import decode_message
from coloco.deploy.foxglove.scene import Emission, SceneBuilder
from coloco.deploy.foxglove.setup import SceneSetup, setup_from_scenario
from coloco.deploy.replay import scenario_from_log


def log_setup(path: str | Path, scene_hz: float = 50.0, series_hz: float = 1000.0) -> SceneSetup:
    """The scene setup of the run in ``path`` (from the scenario stored in its metadata)."""
    return setup_from_scenario(scenario_from_log(path), scene_hz, series_hz)


def log_emissions(path: str | Path, setup: SceneSetup) -> Iterator[Emission]:
    """Every Foxglove message of the log's scene: the static scene first, then the messages and run
    events in log order (events before the messages of their tick). A message whose body does not
    decode is skipped, as the run's own readers do."""
    builder = SceneBuilder(setup)
    yield from builder.static()
    events = sorted(iter_events(path), key=lambda e: e.tick)
    k = 0
    for env, _raw, deliveries in iter_sent(path):
        while k < len(events) and events[k].tick <= env.tick:
            yield from builder.on_event(max(events[k].tick, 0), events[k].kind, events[k].detail)
            k += 1
        try:
            message = decode_message(env)
        except DecodeError:
            continue
        yield from builder.on_message(env.key, env.tick, message, env.sender, deliveries)
    for e in events[k:]:
        yield from builder.on_event(max(e.tick, 0), e.kind, e.detail)
    yield from builder.finish()
