# SPDX-License-Identifier: Apache-2.0
"""Replay: feed a component the inputs a log recorded and compare its outputs with the log's.

A fresh instance of the role (built from the scenario stored in the log's metadata) is driven
tick by tick with exactly the deliveries the log says it received — each message's recorded
delivery ticks to that receiver, duplicates included, in the transports' canonical order — and
every message it publishes is compared with what the original instance published at that tick:
same key, same type, and every field within the bound its message type states
(:mod:`coloco.deploy.run.replay_compare`; ``exact``: equal values). Fields that hold wall-clock timings
(each message type's ``WALL_CLOCK`` fields, e.g. ``event_ms``) cannot repeat and are left out. The
first difference is reported with its tick, key, sequence number and field, and every field's largest
deviation over the whole replay with its unit (docs/LOGS.md says what replay promises across machines).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from coloco.bus.envelope import Envelope
from coloco.bus.log_reader import LogReader, iter_sent
from coloco.bus.messages import REGISTRY, decode_message
from coloco.bus.role import Delivery
from coloco.deploy.assemble import build_role
from coloco.deploy.config.scenario import Scenario, parse_scenario
from coloco.deploy.run.replay_compare import DeviationLedger, Projector
from coloco.errors import ConfigError
from coloco.models.lip import InterconnectedLIP

Array = NDArray[np.float64]


def wall_clock_fields(type_name: str) -> frozenset[str]:
    """The fields of message type ``type_name`` that hold wall-clock measurements (never compared)."""
    cls = REGISTRY.get(type_name)
    return cls.WALL_CLOCK if cls is not None else frozenset()


@dataclass
class ReplayResult:
    """Outcome of a replay: how much was compared, the first mismatch, and every field's largest deviation."""

    component: str
    ticks: int
    inputs: int
    outputs_compared: int
    mismatch: str | None = None
    ledger: DeviationLedger = field(default_factory=DeviationLedger)

    @property
    def ok(self) -> bool:
        return self.mismatch is None

    @property
    def verdict(self) -> str:
        """``identical``, ``equal within the solver's accuracy``, or where the behaviour changed."""
        if self.mismatch:
            return f"behaviour changed at {self.mismatch}"
        return "identical" if self.ledger.identical else "equal within the solver's accuracy"


def scenario_from_log(path: str | Path) -> Scenario:
    """The scenario stored in a log's run metadata (written by coloco launch)."""
    path = Path(path)
    reader = LogReader(path)
    for _ in reader.records():
        pass
    meta = reader.metadata.get("coloco.run")
    if not meta or not meta.get("scenario"):
        raise ConfigError(str(path), "metadata", "the log holds no scenario (was it written by coloco launch?)")
    return parse_scenario(yaml.safe_load(meta["scenario"]), f"{path}#scenario")


def bar_projector(scenario: Scenario) -> Projector:
    """For ``Tolerance.modulo == "bars"``: a plan's COP difference without its component along the bars.

    The planner's network keeps every bar's length, so COP shifts in the range of the constraint
    Jacobian's transpose, ``Jᵀ μ`` (opposite shifts of two linked agents along their bar), move no COM:
    the bar forces absorb them. ``J`` is taken at the plan's first predicted state, the point the MPC
    linearised at; the individual baseline plans without bars and keeps the whole difference.
    """
    if scenario.controller == "individual" or scenario.n_agents < 2:
        return lambda _body, diff: diff
    network = InterconnectedLIP(scenario.n_agents, graph=scenario.edges())

    def without_bar_shifts(body: dict[str, Any], diff: Array) -> Array:
        states = np.asarray(body["states"], float)
        J = network.constraint_jacobian(states[0, : 2 * scenario.n_agents])
        D = np.atleast_2d(diff)
        return (D - (D @ J.T) @ np.linalg.solve(J @ J.T, J)).reshape(diff.shape)

    return without_bar_shifts


def replay(path: str | Path, component: str, exact: bool = False) -> ReplayResult:
    """Replay ``component`` (a role name such as ``supervisor`` or ``agent/2``) from the log at ``path``.

    Every field is compared within its message type's bound (``exact``: equal values, solver-work
    counts included); the replay goes on past a value mismatch to report each field's largest
    deviation, and stops where the messages themselves differ (count, key or type).
    """
    path = Path(path)
    scenario = scenario_from_log(path)
    try:
        role = build_role(scenario, component)
    except ValueError as exc:
        raise ConfigError(str(path), "component", str(exc)) from None
    inputs: dict[int, list[tuple[tuple, Envelope, int]]] = defaultdict(list)
    outputs: dict[int, list[Envelope]] = defaultdict(list)
    last_tick = 0
    for env, _raw, fates in iter_sent(path):
        last_tick = max(last_tick, env.tick)
        if env.sender == component:
            outputs[env.tick].append(env)
        for copy, tick in enumerate(fates.get(component, [])):
            inputs[tick].append(((env.tick, env.sender, env.key, env.seq, copy), env, copy))
    ledger = DeviationLedger(exact=exact, projectors={"bars": bar_projector(scenario)})
    result = ReplayResult(component, 0, sum(len(v) for v in inputs.values()), 0, ledger=ledger)
    try:
        for tick in range(last_tick + 1):
            batch = sorted(inputs.pop(tick, []), key=lambda item: item[0])
            inbox = [Delivery(env, decode_message(env), tick, copy) for _, env, copy in batch]
            produced = role.on_tick(tick, inbox)
            recorded = sorted(outputs.pop(tick, []), key=lambda e: (e.key, e.seq))
            mine = sorted(((p.key, i, p) for i, p in enumerate(produced)), key=lambda kp: (kp[0], kp[1]))
            result.ticks = tick + 1
            if len(mine) != len(recorded):
                keys = sorted({p.key for _, _, p in mine} ^ {e.key for e in recorded})
                result.mismatch = (f"tick {tick}: replayed {len(mine)} messages, recorded {len(recorded)} "
                                   f"(keys differing: {', '.join(keys) or 'none, counts differ'})")  # fmt: skip
                break
            structural = _compare_tick(ledger, tick, mine, recorded)
            result.outputs_compared += len(recorded)
            if structural:
                result.mismatch = structural
                break
            if role.finished:
                break
    finally:
        role.close()
    result.mismatch = ledger.first_mismatch or result.mismatch
    return result


def _compare_tick(ledger: DeviationLedger, tick: int, mine: list, recorded: list[Envelope]) -> str | None:
    """Compare one tick's outputs pairwise; return a structural mismatch (key or type), if any."""
    for (key, _, pub), env in zip(mine, recorded, strict=True):
        if key != env.key or env.type != pub.message.TYPE:
            return f"tick {tick}: replayed {key} ({pub.message.TYPE}), recorded {env.key} ({env.type})"
        ledger.compare(env.type, env.body, pub.message.to_body(), tick, f"{env.key}#{env.seq}")
    return None
