# SPDX-License-Identifier: Apache-2.0
"""Real-time factor of the full-order co-simulation (PyBullet + whole-body QP agents): one process vs one per role.

For N = 2, 3, 4 (full-n2, full-n3, full-n4, cut to ``--domains`` domains) this runs the
scenario with the ideal profile (1) as plain roles over the in-memory bus without a log,
(2) through ``coloco launch --in-process`` (in-memory bus + MCAP log) and (3) as processes over
Zenoh, and prints simulated seconds per wall second and wall ms per 1 ms tick.

    python benchmarks/bench_fullorder.py [--domains 3] [--skip-processes]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
import time
from pathlib import Path

import yaml

from coloco.bus.memory import MemoryBus
from coloco.deploy.cosim import build_roles, total_ticks
from coloco.deploy.launch import LaunchOptions, launch
from coloco.deploy.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
CASES = {2: "full-n2", 3: "full-n3", 4: "full-n4"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domains", type=int, default=3)
    ap.add_argument("--skip-processes", action="store_true")
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}; {args.domains} domains per run")
    print(f"{'N':>2} {'mode':<30} {'ticks':>6} {'wall s':>7} {'RTF':>6} {'ms/tick':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        for n, name in CASES.items():
            data = yaml.safe_load((ROOT / "deploy/scenarios" / f"{name}.yaml").read_text())
            data["domains"] = args.domains
            path = Path(tmp) / f"{name}.yaml"
            path.write_text(yaml.safe_dump(data))
            scenario = load_scenario(path)
            ticks = total_ticks(scenario)
            t0 = time.perf_counter()
            MemoryBus("bench", build_roles(dataclasses.replace(scenario))).run(ticks + 10)
            rows = [("memory bus, no log", time.perf_counter() - t0)]
            t0 = time.perf_counter()
            launch(path, LaunchOptions(transport="memory", out=Path(tmp) / f"m{n}", plots=False))
            rows.append(("launch --in-process", time.perf_counter() - t0))
            if not args.skip_processes:
                s, _ = launch(path, LaunchOptions(transport="processes", out=Path(tmp) / f"p{n}", plots=False))
                rows.append((f"processes, ticking ({len(s['roles'])} roles)", s["ticking_wall_s"]))
                rows.append(("processes, whole launch", s["wall_s"]))
            for mode, wall in rows:
                rtf, per_tick = ticks * 1e-3 / wall, 1e3 * wall / ticks
                print(f"{n:>2} {mode:<30} {ticks:>6} {wall:>7.2f} {rtf:>6.2f} {per_tick:>8.3f}")


if __name__ == "__main__":
    main()
