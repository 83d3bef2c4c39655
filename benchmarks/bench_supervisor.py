# SPDX-License-Identifier: Apache-2.0
"""Supervisory MPC timing: the whole event step (linearise + build + solve) and the solve alone.

For each team size N a reduced-order walk is simulated once to collect realistic event states
(every domain start of a 24-domain walk, agents 1 m apart, every other agent out of phase so
the bars are loaded); then every event is re-solved ``--repeat`` times on a fresh planner,
in walk order (so the in-place update path is what is timed, as in a run). Prints medians,
p99 and the ratio to the paper's figures (qpSWIFT, i7-10750H, solve only: 0.35 ms for N = 2,
0.59 ms for N = 3), and the time per decision variable to show how the cost grows with N.

    python benchmarks/bench_supervisor.py [--sizes 2 3 4 8 16] [--repeat 10] [--json out.json]
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import time

import numpy as np

from coloco.deploy.config.scenario import AgentSpec, Scenario
from coloco.deploy.run.reduced import run_reduced

PAPER_SOLVE_MS = {2: 0.35, 3: 0.59}


def chain(n: int, domains: int = 24) -> Scenario:
    agents = tuple(AgentSpec(start=(0.0, float(i)), phase=i % 2) for i in range(n))
    return Scenario(name=f"bench-n{n}", agents=agents, step=(0.05, 0.0), domains=domains)


def event_inputs(scenario: Scenario) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """(sample, x, u_prev) at every event of one simulated walk."""
    record = run_reduced(scenario)
    X, U, _ = record.arrays()
    ticks = round(scenario.gait.sample_time / record.dt)
    out = []
    for e in record.events:
        tick = e.sample * ticks
        u_prev = U[tick - 1] if tick > 0 else X[0, : 2 * scenario.n_agents]
        out.append((e.sample, X[tick], u_prev))
    return out


def measure(scenario: Scenario, repeat: int) -> dict:
    inputs = event_inputs(scenario)
    events, solves, cpu = [], [], []
    planner = scenario.planner()
    gc.disable()
    try:
        for _ in range(repeat):
            for sample, x, u_prev in inputs:
                c0 = time.process_time()
                plan = planner.solve(sample, x, u_prev)
                cpu.append((time.process_time() - c0) * 1e3)
                events.append(plan.event_ms)
                solves.append(plan.solve_ms)
    finally:
        gc.enable()
    return {
        "n_agents": scenario.n_agents,
        "variables": planner.n_variables,
        "samples": len(events),
        "event_ms": {"median": float(np.median(events)), "p99": float(np.percentile(events, 99))},
        "solve_ms": {"median": float(np.median(solves)), "p99": float(np.percentile(solves, 99))},
        "event_cpu_ms_median": float(np.median(cpu)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[2, 3, 4, 8, 16])
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}; load average {os.getloadavg()[0]:.2f}")  # fmt: skip
    print(f"{'N':>3} {'vars':>5} {'event med':>10} {'event p99':>10} {'solve med':>10} {'solve p99':>10} "
          f"{'µs/var':>7} {'paper':>6} {'event/paper':>11}")  # fmt: skip
    rows = []
    for n in args.sizes:
        r = measure(chain(n), args.repeat)
        rows.append(r)
        paper = PAPER_SOLVE_MS.get(n)
        ratio = f"{r['event_ms']['median'] / paper:11.2f}" if paper else f"{'-':>11}"
        print(f"{n:>3} {r['variables']:>5} {r['event_ms']['median']:>10.3f} {r['event_ms']['p99']:>10.3f} "
              f"{r['solve_ms']['median']:>10.3f} {r['solve_ms']['p99']:>10.3f} "
              f"{1e3 * r['event_ms']['median'] / r['variables']:>7.2f} {paper or '-':>6} {ratio}")  # fmt: skip
    base = rows[0]
    print("growth vs the smallest N (event median ratio / variable ratio; ≤ 1 means at most linear):")
    for r in rows[1:]:
        t_ratio = r["event_ms"]["median"] / base["event_ms"]["median"]
        v_ratio = r["variables"] / base["variables"]
        print(f"  N = {r['n_agents']:>2}: time ×{t_ratio:.2f}, variables ×{v_ratio:.2f} → {t_ratio / v_ratio:.2f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
