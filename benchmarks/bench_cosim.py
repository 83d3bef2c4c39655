# SPDX-License-Identifier: Apache-2.0
"""Real-time factor of the co-simulation: one process (memory bus) against one process per role.

In one run, for reduced order N = 2, 4, 16 (paper-n2, coupled-n4, chain-n16) and full order N = 2, 4
(full-n2, full-n4: PyBullet + whole-body QP agents), each cut to a few domains and run over ideal
links: (1) the roles over the in-memory bus without a log, (2) ``coloco launch --in-process``
(memory bus + MCAP log), (3) ``coloco launch`` as processes over Zenoh (log on). Printed: simulated
seconds per wall second (RTF) over the ticking phase (``ticking_wall_s`` of the summaries: spawning
and shut-down excluded), the ratio processes / in-process, wall ms per 1 ms tick and the processes'
overhead per tick over in-process. Counted beside them, from the run's own summary (``process_usage``: every
process's CPU and voluntary context switches over the ticking phase, the launcher's hub and conductor
included): the processes' CPU ms per tick and context switches per tick — figures that the machine's load
moves far less than the wall clock — and (``role_tick_cpu_ms``) the thread CPU of the roles' own ``on_tick`` work per
tick, in one process and as processes: on a 2-core VM the processes' ticks cost more than the same ticks in one
process (other processes empty the caches between them: docs/BENCHMARKS.md, "session 14"). The machine's load
average is printed before and after each case (the
machine is shared: repeat a case whose load is high with ``--only``).

    python benchmarks/bench_cosim.py [--reduced-domains 4] [--full-domains 4] [--only full-n2] [--repeat 1]
                                     [--direct-max N]   # grants peer to peer up to N roles (default 64)
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import yaml

from coloco.bus import conductor
from coloco.bus.memory import MemoryBus
from coloco.deploy.config.scenario import load_scenario
from coloco.deploy.run.cosim import build_roles, total_ticks
from coloco.deploy.run.launch import LaunchOptions, launch

ROOT = Path(__file__).resolve().parents[1]
#: (label, scenario file, reduced?) in the order printed.
CASES = [("reduced N=2", "paper-n2", True), ("reduced N=4", "coupled-n4", True),
         ("reduced N=16", "chain-n16", True), ("full N=2", "full-n2", False), ("full N=4", "full-n4", False)]


def _load() -> str:
    one, five, _ = os.getloadavg()
    return f"{one:.2f}/{five:.2f}"


def _shortened(name: str, domains: int, tmp: Path) -> Path:
    data = yaml.safe_load((ROOT / "deploy/scenarios" / f"{name}.yaml").read_text())
    data["domains"] = domains
    if "network" in data:
        del data["network"]  # ideal links
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def measure(name: str, domains: int, tmp: Path, processes: bool) -> dict[str, float]:
    """Ticking wall seconds of the three ways to run one shortened scenario, its ticks, and the processes'
    CPU ms and voluntary context switches per tick (their summary's ``process_usage``, summed)."""
    path = _shortened(name, domains, tmp)
    scenario = load_scenario(path)
    ticks = total_ticks(scenario) + 10
    out: dict[str, float] = {"ticks": ticks}
    result = MemoryBus("bench", build_roles(scenario)).run(ticks)
    out["memory"] = result.wall_s
    s, _ = launch(path, LaunchOptions(transport="memory", out=tmp / f"m-{name}", plots=False))
    out["inproc"] = s["ticking_wall_s"]
    out["ticks"] = s["ticks"]
    out["inproc_tick_cpu"] = sum(s.get("role_tick_cpu_ms", {}).values())
    if processes:
        t0 = time.perf_counter()
        s, _ = launch(path, LaunchOptions(transport="processes", out=tmp / f"p-{name}", plots=False))
        out["processes"] = s["ticking_wall_s"]
        out["launch"] = time.perf_counter() - t0
        out["ok"] = float(bool(s["ok"]))
        usage = s.get("process_usage", {}).values()
        out["proc_cpu"] = sum(u["cpu_ms_per_tick"] for u in usage)
        out["switches"] = sum(u["switches_per_tick"] for u in usage)
        out["proc_tick_cpu"] = sum(s.get("role_tick_cpu_ms", {}).values())
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reduced-domains", type=int, default=4)
    ap.add_argument("--full-domains", type=int, default=4)
    ap.add_argument("--only", action="append", default=[], help="scenario name(s) to run (default: all)")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--skip-processes", action="store_true")
    ap.add_argument("--direct-max", type=int, default=None, help="most roles that grant peer to peer")
    args = ap.parse_args()
    if args.direct_max is not None:  # the conductor runs in this process
        conductor.DIRECT_MAX_ROLES = args.direct_max
    print(f"{os.cpu_count()} cores; load average 1/5 min {_load()}; ideal links, log on (in-process and processes);"
          f" {args.reduced_domains} domains reduced, {args.full_domains} full order; grants peer to peer up to "
          f"{conductor.DIRECT_MAX_ROLES} roles")
    head = (f"{'case':<13} {'ticks':>6} {'mem RTF':>8} {'inproc RTF':>10} {'proc RTF':>9} {'proc/inproc':>11} "
            f"{'ms/tick mem':>11} {'inproc':>7} {'proc':>7} {'overhead':>9} {'proc cpu':>8} {'switches':>8} "
            f"{'ticks cpu inproc':>16} {'proc':>6} {'ratio':>6} {'load':>10}")
    print(head)
    with tempfile.TemporaryDirectory() as tmp:
        for label, name, reduced in CASES:
            if args.only and name not in args.only:
                continue
            for _ in range(args.repeat):
                domains = args.reduced_domains if reduced else args.full_domains
                m = measure(name, domains, Path(tmp), not args.skip_processes)
                ticks = m["ticks"]
                sim = ticks * 1e-3
                proc = m.get("processes")
                ms = {k: 1e3 * m[k] / ticks for k in ("memory", "inproc", "processes") if k in m}
                ratio = f"{m['inproc'] / proc:11.2f}" if proc else f"{'-':>11}"
                proc_rtf = f"{sim / proc:9.2f}" if proc else f"{'-':>9}"
                proc_ms = f"{ms['processes']:7.3f}" if proc else f"{'-':>7}"
                over = f"{ms['processes'] - ms['inproc']:9.3f}" if proc else f"{'-':>9}"
                flag = "" if m.get("ok", 1.0) else "  (run failed)"
                cpu_proc = f"{m['proc_cpu']:8.3f}" if proc else f"{'-':>8}"
                switches = f"{m['switches']:8.1f}" if proc else f"{'-':>8}"
                t_in = m["inproc_tick_cpu"]
                t_proc = f"{m['proc_tick_cpu']:6.3f}" if proc else f"{'-':>6}"
                t_ratio = f"{m['proc_tick_cpu'] / t_in:6.2f}" if proc and t_in > 0 else f"{'-':>6}"
                print(f"{label:<13} {ticks:>6.0f} {sim / m['memory']:8.2f} {sim / m['inproc']:10.2f} {proc_rtf} "
                      f"{ratio} {ms['memory']:11.3f} {ms['inproc']:7.3f} {proc_ms} {over} "
                      f"{cpu_proc} {switches} {t_in:16.3f} {t_proc} {t_ratio} {_load():>10}{flag}", flush=True)
    print("ms/tick: wall of the ticking phase; proc cpu: CPU ms per tick and switches: voluntary context switches "
          "per tick, every process of the run (launcher included) over the ticking phase; ticks cpu: the roles' own "
          "on_tick work, thread CPU ms per tick summed over the roles, in one process and as processes, and their "
          "ratio (above 1: the split slows the roles' own work, not only the bus around it)")


if __name__ == "__main__":
    main()
