# SPDX-License-Identifier: Apache-2.0
"""Lockstep overhead per tick: toy world + N agents, in-memory bus vs one Zenoh process per role.

Each tick the world publishes one state, every agent answers it (ideal links: delivered next
tick), so the figure is the synchronisation's cost with near-zero role work: the world's period
between the starts of two ticks. For Zenoh it also prints, from timestamps taken in every process
(same monotonic clock), the medians over roles and ticks of:

- ``wait``: from the end of a role's tick until the start of its next one (the grants it needs);
- ``tick``: the role's on_tick and publishing its messages and its grant;

and, counted (load-independent), the voluntary context switches per tick summed over the role
processes (every thread), and those of the launcher (hub and conductor, this process). Both topologies
run side by side: ``mesh`` (the default of local runs: role processes are peers connected to each
other) and ``star`` (every role a client of the hub, as multi-host runs are).

Run: ``python benchmarks/bench_bus.py [--ticks 3000] [--agents 2 4]``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import toy_roles as toy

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
    """Records (time, event) for tick started (1) and tick done (2)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.events: list[tuple[float, int]] = []

    def execute(self, go):
        self.events.append((time.perf_counter(), 1))
        super().execute(go)
        self.events.append((time.perf_counter(), 2))


def _voluntary_switches() -> int:
    """Voluntary context switches of every thread of this process so far."""
    return zb.process_usage()[1]


def _child(index: int, connect: tuple[str, ...], out: str, overrides: dict, mesh: tuple[str, ...]) -> None:
    role = _World(finish_at=10**9) if index == 0 else _Agent(f"agent/{index}")
    if mesh:
        others = tuple(ep for i, ep in enumerate(mesh) if i != index)
        session = zc.open_session(zc.peer_config(mesh[index], (*connect, *others), overrides))
        zc.wait_for_peers(session, len(others), 30.0)
    else:
        session = zc.open_session(zc.client_config(connect, overrides))
    runner = _TracingRunner(session, "bench", role, IdealLinks(), zb.Timeouts(), index)
    runner.mesh_peers = len(mesh) - 1 if mesh else 0
    try:
        runner.serve()
    finally:
        zb._farewell(runner, role.close, "")
        session.close()
        Path(out).write_text(json.dumps({"events": runner.events, "switches": _voluntary_switches()}))


def bench_zenoh(n_agents: int, ticks: int, tmp: Path, endpoints: zc.ZenohEndpoints
                ) -> tuple[list[float], dict[str, float]]:
    n = n_agents + 1
    launcher_before = _voluntary_switches()
    hub, listen = zc.open_hub(endpoints)
    conductor = Conductor(hub, "bench", n, ticks, zb.Timeouts())
    ctx = multiprocessing.get_context("spawn")
    mesh = zc.mesh_endpoints(n) if endpoints.meshed(remote_roles=False) else ()
    procs = [ctx.Process(target=_child, args=(i, listen, str(tmp / f"ev{i}.json"), endpoints.session_overrides(),
                                                mesh), daemon=True) for i in range(n)]  # fmt: skip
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
    launcher = (_voluntary_switches() - launcher_before) / max(result.ticks, 1)
    records = [json.loads((tmp / f"ev{i}.json").read_text()) for i in range(n)]
    events = [r["events"] for r in records]
    switches = sum(r["switches"] for r in records) / max(result.ticks, 1)
    starts = [t for t, kind in events[0] if kind == 1]
    periods = [(b - a) * 1e6 for a, b in zip(starts[WARMUP:-2], starts[WARMUP + 1:-1], strict=False)]
    parts: dict[str, list[float]] = {"wait": [], "tick": []}
    for ev in events:
        ev = ev[2 * WARMUP:]
        for (t0, k0), (t1, k1) in itertools.pairwise(ev):
            if (k0, k1) == (2, 1):
                parts["wait"].append((t1 - t0) * 1e6)
            elif (k0, k1) == (1, 2):
                parts["tick"].append((t1 - t0) * 1e6)
    return periods, {**{k: statistics.median(v) for k, v in parts.items() if v}, "switches/tick": switches,
            "launcher switches/tick": launcher}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--agents", type=int, nargs="+", default=[2, 4])
    parser.add_argument("--low-latency", action="store_true", help="also measure Zenoh's low-latency transport")
    args = parser.parse_args()
    variants = [("mesh", zc.ZenohEndpoints()), ("star", zc.ZenohEndpoints(mesh=False))]
    if args.low_latency:
        variants.append(("mesh-ll", zc.ZenohEndpoints(low_latency=True)))
    load = " ".join(Path("/proc/loadavg").read_text().split()[:3])
    print(f"lockstep overhead per tick, {args.ticks} ticks ({WARMUP} warm-up), load average {load}")
    for n in args.agents:
        mem = bench_memory(n, args.ticks)
        print(f"  {'memory,':9} {n} agents: median {statistics.median(mem):7.1f} µs  p99 {_pct(mem, 0.99):7.1f} µs")
        for label, endpoints in variants:
            with tempfile.TemporaryDirectory() as tmp:
                zen, parts = bench_zenoh(n, args.ticks, Path(tmp), endpoints)
            switches, launcher = parts.pop("switches/tick"), parts.pop("launcher switches/tick")
            where = ", ".join(f"{k} {v:.0f}" for k, v in parts.items())
            print(f"  {label + ',':9} {n} agents: median {statistics.median(zen):7.1f} µs  "
                  f"p99 {_pct(zen, 0.99):7.1f} µs  (medians, µs: {where}; voluntary context switches per tick: "
                  f"role processes {switches:.1f}, launcher {launcher:.1f})")


if __name__ == "__main__":
    main()
