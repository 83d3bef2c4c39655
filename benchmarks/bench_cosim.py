# SPDX-License-Identifier: Apache-2.0
"""Real-time factor of the co-simulation: in one process vs one process per role.

For N = 2, 3, 4 — reduced order (``--world lip``: paper-n2, paper-n3, coupled-n4) or full order
(``--world pybullet``: full-n2, full-n3, full-n4: PyBullet + whole-body QP agents) — cut to
``--domains`` domains, this runs the scenario with the ideal profile (1) as plain roles over the
in-memory bus without a log, (2) through ``coloco launch --in-process`` (in-memory bus + MCAP
log) and (3) as processes over Zenoh (ticking phase, and the whole launch with start-up), and
prints simulated seconds per wall second and wall ms per 1 ms tick.

    python benchmarks/bench_cosim.py [--world lip|pybullet] [--domains 8] [--skip-processes]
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
from coloco.deploy.config.scenario import load_scenario
from coloco.deploy.run.cosim import build_roles, total_ticks
from coloco.deploy.run.launch import LaunchOptions, launch

ROOT = Path(__file__).resolve().parents[1]
CASES = {"lip": {2: "paper-n2", 3: "paper-n3", 4: "coupled-n4"},
         "pybullet": {2: "full-n2", 3: "full-n3", 4: "full-n4"}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", choices=sorted(CASES), default="lip")
    ap.add_argument("--domains", type=int, default=None, help="domains per run (default: 8 lip, 3 pybullet)")
    ap.add_argument("--skip-processes", action="store_true")
    args = ap.parse_args()
    args.domains = args.domains or (8 if args.world == "lip" else 3)
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}; {args.domains} domains per run")
    print(f"{'N':>2} {'mode':<30} {'ticks':>6} {'wall s':>7} {'RTF':>6} {'ms/tick':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        for n, name in CASES[args.world].items():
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
