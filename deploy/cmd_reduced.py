# SPDX-License-Identifier: Apache-2.0
"""``coloco reduced SCENARIO --out DIR``: the reduced-order closed loop, with summary and plots."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from coloco.deploy.plots import plot_paths
from coloco.deploy.reduced import run_reduced, run_reduced_bus
from coloco.deploy.scenario import load_scenario
from coloco.deploy.trajectory import summarize, write_summary, write_trajectory_csv
from coloco.outputs import check_out_dir
from coloco.stats import median_p99


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "reduced",
        help="run the supervisory MPC against the interconnected LIP network (one process)",
        description="Reduced-order closed loop: event-based supervisory MPC against the nonlinear "
        "interconnected LIP dynamics (RK4, 1 ms), in one process. Writes summary.json, trajectory.csv and plots.",
    )
    p.add_argument("scenario", type=Path, help="scenario YAML file")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: runs/<scenario name>)")
    p.add_argument("--direct", action="store_true",
                   help="the paper's idealised loop with no communication (default: the launch roles over an "
                   "in-memory bus with ideal links)")  # fmt: skip
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    out = check_out_dir(args.out or Path("runs") / scenario.name)
    out.mkdir(parents=True, exist_ok=True)
    wall0 = time.perf_counter()

    def progress(done: int, total: int) -> None:
        if not args.quiet:
            print(f"\r{scenario.name}: domain {done}/{total}", end="", file=sys.stderr, flush=True)

    record = run_reduced(scenario, progress=progress) if args.direct else run_reduced_bus(scenario)
    if not args.quiet:
        print(file=sys.stderr)
    summary = summarize(scenario, record)
    summary["wall_s"] = time.perf_counter() - wall0
    write_summary(out / "summary.json", summary)
    write_trajectory_csv(out / "trajectory.csv", scenario, record)
    if not args.no_plots:
        plot_paths(scenario, record, out)
    print(format_summary(summary, out))
    return 0 if summary["converged"] else 1


def format_summary(s: dict, out: Path) -> str:
    """A short human summary of a reduced-order run."""
    errs = ", ".join(f"{e * 1000:.1f}" for e in s["final_error_m"])
    ev, so = s["event_ms"], s["solve_ms"]
    timing = f"event {median_p99(ev)} ms median / p99, solve {median_p99(so)}" if ev["count"] else "no solved event"
    verdict = "CONVERGED" if s["converged"] else "NOT CONVERGED"
    return "\n".join([
        f"{s['scenario']}: {verdict} ({s['outcome']}), N = {s['n_agents']}, {s['controller']}/{s['deployment']}",
        f"  final error per agent (mm): {errs}  (tolerance {s['tolerance_m'] * 1000:.0f} mm)",
        f"  max constraint drift {s['max_constraint_drift']:.2e} m²,"
        f" max COP violation {s['max_cop_violation_m']:.2e} m,"
        f" max |λ| {s['max_abs_multiplier']:.1f} N/m",
        f"  MPC: {s['events']} events, {s['qp_failures']} QP failures; {timing}",
        f"  wrote {out}/summary.json, trajectory.csv, paths.png, com_cop.png",
    ])  # fmt: skip
