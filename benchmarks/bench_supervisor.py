# SPDX-License-Identifier: Apache-2.0
"""Supervisory MPC timing: the whole event step (linearise + build + solve) and the solve alone.

For each team size N a reduced-order walk is simulated once (24 domains, agents 1 m apart,
every other agent out of phase so the bars are loaded): its own events' median is the **in-run**
figure (one event per domain between 320 ms of simulation, caches cold, as ``event_ms`` in a
run's summary.json). Then every event is re-solved ``--repeat`` times on a fresh planner, in walk
order (the in-place update path, as in a run): the **hot loop** figures (with several formulations,
one planner each on the first one's events, interleaved event by event so that the shared machine's
load falls on each alike; "cpu" = the process's CPU time of the event). Prints medians, p99 and
the ratio to the paper's figures (qpSWIFT, i7-10750H, solve only: 0.35 ms for N = 2, 0.59 ms for
N = 3), and the time per decision variable to show how the cost grows with N.

``--formulations`` measures the QP formulations side by side (``mpc.formulation``: ``dense``, the
default, and ``banded``, λ as stage variables; docs/SUPERVISOR.md), each on its own walk, and prints
their in-run and hot medians with the ratio banded / dense. ``--json`` writes the figures;
``--baseline`` reads such a file (e.g. written before a change) and prints its in-run and hot-loop
event medians beside this run's.

    python benchmarks/bench_supervisor.py [--sizes 2 3 4 8 16] [--repeat 10] [--formulations dense banded]
        [--json out.json] [--baseline before.json]
"""

from __future__ import annotations

from coloco.blas_threads import single_threaded_blas

single_threaded_blas()  # as the coloco command does: before numpy is imported

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import gc  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from coloco.deploy import assemble  # noqa: E402
from coloco.deploy.config.scenario import AgentSpec, Scenario  # noqa: E402
from coloco.deploy.run.reduced import run_reduced  # noqa: E402

PAPER_SOLVE_MS = {2: 0.35, 3: 0.59}


def chain(n: int, domains: int = 24, formulation: str = "dense") -> Scenario:
    agents = tuple(AgentSpec(start=(0.0, float(i)), phase=i % 2) for i in range(n))
    s = Scenario(name=f"bench-n{n}", agents=agents, step=(0.05, 0.0), domains=domains)
    return dataclasses.replace(s, mpc=dataclasses.replace(s.mpc, formulation=formulation))


def event_inputs(scenario: Scenario) -> tuple[list[tuple[int, np.ndarray, np.ndarray]], list[float]]:
    """(sample, x, u_prev) at every event of one simulated walk, and the walk's own event times (ms)."""
    record = run_reduced(scenario)
    X, U, _ = record.arrays()
    ticks = round(scenario.gait.sample_time / record.dt)
    out = []
    for e in record.events:
        tick = e.sample * ticks
        u_prev = U[tick - 1] if tick > 0 else X[0, : 2 * scenario.n_agents]
        out.append((e.sample, X[tick], u_prev))
    return out, [e.event_ms for e in record.events if e.status == "solved"]


