# SPDX-License-Identifier: Apache-2.0
"""Full order in one process: where a tick's wall time goes (world step, agents' ticks, the rest).

Two one-process paths of the same walk (a full-order scenario cut to ``--domains`` domains, ideal links):

- ``coloco full`` (:func:`coloco.deploy.run.fullorder.run_fullorder`, no bus): the world step with its
  state reads (``world_ms``) and the agents' controller ticks (``tick_ms``) from its own record;
- ``coloco launch --in-process`` (the memory bus with the MCAP recorder): every role's ``on_tick`` and
  each agent's controller tick are timed by wrapping them; "bus + log" is what remains of the ticking
  wall time (encoding, links, announcements, the recorder).

For each: wall per tick, world, agents (sum over agents of the controller tick), the rest, and the
ratio wall / (world + agents) — the issue's goal is ≤ 1.3. Figures only, never asserted.

    python benchmarks/bench_fullorder_tick.py [--scenario deploy/scenarios/full-n2.yaml] [--domains 3]
"""

from __future__ import annotations

from coloco.blas_threads import single_threaded_blas

single_threaded_blas()  # as the coloco command does: before numpy is imported

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import os  # noqa: E402
import platform  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from coloco.bus.links import IDEAL, ProfileLinks  # noqa: E402
from coloco.bus.mcap_log import RunLog  # noqa: E402
from coloco.bus.memory import MemoryBus  # noqa: E402
from coloco.deploy.assemble import build_roles, total_ticks  # noqa: E402
from coloco.deploy.config.scenario import load_scenario  # noqa: E402
from coloco.deploy.run.fullorder import run_fullorder  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _timed(fn, sink: list[float]):
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            sink.append(time.perf_counter() - t0)

    return wrapper


def one_process(scenario, domains: int) -> dict[str, float]:
    """``coloco full``'s own per-tick figures (ms)."""
    res = run_fullorder(scenario, domains=domains)
    rec, ticks = res.record, res.record.ticks
    wall = res.summary["wall_s"] * 1e3 / ticks
    world = float(rec.world_ms.mean())
    agents = float(rec.tick_ms.sum(axis=1).mean())
    return {"wall": wall, "world": world, "agents": agents, "rest": wall - world - agents}


def memory_bus(scenario, domains: int) -> dict[str, float]:
    """``launch --in-process``: roles timed by wrapping their ``on_tick`` (ms per tick)."""
    scenario = dataclasses.replace(scenario, domains=domains, settle_domains=0)
    roles = build_roles(scenario)
    role_s: dict[str, list[float]] = {r.name: [] for r in roles}
    ctl_s: list[float] = []
    for r in roles:
        r.on_tick = _timed(r.on_tick, role_s[r.name])  # type: ignore[method-assign]
        agent = getattr(r, "agent", None)
        if agent is not None:
            agent.tick = _timed(agent.tick, ctl_s)
    ticks = total_ticks(scenario)
    with tempfile.TemporaryDirectory() as tmp:
        log = RunLog(Path(tmp) / "log.mcap", {})
        try:
            bus = MemoryBus("bench", roles, links=ProfileLinks(IDEAL), recorder=log)
            t0 = time.perf_counter()
            result = bus.run(ticks)
            wall = (time.perf_counter() - t0) * 1e3 / max(result.ticks, 1)
        finally:
            log.close()
    n = max(result.ticks, 1)
    per = {name: 1e3 * sum(v) / n for name, v in role_s.items()}
    world = per.pop("simhost")
    agent_roles = sum(v for k, v in per.items() if k.startswith("agent/"))
    controllers = 1e3 * sum(ctl_s) / n
    roles_total = world + sum(per.values())
    return {"wall": wall, "world": world, "agents": controllers, "agent_shells": agent_roles - controllers,
            "supervisor": per.get("supervisor", 0.0), "rest": wall - roles_total}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", type=Path, default=ROOT / "deploy/scenarios/full-n2.yaml")
    ap.add_argument("--domains", type=int, default=3)
    args = ap.parse_args()
    scenario = load_scenario(args.scenario)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}; load average {os.getloadavg()[0]:.2f}; "
          f"{scenario.name}, {args.domains} domains")  # fmt: skip
    print(f"{'path':<22} {'wall/tick':>9} {'world':>7} {'agents':>7} {'shells':>7} {'superv':>7} {'rest':>7} "
          f"{'wall/(world+agents)':>20}   (ms per tick)")  # fmt: skip
    for name, fn in (("coloco full", one_process), ("launch --in-process", memory_bus)):
        r = fn(scenario, args.domains)
        ratio = r["wall"] / (r["world"] + r["agents"])
        print(f"{name:<22} {r['wall']:>9.3f} {r['world']:>7.3f} {r['agents']:>7.3f} "
              f"{r.get('agent_shells', float('nan')):>7.3f} {r.get('supervisor', float('nan')):>7.3f} "
              f"{r['rest']:>7.3f} {ratio:>20.2f}")  # fmt: skip
    print("world: step + state reads (+ truth COMs and messages on the bus); agents: the controllers' ticks; "
          "shells: the agent roles around them; rest: bus, links, log (memory bus) or the loop (coloco full)")


if __name__ == "__main__":
    main()
