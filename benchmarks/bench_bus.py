# SPDX-License-Identifier: Apache-2.0
"""Lockstep overhead per tick: toy world + N agents, in-memory bus vs one Zenoh process per role.

Each tick the world publishes one state, every agent answers it (ideal links: delivered next
tick), so the figure is the barrier's cost with near-zero role work. For Zenoh it also prints
where a tick's time goes, from timestamps taken in every process (same monotonic clock):

- ``go →``: from the conductor publishing go(t) until the role dequeues it (one Zenoh hop);
- ``wait``: from there until the tick's messages are in and decoded (data takes two hops);
- ``tick``: the role's on_tick and publishing its messages and its done marker;
- ``done →``: from the last role's done until the conductor has them all and publishes go(t+1).

Run: ``python benchmarks/bench_bus.py [--ticks 3000] [--agents 2 4]``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import toy_roles as toy

from coloco.bus import control
from coloco.bus import zenoh_bus as zb
from coloco.bus import zenoh_config as zc
from coloco.bus.conductor import Conductor
from coloco.bus.memory import MemoryBus
from coloco.bus.role import IdealLinks

WARMUP = 200


class _World(toy.World):
    def summary(self):
        return {"value": self.value}  # no trace: a small bye, as the low-latency transport needs


class _Agent(toy.Agent):
    def summary(self):
        return {"received": self.received}


def _pct(values: list[float], q: float) -> float:
    values = sorted(values)
    return values[min(len(values) - 1, int(q * len(values)))]


def bench_memory(n_agents: int, ticks: int) -> list[float]:
    roles = [_World(finish_at=10**9)] + [_Agent(f"agent/{i}") for i in range(1, n_agents + 1)]
    stamps: list[float] = []
    world_tick = roles[0].on_tick

    def stamped(tick, inbox):
        stamps.append(time.perf_counter())
        return world_tick(tick, inbox)

    roles[0].on_tick = stamped  # type: ignore[method-assign]
    MemoryBus("bench", roles, IdealLinks()).run(ticks)
    return [(b - a) * 1e6 for a, b in zip(stamps[WARMUP:], stamps[WARMUP + 1:], strict=False)]


class _TracingRunner(zb.ZenohRoleRunner):
    """Records (time, event) for go dequeued, tick started, tick done."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.events: list[tuple[float, int]] = []

    def _dispatch(self, source, key, payload):
        if source == zb._GO:
            self.events.append((time.perf_counter(), 0))
        return super()._dispatch(source, key, payload)

    def execute(self, go):
        self.events.append((time.perf_counter(), 1))
        super().execute(go)
        self.events.append((time.perf_counter(), 2))


def _child(index: int, listen: tuple[str, ...], out: str, overrides: dict) -> None:
    role = _World(finish_at=10**9) if index == 0 else _Agent(f"agent/{index}")
    session = zc.open_session(zc.client_config(listen, overrides))
    runner = _TracingRunner(session, "bench", role, IdealLinks(), zb.Timeouts(), index)
    try:
        runner.serve()
    finally:
        zb._farewell(runner, role.close, "")
        session.close()
        Path(out).write_text(json.dumps(runner.events))


def bench_zenoh(n_agents: int, ticks: int, tmp: Path, endpoints: zc.ZenohEndpoints
                ) -> tuple[list[float], dict[str, float]]:
    n = n_agents + 1
    hub, listen = zc.open_hub(endpoints)
    conductor = Conductor(hub, "bench", n, ticks, zb.Timeouts())
    done_at: list[tuple[float, int]] = []
    on_control = conductor._on_control

    def traced(key: str, payload: bytes) -> None:
        if key.startswith(control.DONE):
            done_at.append((time.perf_counter(), 0))
        on_control(key, payload)

    conductor._on_control = traced  # type: ignore[method-assign]
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_child, args=(i, listen, str(tmp / f"ev{i}.json"),
                                                endpoints.session_overrides()), daemon=True) for i in range(n)]
    try:
        for p in procs:
            p.start()
        result = conductor.run()
        for p in procs:
            p.join(20)
    finally:
        for p in procs:
            if p.is_alive():
                p.kill()
                p.join()
        conductor.close()
        hub.close()
    if not result.ok:
        raise RuntimeError(result.report())
    go = list(conductor.go_times)
    periods = [(b - a) * 1e6 for a, b in zip(go[WARMUP:-2], go[WARMUP + 1:-1], strict=False)]
    parts: dict[str, list[float]] = {"go →": [], "wait": [], "tick": [], "done →": []}
    events = [json.loads((tmp / f"ev{i}.json").read_text()) for i in range(n)]
    import bisect

    for t in range(WARMUP, len(go) - 2):
        lo, hi = go[t], go[t + 1]
        last_done = 0.0
        for ev in events:
            times = {k: next((e[0] for e in ev[bisect.bisect_left(ev, [lo, -1]):] if e[1] == k and e[0] < hi), None)
                     for k in (0, 1, 2)}
            if None in times.values():
                continue
            parts["go →"].append((times[0] - lo) * 1e6)
            parts["wait"].append((times[1] - times[0]) * 1e6)
            parts["tick"].append((times[2] - times[1]) * 1e6)
            last_done = max(last_done, times[2])
        if last_done:
            parts["done →"].append((hi - last_done) * 1e6)
    return periods, {k: statistics.median(v) for k, v in parts.items() if v}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--agents", type=int, nargs="+", default=[2, 4])
    parser.add_argument("--low-latency", action="store_true", help="also measure Zenoh's low-latency transport")
    args = parser.parse_args()
    variants = [("zenoh", zc.ZenohEndpoints())]
    if args.low_latency:
        variants.append(("zenoh-ll", zc.ZenohEndpoints(low_latency=True)))
    load = " ".join(Path("/proc/loadavg").read_text().split()[:3])
    print(f"lockstep overhead per tick, {args.ticks} ticks ({WARMUP} warm-up), load average {load}")
    for n in args.agents:
        mem = bench_memory(n, args.ticks)
        print(f"  {'memory,':9} {n} agents: median {statistics.median(mem):7.1f} µs  p99 {_pct(mem, 0.99):7.1f} µs")
        for label, endpoints in variants:
            with tempfile.TemporaryDirectory() as tmp:
                zen, parts = bench_zenoh(n, args.ticks, Path(tmp), endpoints)
            where = ", ".join(f"{k} {v:.0f}" for k, v in parts.items())
            print(f"  {label + ',':9} {n} agents: median {statistics.median(zen):7.1f} µs  "
                  f"p99 {_pct(zen, 0.99):7.1f} µs  (medians, µs: {where})")


if __name__ == "__main__":
    main()
