# SPDX-License-Identifier: Apache-2.0
"""Runs rebuilt from their MCAP log alone: reduced order (``truth/world``, ``event/*``) and full
order (``diag/agent/*``, ``cmd/agent/*``, ``truth/full``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from coloco.deploy.run.fullorder import FullOrderRecord

from coloco.bus.envelope import DecodeError
from coloco.bus.log_reader import iter_sent
from coloco.bus.messages import decode_message
from coloco.bus.protocol import (
    STATUS_WORLD,
    TRUTH_FULL,
    TRUTH_WORLD,
    AgentDiagnostics,
    FullTruth,
    PlannerEvent,
    TorqueCommand,
    WorldStatus,
    WorldTruth,
)
from coloco.deploy import assemble
from coloco.deploy.assemble import timing
from coloco.deploy.config.scenario import Scenario
from coloco.models.timing import TICK_S
from coloco.simhost.lip_record import PlanEvent, ReducedRecord

Array = NDArray[np.float64]


def _decoded(path: str | Path, keys: list[str]):
    """(envelope, message) of the logged messages on ``keys``; a message whose body does not
    decode (which a sender should never have published) is skipped, not fatal."""
    for env, _raw, _fates in iter_sent(path, keys=keys):
        try:
            yield env, decode_message(env)
        except DecodeError:
            continue


def record_from_log(path: str | Path, scenario: Scenario, planner: str | None = None) -> ReducedRecord:
    """The run's :class:`ReducedRecord` from the log: the world's ground truth per tick and the
    events of ``planner`` (default: ``supervisor``, or ``agent/1`` in the homogeneous deployment)."""
    planner = planner or ("supervisor" if scenario.deployment == "leader" else "agent/1")
    record = ReducedRecord(dt=1e-3, states=[assemble.initial_state(scenario)], outcome="incomplete log")
    expected = 1
    for env, msg in _decoded(path, [TRUTH_WORLD, STATUS_WORLD, f"event/{planner}"]):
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


def fullorder_from_log(path: str | Path, scenario: Scenario) -> tuple[FullOrderRecord, Array, list[str | None], int]:
    """A full-order run rebuilt from its log: the per-tick record (from ``diag/agent/*`` and
    ``truth/full``), each agent's last measured model COM (N, 2), fall reasons, domains walked.

    An agent's first diagnostic is sent at tick 1 (its first state arrives one tick after the world's
    first step); the ticks before hold its first measured and desired COM, not zeros (a zero row
    read as a COM at the origin: a spurious 1 m sample in the COM paths and the tracking RMS).
    """
    from coloco.deploy.run.fullorder import FullOrderRecord  # PyBullet only where needed

    n = scenario.n_agents
    diags: list[tuple[int, AgentDiagnostics]] = []
    truths: list[FullTruth] = []
    outcome = "incomplete log"
    for env, msg in _decoded(path, ["diag/agent/*", TRUTH_FULL, STATUS_WORLD]):
        if isinstance(msg, AgentDiagnostics):
            diags.append((env.tick, msg))
        elif isinstance(msg, FullTruth):
            truths.append(msg)
        elif isinstance(msg, WorldStatus):
            outcome = msg.outcome
    # Every array is indexed by the lockstep tick at which the message was sent.
    T = max([len(truths)] + [t + 1 for t, _ in diags])
    n_bars = len(truths[0].bar_forces) // 6 if truths else 0
    record = FullOrderRecord.allocate(T, n, n_bars, 1e-3)
    final = np.full((n, 2), np.nan)
    first = np.full(n, T)  # each agent's first tick with a diagnostic
    for tick, m in diags:
        record.store(tick, m.agent - 1, m, m.com, m.com_ref)
        final[m.agent - 1] = m.com[:2]
        first[m.agent - 1] = min(first[m.agent - 1], tick)
    for i, k in enumerate(first):  # before its first state arrives (tick 0) an agent stands at its first COM
        if 0 < k < T:
            record.com[:k, i] = record.com[k, i]
            record.com_ref[:k, i] = record.com_ref[k, i]
    for tau_env, m in _decoded(path, ["cmd/agent/*"]):
        if isinstance(m, TorqueCommand):
            record.tau[tau_env.tick, m.agent - 1] = m.tau
    fell: list[str | None] = [None] * n
    for m in truths:
        if m.tick - 1 < T:
            record.t[m.tick - 1] = (m.tick - 1) * TICK_S
            if n_bars:
                record.bar_forces[m.tick - 1] = np.asarray(m.bar_forces).reshape(n_bars, 2, 3)
        for i, f in enumerate(m.fallen):
            if f and fell[i] is None:
                fell[i] = f"fell by t = {m.t:.3f} s"
    record.ticks = T
    record.outcome = outcome
    return record.trimmed(), final, fell, -(-len(truths) // timing(scenario).ticks_per_domain)
