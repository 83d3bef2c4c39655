# SPDX-License-Identifier: Apache-2.0
"""Cost of the whole-body QP agent tick, and the real-time factor of the one-process full-order loop.

1. **Agent tick alone**: one :class:`~coloco.agents.wbc.WholeBodyController` on a fixed
   standing state (four feet) and a fixed trot state (two feet), ``--ticks`` times each: total,
   Pinocchio terms (``AgentDynamics.update``), QP build, PIQP solve, median and p99 (ms).
2. **Inside the loop**: ``run_fullorder`` for N = 2, 3, 4 agents in a row 1 m apart with 0.5 kg
   bars over ``--domains`` domains: the agent tick split the same way, the world step (PyBullet
   step + state reads of all robots), the MPC event, and the real-time factor (simulated s per
   wall s; 1 = real time). The loop's own overhead (recording, fall checks) is the rest.

Run: ``python benchmarks/bench_agent.py [--ticks 3000] [--domains 6] [--agents 2 3 4] [--json]``.
Timings depend on the machine and on what else runs on it; the figures are wall-clock.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from coloco.agents.controller_settings import WbcSettings
from coloco.agents.references import MeasuredPose, ReferenceGenerator
from coloco.agents.wbc import WholeBodyController
from coloco.deploy.assemble import controller_parts, robot_foot_layout
from coloco.deploy.config.scenario import load_scenario, parse_scenario
from coloco.deploy.run.fullorder import run_fullorder
from coloco.models.gait import AgentGait, GaitSchedule
from coloco.models.robot import RobotDescription

ROOT = Path(__file__).resolve().parents[1]


def _pct(values: np.ndarray) -> dict[str, float]:
    return {"median": float(np.median(values)), "p99": float(np.percentile(values, 99))}


def shipped_settings() -> WbcSettings:
    """The whole-body QP settings of the shipped full-order scenarios (EE-load estimate on)."""
    return controller_parts(load_scenario(ROOT / "deploy/scenarios/full-n2.yaml"))[1]


def bench_tick_alone(ticks: int) -> dict[str, dict[str, dict[str, float]]]:
    """Agent tick on a fixed state: standing (domain 1) and trotting (domain 2), with the shipped
    settings (EE-load estimate on: its cost is in the Pinocchio column) and without the estimate."""
    out = {}
    shipped = shipped_settings()
    no_estimate = dataclasses.replace(shipped, load_filter_time=0.0)
    for label, settings in (("shipped", shipped), ("no load estimate", no_estimate)):
        for case, parts in _tick_alone(ticks, settings).items():
            out[f"{case}, {label}"] = parts
    return out


def _tick_alone(ticks: int, settings: WbcSettings) -> dict[str, dict[str, dict[str, float]]]:
    desc = RobotDescription()
    ctl = WholeBodyController(desc, settings=settings)
    q, v = desc.nominal_configuration(), np.zeros(desc.nv)
    ctl.dynamics.update(q, v)
    com = ctl.dynamics.com.copy()
    gait = AgentGait((float(com[0]), float(com[1])), (0.05, 0.0), GaitSchedule(10), robot_foot_layout(desc))
    gen = ReferenceGenerator(desc, gait)
    pose = MeasuredPose(com, np.zeros(3), ctl.dynamics.feet().copy())
    times = np.linspace(0.0, gait.schedule.domain_duration, 5)
    out = {}
    for label, domain in (("stand (4 contacts, 28 variables)", 1), ("trot (2 contacts, 22 variables)", 2)):
        ref = gen.build(domain, 0.0, times, np.tile(com[:2], (5, 1)), np.zeros((5, 2)), pose)
        rows = []
        for k in range(ticks + 200):
            t0 = time.perf_counter()
            d = ctl.step(q, v, 0.1 + 2e-5 * k, ref)  # increasing (the load estimate updates), within the domain
            total = (time.perf_counter() - t0) * 1e3
            if k >= 200:
                rows.append((total, d.model_ms, d.solve_ms))
        a = np.array(rows)
        out[label] = {"tick": _pct(a[:, 0]), "pinocchio": _pct(a[:, 1]), "solve": _pct(a[:, 2]),
                      "build+rest": _pct(a[:, 0] - a[:, 1] - a[:, 2])}  # fmt: skip
    return out


def bench_loop(n_agents: int, domains: int) -> dict[str, object]:
    """One full-order run of ``n_agents`` in a row; timing figures only."""
    sc = parse_scenario({
        "name": f"bench-n{n_agents}", "world": "pybullet", "step": [0.05, 0.0], "domains": max(domains, 3),
        "agents": [{"start": [0.0, float(i)]} for i in range(n_agents)], "bars": {"mass_kg": 0.5},
    })  # fmt: skip
    res = run_fullorder(sc, domains=domains)
    r, s = res.record, res.summary
    tick = r.tick_ms.ravel()
    per_tick_agents = r.tick_ms.sum(axis=1)
    wall_per_tick = s["wall_s"] / max(r.ticks, 1) * 1e3
    return {
        "outcome": s["outcome"],
        "agent_tick_ms": _pct(tick),
        "pinocchio_ms": _pct(r.model_ms.ravel()),
        "solve_ms": _pct(r.solve_ms.ravel()),
        "build_rest_ms": _pct(tick - r.model_ms.ravel() - r.solve_ms.ravel()),
        "all_agents_per_tick_ms": _pct(per_tick_agents),
        "world_step_ms": _pct(r.world_ms),
        "wall_per_tick_ms": wall_per_tick,
        "loop_overhead_per_tick_ms": wall_per_tick - float(per_tick_agents.mean()) - float(r.world_ms.mean()),
        "event_ms": {k: s["event_ms"][k] for k in ("median", "p99")},
        "rtf": s["rtf"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--domains", type=int, default=6)
    parser.add_argument("--agents", type=int, nargs="+", default=[2, 3, 4])
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args()
    alone = bench_tick_alone(args.ticks)
    loops = {n: bench_loop(n, args.domains) for n in args.agents}
    if args.json:
        print(json.dumps({"alone": alone, "loop": loops}, indent=2))
        return
    print(f"Agent tick alone ({args.ticks} ticks, ms):")
    for label, parts in alone.items():
        cells = ", ".join(f"{k} {v['median']:.3f}/{v['p99']:.3f}" for k, v in parts.items())
        print(f"  {label}: {cells}   (median/p99)")
    print(f"Full-order loop, {args.domains} domains, agents in a row with 0.5 kg bars (ms, median/p99):")
    for n, f in loops.items():
        a, w, e = f["agent_tick_ms"], f["world_step_ms"], f["event_ms"]
        print(f"  N = {n}: {f['outcome']}; agent tick {a['median']:.3f}/{a['p99']:.3f} "
              f"(Pinocchio {f['pinocchio_ms']['median']:.3f}, build {f['build_rest_ms']['median']:.3f}, "
              f"solve {f['solve_ms']['median']:.3f}); world step {w['median']:.3f}/{w['p99']:.3f}; "
              f"loop overhead {f['loop_overhead_per_tick_ms']:.3f}/tick; MPC event {e['median']:.2f}/{e['p99']:.2f}; "
              f"real-time factor {f['rtf']:.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
