# SPDX-License-Identifier: Apache-2.0
"""A reduced-order run rebuilt from its MCAP log alone (``truth/world`` and ``event/*``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from coloco.bus.log_reader import iter_sent
from coloco.bus.messages import decode_message
from coloco.bus.protocol import STATUS_WORLD, TRUTH_WORLD, PlannerEvent, WorldStatus, WorldTruth
from coloco.deploy.scenario import Scenario
from coloco.deploy.trajectory import PlanEvent, ReducedRecord


def record_from_log(path: str | Path, scenario: Scenario, planner: str | None = None) -> ReducedRecord:
    """The run's :class:`ReducedRecord` from the log: the world's ground truth per tick and the
    events of ``planner`` (default: ``supervisor``, or ``agent/1`` in the homogeneous deployment)."""
    planner = planner or ("supervisor" if scenario.deployment == "leader" else "agent/1")
    record = ReducedRecord(dt=1e-3, states=[scenario.initial_state()], outcome="incomplete log")
    expected = 1
    for env, _raw, _fates in iter_sent(path, keys=[TRUTH_WORLD, STATUS_WORLD, f"event/{planner}"]):
        msg = decode_message(env)
        if isinstance(msg, WorldTruth):
            if msg.tick != expected:
                raise ValueError(f"{path}: truth/world jumps from tick {expected - 1} to {msg.tick}")
            expected += 1
            record.states.append(np.asarray(msg.x, float))
            record.cops.append(np.asarray(msg.cops, float))
            record.multipliers.append(np.asarray(msg.multipliers, float))
        elif isinstance(msg, PlannerEvent):
            record.events.append(PlanEvent(msg.sample, env.tick, msg.status, msg.event_ms, msg.solve_ms))
        elif isinstance(msg, WorldStatus):
            record.outcome = msg.outcome
    return record
