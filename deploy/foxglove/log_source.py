# SPDX-License-Identifier: Apache-2.0
"""A finished (or truncated) run log fed through a :class:`~coloco.deploy.foxglove.scene.SceneBuilder`."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

from mcap.records import Metadata

from coloco.bus.log_layout import RUN_METADATA
from coloco.bus.log_reader import LogEvent, LogReader, iter_events, iter_sent
from coloco.deploy.foxglove.scene import Emission, SceneBuilder
from coloco.deploy.foxglove.setup import SceneSetup, setup_from_scenario
from coloco.deploy.replay import scenario_from_log


def log_setup(path: str | Path, scene_hz: float = 50.0, series_hz: float = 1000.0) -> SceneSetup:
    """The scene setup of the run in ``path`` (from the scenario stored in its metadata)."""
    return setup_from_scenario(scenario_from_log(path), scene_hz, series_hz)


def run_failure(path: str | Path) -> LogEvent | None:
    """The run's failure (a role that died or was killed, a timeout…) from the ``summary.json`` that
    ``coloco launch`` wrote beside the log, if it is there and names the same run; the log itself
    does not record it."""
    path = Path(path)
    try:
        summary = json.loads((path.parent / "summary.json").read_text(encoding="utf-8"))
        run_id = _run_id(path)
    except (OSError, ValueError):
        return None
    failure = summary.get("failure") if isinstance(summary, dict) else None
    if not isinstance(failure, dict) or summary.get("run_id") != run_id or run_id is None:
        return None
    tick = failure.get("tick")
    return LogEvent(tick if isinstance(tick, int) else 0, "failure", 0,
                    {k: str(failure.get(k, "")) for k in ("role", "reason")})


def _run_id(path: Path) -> str | None:
    """The run id in the log's ``coloco.run`` metadata (written first), or None."""
    for record in LogReader(path).records():
        if isinstance(record, Metadata) and record.name == RUN_METADATA:
            return record.metadata.get("run_id")
    return None


def log_emissions(path: str | Path, setup: SceneSetup) -> Iterator[Emission]:
    """Every Foxglove message of the log's scene: the static scene first, then the messages and run
    events in log order (events before the messages of their tick; a run failure from the launcher's
    ``summary.json`` counts as an event). A message whose body does not decode is skipped, as the
    run's own readers do."""
    builder = SceneBuilder(setup)
    yield from builder.static()
    events = list(iter_events(path))
    failure = run_failure(path)
    if failure is not None:
        events.append(failure)
    events.sort(key=lambda e: e.tick)
    k = 0
    for env, _raw, deliveries in iter_sent(path):
        while k < len(events) and events[k].tick <= env.tick:
            yield from builder.on_event(max(events[k].tick, 0), events[k].kind, events[k].detail)
            k += 1
        yield from builder.on_envelope(env, deliveries)
    for e in events[k:]:
        yield from builder.on_event(max(e.tick, 0), e.kind, e.detail)
    yield from builder.finish()
