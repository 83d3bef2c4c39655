# SPDX-License-Identifier: Apache-2.0
"""A team planner in closed loop against the reduced-order world, in one process, without any bus.

The idealised loop of the paper (``coloco reduced --direct`` does the same from a scenario): at every
event sample (a domain start; every ``planner.event_samples`` samples if the planner has that attribute, as
the one-step-delay driver does) the planner plans from the exact network state; the COPs of the plan
are applied sample by sample (zero-order hold) to :class:`~coloco.simhost.lip_world.LIPWorld`, the
interconnected LIP network integrated with RK4 at ``dt``. Any planner with the
:class:`~coloco.supervisor.mpc.SupervisoryMPC` call shape ``solve(sample, x, u_prev) -> Plan`` fits:
the centralised MPC, or the distributed drivers (``supervisor/distributed.py``, ``supervisor/admm.py``),
whose plan holds every agent's own COPs. Takes plain values: the team's walk and a world.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from coloco.models.gait import TeamGait
from coloco.models.lip import CoincidentNeighboursError
from coloco.simhost.lip_world import LIPWorld
from coloco.supervisor.mpc import Plan, PlanningError

Array = NDArray[np.float64]
#: Any |r| beyond this (m) counts as divergence.
DIVERGENCE_M = 100.0


class TeamPlanner(Protocol):
    def solve(self, sample: int, x: Array, u_prev: Array) -> Plan: ...


@dataclass
class LoopResult:
    """What a closed-loop run did.

    Attributes:
        states: network state at every sample (n_samples + 1, 4N).
        final_error_m: ‖r_i − target_i‖ per agent at the end (m).
        outcome: ``completed``, or why the run stopped.
        failures: event samples whose planning failed (the previous plan was kept).
        event_ms: the planner's ``event_ms`` per solved event.
        max_abs_multiplier: largest |λ| (N/m) the world produced at the sample starts.
        constraint_drift: max_k |‖e_k‖² − c_k| at the end (m²).
    """

    states: list[Array] = field(default_factory=list)
    final_error_m: Array = field(default_factory=lambda: np.zeros(0))
    outcome: str = "completed"
    failures: list[int] = field(default_factory=list)
    event_ms: list[float] = field(default_factory=list)
    max_abs_multiplier: float = 0.0
    constraint_drift: float = 0.0

    @property
    def max_error_m(self) -> float:
        return float(np.max(self.final_error_m)) if self.final_error_m.size else float("inf")


def run_closed_loop(planner: TeamPlanner, world: LIPWorld, team: TeamGait, n_domains: int | None = None) -> LoopResult:
    """Run ``n_domains`` domains (default: the walk's m_d) of ``planner`` against ``world``."""
    sched = team.schedule
    n = team.n_agents
    n_g = sched.samples_per_domain
    every = int(getattr(planner, "event_samples", n_g))  # a planner may plan more often than per domain
    ticks = round(sched.sample_time / world.dt)
    total = (n_domains if n_domains is not None else sched.n_domains) * n_g
    out = LoopResult(states=[world.x.copy()])
    u_prev = world.x[: 2 * n].copy()  # COP under the COM: no horizontal force
    plan: Plan | None = None
    for k in range(total):
        if k % every == 0:
            try:
                plan = planner.solve(k, world.x.copy(), u_prev)
                out.event_ms.append(plan.event_ms)
            except PlanningError:
                out.failures.append(k)
        u = plan.cops[k - plan.sample].copy() if plan is not None and 0 <= k - plan.sample < plan.horizon else u_prev
        try:
            out.max_abs_multiplier = max(out.max_abs_multiplier, float(np.max(np.abs(world.multipliers(u)))))
            for _ in range(ticks):
                world.step(u)
        except (CoincidentNeighboursError, np.linalg.LinAlgError) as exc:
            out.outcome = f"singular network at t = {world.time:.3f} s: {exc}"
            break
        out.states.append(world.x.copy())
        if not np.all(np.isfinite(world.x)) or np.max(np.abs(world.x[: 2 * n])) > DIVERGENCE_M:
            out.outcome = f"diverged at t = {world.time:.3f} s"
            break
        u_prev = u
    r_end = world.x[: 2 * n].reshape(n, 2)
    out.final_error_m = np.linalg.norm(r_end - team.targets(), axis=1)
    out.constraint_drift = world.constraint_drift() if np.all(np.isfinite(world.x)) else float("inf")
    return out
