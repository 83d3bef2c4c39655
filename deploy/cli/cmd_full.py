# SPDX-License-Identifier: Apache-2.0
"""``coloco full SCENARIO --out DIR``: the full-order closed loop in one process (PyBullet, 1 kHz).

Writes ``summary.json`` (the figures of :func:`coloco.deploy.run.fullorder.summarize`) and
``record.npz`` (the per-tick arrays of :class:`coloco.deploy.run.fullorder.FullOrderRecord`).
Exit status 0 if the run succeeded, 1 otherwise.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from coloco.deploy.run.fullorder import FullOrderRecord

from coloco.deploy.config.scenario import load_scenario
from coloco.errors import ConfigError
from coloco.outputs import check_out_dir
from coloco.stats import median_p99


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "full",
        help="run the full-order closed loop (PyBullet agents + whole-body QP + supervisory MPC or the distributed "
        "agents' local QPs) in one process",
        description="Full-order closed loop: N 22-DOF agents in PyBullet, each under the whole-body QP "
        "controller at 1 kHz, the supervisory MPC at every domain start. Writes summary.json and record.npz.",
    )
    p.add_argument("scenario", type=Path, help="scenario YAML file")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: runs/<scenario name>-full)")
    p.add_argument("--domains", type=int, default=None, help="simulate only the first N domains")
    p.add_argument("--controller", choices=("supervisory", "individual"), default=None,
                   help="override the scenario's planner")  # fmt: skip
    p.add_argument("--loop", choices=("ideal", "bus"), default="ideal",
                   help="ideal: the paper's idealised loop (default); bus: the timing of `coloco launch` over ideal "
                   "links (torques act a tick later, COM reports every comms.com_period_ms, plans a tick late)")
    p.add_argument("--no-record", action="store_true", help="skip record.npz")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from coloco.deploy.run.fullorder import BUS_TIMING, IDEAL_TIMING, NO_ADMM_TEAM, run_fullorder  # PyBullet: here

    scenario = load_scenario(args.scenario)
    if args.controller is not None:
        scenario = dataclasses.replace(scenario, controller=args.controller)
    if scenario.deployment == "admm":
        raise ConfigError(str(args.scenario), "deployment", NO_ADMM_TEAM)
    out = check_out_dir(args.out or Path("runs") / f"{scenario.name}-full")
    out.mkdir(parents=True, exist_ok=True)

    def progress(done: int, total: int) -> None:
        if not args.quiet:
            print(f"\r{scenario.name}: domain {done}/{total}", end="", file=sys.stderr, flush=True)

    loop = BUS_TIMING if args.loop == "bus" else IDEAL_TIMING
    result = run_fullorder(scenario, domains=args.domains, progress=progress, loop=loop)
    if not args.quiet:
        print(file=sys.stderr)
    (out / "summary.json").write_text(json.dumps(result.summary, indent=2) + "\n", encoding="utf-8")
    if not args.no_record:
        write_record(out / "record.npz", result.record)
    print(format_summary(result.summary, out))
    return 0 if result.summary["success"] else 1


def write_record(path: Path, record: FullOrderRecord) -> None:
    """The record's arrays, compressed, one entry per field."""
    arrays = {f.name: getattr(record, f.name) for f in dataclasses.fields(record)
              if isinstance(getattr(record, f.name), np.ndarray)}  # fmt: skip
    np.savez_compressed(path, **arrays)


def format_summary(s: dict, out: Path) -> str:
    """A short human summary of a full-order run."""
    errs = ", ".join(f"{e * 1000:.1f}" for e in s["final_error_m"])
    peak = ", ".join(f"{k} {v:.1f}" for k, v in s["peak_torque_nm"].items())
    tick, ev = s["agent_tick_ms"], s["event_ms"]
    verdict = "SUCCESS" if s["success"] else "FAILURE"
    return "\n".join([
        f"{s['scenario']}: {verdict} ({s['outcome']}), N = {s['n_agents']}, {s['controller']} "
        f"({s['deployment']}), {s['domains']} domains",
        f"  final COM error per agent (mm): {errs}  (tolerance {s['tolerance_m'] * 1000:.0f} mm)",
        f"  peak |τ| (N·m): {peak}; peak ‖δ‖ {s['peak_delta_norm']:.2f}; QP failures {s['qp_failures']}",
        f"  agent tick {median_p99(tick)} ms median / p99; MPC event {median_p99(ev, '.2f')} ms; "
        f"real-time factor {s['rtf']:.2f}",
        f"  wrote {out}/summary.json",
    ])  # fmt: skip
