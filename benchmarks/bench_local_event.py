# SPDX-License-Identifier: Apache-2.0
"""Where a one-step-delay agent's event goes, inside a closed-loop walk.

The chain of ``bench_distributed.py`` (1 m apart, in phase, 24 domains) walks against the reduced-order world
with :class:`DelayedTeam`; every agent's event (``DelayedAgentPlanner.plan``) is split by timing its local QP's
``solve`` call (wall clock, per call) into

- planner math: the own and the neighbours' shifted predictions, the bar forces, the agreement terms;
- QP fill + extraction: writing the event's values into the fixed-pattern QP and reading the plan back;
- PIQP: its ``update`` and ``solve`` (``LocalPlan.solve_ms``).

Medians over every agent and event, ms; nothing is asserted.

    python benchmarks/bench_local_event.py [--sizes 2 16]
"""

from __future__ import annotations

import argparse
import gc
import os
import platform
import time
from collections.abc import Callable

import numpy as np
from bench_distributed import chain

from coloco.simhost.lip_world import LIPWorld
from coloco.supervisor.direct_loop import run_closed_loop
from coloco.supervisor.distributed import DelayedTeam
from coloco.supervisor.local_qp import LocalPlan
from coloco.supervisor.mpc import Plan


def timed_solve(solve: Callable[..., LocalPlan], qp_ms: list[float], piqp_ms: list[float]) -> Callable[..., LocalPlan]:
    """``solve`` that appends its own wall time and PIQP's (ms) to the lists."""

    def wrapped(*args, **kwargs) -> LocalPlan:
        t0 = time.perf_counter()
        plan = solve(*args, **kwargs)
        qp_ms.append((time.perf_counter() - t0) * 1e3)
        piqp_ms.append(plan.solve_ms)
        return plan

    return wrapped


class EventTimes:
    """The team planner of one walk, collecting every agent's event time (ms)."""

    def __init__(self, team: DelayedTeam) -> None:
        self.team = team
        self.event_samples = team.event_samples
        self.event_ms: list[float] = []

    def solve(self, sample: int, x: np.ndarray, u_prev: np.ndarray) -> Plan:
        plan = self.team.solve(sample, x, u_prev)
        self.event_ms += self.team.agent_event_ms.tolist()
        return plan


def measure(n: int) -> dict[str, float]:
    model, gaits, x0 = chain(n, alternate=False)
    team = DelayedTeam(model, gaits)
    qp_ms: list[float] = []
    piqp_ms: list[float] = []
    for agent in team.agents:
        agent.qp.solve = timed_solve(agent.qp.solve, qp_ms, piqp_ms)  # type: ignore[method-assign]
    timed = EventTimes(team)
    gc.disable()
    try:
        run_closed_loop(timed, LIPWorld(model, x0), gaits)
    finally:
        gc.enable()
    event, qp, piqp = (float(np.median(v)) for v in (timed.event_ms, qp_ms, piqp_ms))
    return {"event": event, "planner": event - qp, "fill": qp - piqp, "piqp": piqp}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[2, 16])
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}; load average {os.getloadavg()[0]:.2f}")  # fmt: skip
    print(f"{'N':>3} | {'event':>7} | {'planner math':>12} | {'QP fill + extraction':>20} | "
          f"{'PIQP update + solve':>19}")  # fmt: skip
    for n in args.sizes:
        r = measure(n)
        print(f"{n:>3} | {r['event']:7.3f} | {r['planner']:12.3f} | {r['fill']:20.3f} | {r['piqp']:19.3f}", flush=True)


if __name__ == "__main__":
    main()
