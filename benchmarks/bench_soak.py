# SPDX-License-Identifier: Apache-2.0
"""Soak: long process runs with the resident memory of every process sampled from /proc.

Cases: ``full-n4`` (deploy/scenarios/full-n4.yaml: PyBullet world, four whole-body QP agents at 1 kHz)
and ``chain-n16`` (deploy/scenarios/chain-n16.yaml: reduced order, N = 16, 18 role processes), each
for ``--domains`` domains over the ``--net`` profile (default: lossy). Prints, per process, VmRSS at
10 / 25 / 50 / 75 / 100 % of the ticks and its growth rate from 25 % to the end (least squares, KiB per
1000 ticks), then the run's outcome, log size and counts; writes the samples to ``--out``/soak-<case>.json.

    python benchmarks/bench_soak.py [--case full-n4 chain-n16] [--domains 100] [--net deploy/net/lossy.yaml]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import procfs
from live_launch import LiveLaunch, capturing
from log_checks import seq_gaps

from coloco.deploy.run.launch import LaunchOptions

ROOT = Path(__file__).resolve().parents[1]
CASES = {"full-n4": ROOT / "deploy/scenarios/full-n4.yaml", "chain-n16": ROOT / "deploy/scenarios/chain-n16.yaml"}
MARKS = (0.10, 0.25, 0.50, 0.75, 1.00)


def at_progress(rounds: list[tuple[float, int]], ticks: int, fraction: float) -> float:
    """Time of the first sampling round at which the run had done ``fraction`` of its ticks (or the last)."""
    goal = min(ticks - 1, int(fraction * ticks))
    return next((t for t, tick in rounds if tick >= goal), rounds[-1][0])


def rss_table(sampler: procfs.RssSampler, names: dict[int, str], ticks: int) -> list[dict]:
    """Per process: RSS (MiB) at the marks and the growth rate (KiB per 1000 ticks) from 25 % on."""
    rows = []
    start, end = at_progress(sampler.rounds, ticks, 0.25), at_progress(sampler.rounds, ticks, 1.0)
    progress_t = np.array([t for t, _ in sampler.rounds])
    progress_k = np.array([k for _, k in sampler.rounds], float)
    for pid, name in names.items():
        samples = sampler.samples.get(pid, [])
        if not samples:
            continue
        times = np.array([t for t, _ in samples])
        kib = np.array([k for _, k in samples], float)
        row: dict = {"process": name, "pid": pid, "samples": len(samples)}
        for m in MARKS:
            t = at_progress(sampler.rounds, ticks, m)
            i = min(int(np.searchsorted(times, t)), len(times) - 1)
            row[f"mib_{int(m * 100)}"] = kib[i] / 1024
        window = (times >= start) & (times <= end)
        if window.sum() >= 3:
            tick_of = np.interp(times[window], progress_t, progress_k)
            slope = np.polyfit(tick_of, kib[window], 1)[0] * 1000.0
            row["kib_per_1000_ticks"] = float(slope)
            row["growth_mib"] = float(kib[window][-1] - kib[window][0]) / 1024
        rows.append(row)
    return rows


def run_case(case: str, domains: int, net: Path, period_s: float, out_dir: Path) -> dict:
    data = yaml.safe_load(CASES[case].read_text())
    data["domains"] = domains
    scenario = out_dir / f"{case}-{domains}.yaml"
    scenario.write_text(yaml.safe_dump(data, sort_keys=False))
    wall0 = time.monotonic()
    with capturing():
        live = LiveLaunch(scenario, LaunchOptions(out=out_dir / f"run-{case}", net=net, plots=False)).start()
        try:
            live.wait_tick(1, timeout=300)
            startup = time.monotonic() - wall0
            me = os.getpid()
            sampler = procfs.RssSampler(lambda: [me, *live.pids.values()], period_s, lambda: live.tick).start()
            try:
                summary, out = live.join(timeout=6 * 3600)
            finally:
                sampler.stop()
        finally:
            if live.thread.is_alive():
                live.abandon()
    names = {me: "launcher (hub + conductor)", **{live.pids[i]: n for i, n in live.names().items()}}
    log = out / "log.mcap"
    ticks = summary["ticks"]
    report = {
        "case": case, "domains": domains, "net": str(net.relative_to(ROOT)) if net.is_relative_to(ROOT) else str(net),
        "ok": summary["ok"], "failure": summary.get("failure"), "ticks": ticks, "startup_s": startup,
        "ticking_wall_s": summary["ticking_wall_s"], "wall_s": time.monotonic() - wall0, "rtf": summary["rtf"],
        "log_complete": summary.get("log_complete"), "messages": summary.get("messages"),
        "log_mib": log.stat().st_size / 2**20, "seq_gaps": len(seq_gaps(log)), "rejected": summary.get("rejected"),
        "outcome": {k: summary.get(k) for k in ("converged", "success", "final_error_m", "fell", "qp_failures",
                                                 "plan_failures") if k in summary},
        "rss": rss_table(sampler, names, ticks),
        "leftover": procfs.wait_gone(live.pids.values(), 30.0),
        "curves": {names[pid]: s[:: max(1, len(s) // 200)] for pid, s in sampler.samples.items() if pid in names},
        "progress": sampler.rounds[:: max(1, len(sampler.rounds) // 200)],
    }  # fmt: skip
    return report


def print_report(r: dict) -> None:
    print(f"\n== {r['case']}, {r['domains']} domains, {r['net']}: ok={r['ok']} ticks={r['ticks']} "
          f"start-up {r['startup_s']:.1f} s, ticking {r['ticking_wall_s']:.1f} s (RTF {r['rtf']:.3f}), "
          f"whole {r['wall_s']:.1f} s")  # fmt: skip
    if r["failure"]:
        print(f"   FAILED: {r['failure']}")
    print(f"   log: complete={r['log_complete']} messages={r['messages']} {r['log_mib']:.1f} MiB, "
          f"sequence gaps {r['seq_gaps']}, rejected {r['rejected'] or 'none'}; processes left: {r['leftover']}")
    print(f"   outcome: {r['outcome']}")
    head = "   " + f"{'process':<28}" + "".join(f"{f'MiB@{int(m * 100)}%':>10}" for m in MARKS)
    print(head + f"{'KiB/1000 ticks':>16}{'growth MiB':>12}")
    for row in r["rss"]:
        cells = "".join(f"{row[f'mib_{int(m * 100)}']:>10.1f}" for m in MARKS)
        slope = row.get("kib_per_1000_ticks")
        print(f"   {row['process']:<28}{cells}{slope if slope is None else round(slope, 1):>16}"
              f"{row.get('growth_mib', float('nan')):>12.2f}")  # fmt: skip
    agents = [row for row in r["rss"] if row["process"].startswith("agent/")]
    if agents:
        slopes = [row["kib_per_1000_ticks"] for row in agents if "kib_per_1000_ticks" in row]
        print(f"   agents: median RSS {statistics.median(a['mib_100'] for a in agents):.1f} MiB, growth "
              f"{min(slopes):.1f} … {max(slopes):.1f} KiB per 1000 ticks")  # fmt: skip
    total = sum(row["mib_100"] for row in r["rss"])
    print(f"   all processes together at the end: {total:.0f} MiB")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", nargs="+", choices=sorted(CASES), default=["chain-n16", "full-n4"])
    ap.add_argument("--domains", type=int, default=100)
    ap.add_argument("--net", type=Path, default=ROOT / "deploy/net/lossy.yaml")
    ap.add_argument("--period", type=float, default=1.0, help="RSS sampling period, s")
    ap.add_argument("--out", type=Path, default=None, help="keep runs and JSON here (default: a temp folder)")
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    with tempfile.TemporaryDirectory() as tmp:
        out_dir = args.out or Path(tmp)
        out_dir.mkdir(parents=True, exist_ok=True)
        for case in args.case:
            report = run_case(case, args.domains, args.net.resolve(), args.period, out_dir)
            print_report(report)
            (out_dir / f"soak-{case}.json").write_text(json.dumps(report, indent=1, default=str))


if __name__ == "__main__":
    main()
