# SPDX-License-Identifier: Apache-2.0
"""What a reduced-order run produced, and the figures of merit computed from it.

Every way of running a reduced-order scenario (in one loop, over the in-memory bus, as
processes over Zenoh) fills a :class:`ReducedRecord`; :func:`summarize` turns it into the run's
``summary.json`` with the same criteria everywhere.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from coloco.deploy import assemble
from coloco.deploy.config.scenario import Scenario
from coloco.models.support import distance_outside
from coloco.simhost.lip_record import ReducedRecord
from coloco.stats import summary_stats

Array = NDArray[np.float64]


def summarize(scenario: Scenario, record: ReducedRecord) -> dict[str, Any]:
    """The run summary: convergence, constraint drift, COP violation, MPC timing and failures."""
    team = assemble.team(scenario)
    n = scenario.n_agents
    X, U, L = record.arrays()
    finite = bool(np.all(np.isfinite(X)))
    r_end = X[-1, : 2 * n].reshape(n, 2)
    final = np.linalg.norm(r_end - team.targets(), axis=1)
    R = X[:, : 2 * n].reshape(len(X), n, 2)
    drift = bar_drift(R, scenario.edges()) if finite else float("inf")
    ticks_per_sample = round(scenario.gait.sample_time / record.dt)
    sched = team.schedule
    violation = 0.0
    for k in range(0, len(U), ticks_per_sample):
        dom = sched.domain(k // ticks_per_sample)
        u = U[k].reshape(n, 2)
        for i, agent in enumerate(team.agents):
            V, active = agent.support(dom)
            violation = max(violation, distance_outside(u[i], V[active]))
    solved = [e for e in record.events if e.status == "solved"]
    converged = finite and record.outcome == "completed" and bool(np.all(final <= scenario.tolerance_m))
    return {
        "scenario": scenario.name,
        "n_agents": n,
        "controller": scenario.controller,
        "deployment": scenario.deployment,
        "converged": converged,
        "outcome": record.outcome,
        "tolerance_m": scenario.tolerance_m,
        "final_error_m": [float(e) for e in final],
        "targets": team.targets().tolist(),
        "final_com": r_end.tolist(),
        "max_constraint_drift": drift,
        "max_cop_violation_m": float(violation),
        "max_abs_multiplier": float(np.max(np.abs(L))) if L.size else 0.0,
        "event_ms": summary_stats([e.event_ms for e in solved]),
        "solve_ms": summary_stats([e.solve_ms for e in solved]),
        "events": len(record.events),
        "qp_failures": len(record.events) - len(solved),
        "simulated_s": (len(X) - 1) * record.dt,
    }


def bar_drift(R: Array, edges: tuple[tuple[int, int], ...]) -> float:
    """Largest change (m²) of any bar's squared length ‖r_a − r_b‖² from its first value, over positions
    R (T, N, 2) m and 0-based edges (a, b)."""
    heads, tails = [a for a, _ in edges], [b for _, b in edges]
    sq = np.sum((R[:, heads] - R[:, tails]) ** 2, axis=-1)  # ‖e_k‖² per tick (T, edges)
    return float(np.max(np.abs(sq - sq[0]))) if sq.size else 0.0


def write_trajectory_csv(path: Path, scenario: Scenario, record: ReducedRecord) -> None:
    """One row per tick: time, every agent's COM position/velocity and COP, every λ."""
    X, U, L = record.arrays()
    n = scenario.n_agents
    head = ["t_s"]
    head += [f"r{i + 1}_{c}" for i in range(n) for c in "xy"]
    head += [f"v{i + 1}_{c}" for i in range(n) for c in "xy"]
    head += [f"u{i + 1}_{c}" for i in range(n) for c in "xy"]
    head += [f"lambda{a + 1}{b + 1}" for a, b in scenario.edges()]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        for k in range(len(U)):
            w.writerow([f"{k * record.dt:.3f}", *(f"{v:.9g}" for v in X[k]), *(f"{v:.9g}" for v in U[k]),
                        *(f"{v:.9g}" for v in L[k])])  # fmt: skip


def write_summary(path: Path, summary: dict[str, Any]) -> None:
    path.write_text(json.dumps(summary, indent=2) + "\n")