def measure(n: int, formulations: list[str], repeat: int) -> list[dict]:
    """Each formulation's in-run figures (its own walk), then the hot loop: the first walk's events re-solved
    ``repeat`` times by one fresh planner per formulation, interleaved event by event so that the shared
    machine's load falls on every formulation alike."""
    scenarios = [chain(n, formulation=f) for f in formulations]
    walks = [event_inputs(s) for s in scenarios]
    inputs = walks[0][0]
    planners = [assemble.planner(s) for s in scenarios]
    events: list[list[float]] = [[] for _ in planners]
    solves: list[list[float]] = [[] for _ in planners]
    cpu: list[list[float]] = [[] for _ in planners]
    gc.disable()
    try:
        for _ in range(repeat):
            for sample, x, u_prev in inputs:
                for k, planner in enumerate(planners):
                    c0 = time.process_time()
                    plan = planner.solve(sample, x, u_prev)
                    cpu[k].append((time.process_time() - c0) * 1e3)
                    events[k].append(plan.event_ms)
                    solves[k].append(plan.solve_ms)
    finally:
        gc.enable()

    def stats(v: list[float]) -> dict:
        return {"median": float(np.median(v)), "p99": float(np.percentile(v, 99))}

    return [{
        "n_agents": n,
        "formulation": s.mpc.formulation,
        "variables": planner.n_variables,
        "samples": len(events[k]),
        "in_run_event_ms": stats(walks[k][1]),
        "event_ms": stats(events[k]),
        "solve_ms": stats(solves[k]),
        "event_cpu_ms_median": float(np.median(cpu[k])),
    } for k, (s, planner) in enumerate(zip(scenarios, planners, strict=True))]  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[2, 3, 4, 8, 16])
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--formulations", nargs="+", default=["dense", "banded"], choices=["dense", "banded"])
    ap.add_argument("--json", default=None, help="also write the figures to this JSON file")
    ap.add_argument("--baseline", default=None, help="a --json file of an earlier run to print beside this one")
    args = ap.parse_args()
    before = {}
    if args.baseline:
        with open(args.baseline) as fh:
            before = {(r["n_agents"], r.get("formulation", "dense")): r for r in json.load(fh)}
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}; load average {os.getloadavg()[0]:.2f}")  # fmt: skip
    print(f"{'N':>3} {'form':>6} {'vars':>5} {'in-run med':>10} {'event med':>10} {'event p99':>10} {'solve med':>10} "
          f"{'solve p99':>10} {'µs/var':>7} {'paper':>6} {'event/paper':>11}")  # fmt: skip
    rows = []
    for n in args.sizes:
        for r in measure(n, args.formulations, args.repeat):
            rows.append(r)
            form = r["formulation"]
            paper = PAPER_SOLVE_MS.get(n)
            ratio = f"{r['event_ms']['median'] / paper:11.2f}" if paper else f"{'-':>11}"
            print(f"{n:>3} {form:>6} {r['variables']:>5} {r['in_run_event_ms']['median']:>10.3f} "
                  f"{r['event_ms']['median']:>10.3f} {r['event_ms']['p99']:>10.3f} "
                  f"{r['solve_ms']['median']:>10.3f} {r['solve_ms']['p99']:>10.3f} "
                  f"{1e3 * r['event_ms']['median'] / r['variables']:>7.2f} {paper or '-':>6} {ratio}",
                  flush=True)  # fmt: skip
    by = {(r["n_agents"], r["formulation"]): r for r in rows}
    if len(args.formulations) == 2:
        print("banded beside dense (event medians, ms; in-run = each walk's own events, hot = re-solved in a loop):")
        print(f"{'N':>3} {'in-run dense':>12} {'in-run banded':>13} {'b/d':>5} "
              f"{'hot dense':>9} {'hot banded':>10} {'b/d':>5} {'solve dense':>11} {'solve banded':>12} "
              f"{'cpu dense':>9} {'cpu banded':>10}")  # fmt: skip
        for n in args.sizes:
            d, b = by[(n, "dense")], by[(n, "banded")]
            idn, ibn = d["in_run_event_ms"]["median"], b["in_run_event_ms"]["median"]
            hd, hb = d["event_ms"]["median"], b["event_ms"]["median"]
            print(f"{n:>3} {idn:>12.3f} {ibn:>13.3f} {ibn / idn:>5.2f} {hd:>9.3f} {hb:>10.3f} {hb / hd:>5.2f} "
                  f"{d['solve_ms']['median']:>11.3f} {b['solve_ms']['median']:>12.3f} "
                  f"{d['event_cpu_ms_median']:>9.3f} {b['event_cpu_ms_median']:>10.3f}")  # fmt: skip
    if before:
        print("before → after (event medians, ms; in-run = the walk's own events, hot = re-solved in a loop):")
        print(f"{'N':>3} {'form':>6} {'in-run before':>13} {'in-run after':>12} {'×':>5} "
              f"{'hot before':>10} {'hot after':>9} {'×':>5}")  # fmt: skip
        for r in rows:
            b = before.get((r["n_agents"], r["formulation"]))
            if b is None or "in_run_event_ms" not in b:
                continue
            ib, ia = b["in_run_event_ms"]["median"], r["in_run_event_ms"]["median"]
            hb, ha = b["event_ms"]["median"], r["event_ms"]["median"]
            print(f"{r['n_agents']:>3} {r['formulation']:>6} {ib:>13.3f} {ia:>12.3f} {ib / ia:>5.2f} "
                  f"{hb:>10.3f} {ha:>9.3f} {hb / ha:>5.2f}")  # fmt: skip
    print("growth vs the smallest N (event median ratio / variable ratio; ≤ 1 means at most linear):")
    for form in args.formulations:
        series = [r for r in rows if r["formulation"] == form]
        base = series[0]
        for r in series[1:]:
            t_ratio = r["event_ms"]["median"] / base["event_ms"]["median"]
            v_ratio = r["variables"] / base["variables"]
            print(f"  {form:>6} N = {r['n_agents']:>2}: time ×{t_ratio:.2f}, variables ×{v_ratio:.2f} "
                  f"→ {t_ratio / v_ratio:.2f}")  # fmt: skip
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
