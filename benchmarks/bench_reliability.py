# SPDX-License-Identifier: Apache-2.0
"""Fault detection and fuzz figures for docs/RELIABILITY.md (the checks themselves are tests/test_faults.py
and tests/test_fuzz.py).

Faults, on tests/fixtures/short-n2.yaml as processes, each ``--repeat`` times: SIGKILL of agent/1, of
the supervisor and of the recorder, SIGSTOP of agent/2, NaN from agent/1's controller, SIGKILL of the
launcher. Per fault: ticks from the hit to the failure tick, wall seconds from the hit to the
conductor's abort (detection), to the end of the process run (every child reaped) and to the
summary; for the launcher, until its last child is gone.

Fuzz (``--fuzz``): 10 000 payloads over the in-memory bus, rejections per reason and the cost.

    python benchmarks/bench_reliability.py [--repeat 3] [--fuzz]
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import procfs
from live_launch import LiveLaunch, capturing

from coloco.deploy.run.launch import LaunchOptions
from coloco.deploy.run.processes import FactorySpec, RoleSpec

ROOT = Path(__file__).resolve().parents[1]
SHORT = ROOT / "tests/fixtures/short-n2.yaml"
HIT_AT = 300


def poison_agent_1(specs: list[FactorySpec]) -> list[FactorySpec]:
    return [RoleSpec("fault_roles:make_poisoned_role", {**s.kwargs, "from_sample": 5})
            if s.kwargs.get("name") == "agent/1" else s for s in specs]  # fmt: skip


def one_fault(kind: str, target: str, out: Path) -> dict:
    """Run short-n2, hit ``target`` with ``kind`` (a signal name, or "nan"), time the way to the end."""
    transform: Callable | None = poison_agent_1 if kind == "nan" else None
    with capturing():
        live = LiveLaunch(SHORT, LaunchOptions(out=out, plots=False), transform=transform).start()
        try:
            if kind == "nan":
                live.wait_tick(399)  # the poisoned COP is computed at tick 399
                hit_tick, hit = 399, time.perf_counter()
            else:
                live.wait_tick(HIT_AT)
                pid = live.pid_of(target)
                hit_tick, hit = live.tick, time.perf_counter()
                os.kill(pid, getattr(signal, kind))
            hit_mono = time.monotonic()
            summary, _ = live.join(timeout=120)
            done = time.monotonic()
        finally:
            for pid in live.pids.values():
                if procfs.state(pid) == "T":
                    os.kill(pid, signal.SIGCONT)
            if live.thread.is_alive():
                live.abandon()
    failure = summary.get("failure") or {}
    go_times = live.run.conductor.go_times
    return {"role": failure.get("role"), "reason": failure.get("reason", ""),
            "ticks": failure.get("tick", 0) - hit_tick, "detect_s": go_times[-1] - hit,
            "reaped_s": live.run_ended - hit_mono, "summary_s": done - hit_mono,
            "log_complete": summary.get("log_complete"),
            "left": procfs.wait_gone(live.pids.values(), 10.0)}  # fmt: skip


def launcher_kill(out: Path) -> dict:
    proc = subprocess.Popen([sys.executable, "-m", "coloco", "launch", str(SHORT), "--out", str(out), "--no-plots",
                             "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)  # fmt: skip
    children: list[int] = []
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        children = procfs.children(proc.pid)
        log = out / "log.mcap"
        if sum(procfs.spawned_child(p) for p in children) == 5 and log.exists() and log.stat().st_size > 20e3:
            break
        time.sleep(0.02)
    hit = time.monotonic()
    proc.kill()
    proc.wait()
    while any(procfs.alive(p) for p in children) and time.monotonic() < hit + 60:
        time.sleep(0.005)
    return {"children": len(children), "gone_s": time.monotonic() - hit, "left": procfs.wait_gone(children, 0.0)}


def spread(values: list[float]) -> str:
    if not values:
        return "-"
    if len(values) == 1:
        return f"{values[0]:.2f}"
    return f"{statistics.median(values):.2f} ({min(values):.2f}–{max(values):.2f})"


def faults(repeat: int, tmp: Path) -> None:
    cases = [("SIGKILL", "agent/1"), ("SIGKILL", "supervisor"), ("SIGSTOP", "agent/2"), ("SIGKILL", "_recorder"),
             ("nan", "agent/1")]  # fmt: skip
    print(f"{'fault':<22}{'named':<12}{'ticks':>7}  {'detect s':<20}{'run end s':<20}{'summary s':<20}left")
    for kind, target in cases:
        rows = [one_fault(kind, target, tmp / f"{kind}-{target.replace('/', '_')}-{i}") for i in range(repeat)]
        named = {r["role"] for r in rows}
        ticks = sorted({r["ticks"] for r in rows})
        detect = [r["detect_s"] for r in rows]
        left = sum(len(r["left"]) for r in rows)
        print(f"{kind + ' ' + target:<22}{','.join(sorted(map(str, named))):<12}{ticks!s:>7}  {spread(detect):<20}"
              f"{spread([r['reaped_s'] for r in rows]):<20}{spread([r['summary_s'] for r in rows]):<20}{left}")
        print(f"{'':<22}reason: {rows[0]['reason'][:100]}")
    rows = [launcher_kill(tmp / f"launcher-{i}") for i in range(repeat)]
    print(f"{'SIGKILL launcher':<22}{rows[0]['children']} children (incl. resource tracker) gone after "
          f"{spread([r['gone_s'] for r in rows])} s; left: {sum(len(r['left']) for r in rows)}")


def fuzz() -> None:
    from fuzz_payloads import Fuzzer, traffic_of
    from test_fuzz import KEYS, N_PAYLOADS, RUN_ID, memory_run

    with tempfile.TemporaryDirectory() as tmp:
        ref_log = Path(tmp) / "ref.mcap"
        t0 = time.perf_counter()
        ref, _, subs = memory_run(ref_log)
        clean_s = time.perf_counter() - t0
        payloads = Fuzzer(RUN_ID, traffic_of(ref_log, KEYS), subs, ref.ticks, seed=1).many(N_PAYLOADS)
        t0 = time.perf_counter()
        result, _, _ = memory_run(Path(tmp) / "fuzz.mcap", payloads)
        fuzz_s = time.perf_counter() - t0
    by_reason: Counter[str] = Counter()
    for counts in result.rejections.values():
        for (_key, reason), n in counts.items():
            by_reason[reason] += n
    kinds = Counter(f.kind for f in payloads)
    print(f"{N_PAYLOADS} payloads ({', '.join(f'{k} {n}' for k, n in sorted(kinds.items()))})")
    print(f"counted {result.rejection_total()} rejections (payload × receiver): "
          + ", ".join(f"{r} {n}" for r, n in by_reason.most_common()))
    extra = fuzz_s - clean_s
    print(f"run {clean_s:.2f} s clean, {fuzz_s:.2f} s fuzzed: {1e6 * extra / result.rejection_total():.1f} µs per "
          f"rejection; ok={result.ok}")  # fmt: skip


def fuzz_zenoh() -> None:
    """The same 10 000 payloads from a foreign Zenoh session against the process run (lossy, seed 5)."""
    import zenoh
    from fuzz_payloads import Fuzzer, traffic_of
    from test_fuzz import BATCH, KEYS, LOSSY, N_PAYLOADS, PAUSE_S, SEED, memory_run, with_gate

    from coloco.bus.zenoh_bus import Timeouts
    from coloco.bus.zenoh_config import client_config, client_endpoints, open_session

    with tempfile.TemporaryDirectory() as tmp:
        ref_log = Path(tmp) / "ref.mcap"
        ref, _, subs = memory_run(ref_log)
        traffic = traffic_of(ref_log, KEYS)
        gate = Path(tmp) / "gate"
        timeouts = Timeouts(startup_s=90.0, tick_s=60.0, shutdown_s=10.0, kill_grace_s=1.0)
        options = LaunchOptions(out=Path(tmp) / "run", net=LOSSY, seed=SEED, plots=False)
        with capturing():
            live = LiveLaunch(SHORT, options, timeouts, transform=with_gate(gate, ref.ticks - 20)).start()
            live.wait_tick(10)
            run = live.run
            payloads = Fuzzer(run.run_id, traffic, subs, ref.ticks, seed=2, huge_elements=20_000).many(N_PAYLOADS)
            session = open_session(client_config(client_endpoints(run.hub_endpoints)))
            first, t0 = live.tick, time.perf_counter()
            for i, f in enumerate(payloads):
                session.put(f"coloco/{run.run_id}/{f.key}", f.raw, congestion_control=zenoh.CongestionControl.BLOCK)
                if i % BATCH == BATCH - 1:
                    time.sleep(PAUSE_S)
            put_s, last = time.perf_counter() - t0, live.tick
            time.sleep(1.0)
            session.close()
            gate.touch()
            summary, _ = live.join()
    result = live.result
    print(f"foreign session: {N_PAYLOADS} puts ({sum(len(f.raw) for f in payloads) / 2**20:.1f} MiB) in {put_s:.2f} s "
          f"while the run went from tick {first} to {last}; run ok={result.ok}, log complete={summary['log_complete']}")
    for name, counts in sorted(result.rejections.items()):
        by_reason: Counter[str] = Counter()
        for (_key, reason), n in counts.items():
            by_reason[reason] += n
        listed = ", ".join(f"{r} {n}" for r, n in by_reason.most_common())
        print(f"  {name:<11} {sum(by_reason.values()):>6}: {listed}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--fuzz", action="store_true", help="the fuzz figures instead of the faults")
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    if args.fuzz:
        fuzz()
        fuzz_zenoh()
        return
    with tempfile.TemporaryDirectory() as tmp:
        faults(args.repeat, Path(tmp))


if __name__ == "__main__":
    main()
