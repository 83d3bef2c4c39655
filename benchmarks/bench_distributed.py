# SPDX-License-Identifier: Apache-2.0
"""Distributed planning timing: per-agent planning time per event against the centralised MPC's event.

For each team size N, a chain of agents 1 m apart along y (step 0.05 m, 24 domains; all in the same
trot phase by default, ``--alternate`` puts every other agent out of phase, which loads the bars and
makes the one-step-delay planner diverge for N ≥ 4) walks in closed loop against the reduced-order
world (RK4, 1 ms) once per planner, and every event of the planner's own walk is timed (CPU time: the
team's planning call / N, the agents planning one after another in this process):

- ``delayed``: the one-step-delay planner, per agent and event (it plans every sample, four times per domain):
  the whole local event (bar forces by belief propagation, agreement terms, fill, PIQP) and PIQP's update and
  solve alone;
- ``admm``: the node–edge ADMM planner (K = 10, an event every sample by default: four per domain), per agent
  and event (its K node solves; the edge updates at the hosts are not included) and per iteration;
- ``central``: :class:`SupervisoryMPC` (the leader's event: linearise, fill, solve).

Agents of a distributed planner run in parallel, one per robot, so the per-agent time is the planning
time an agent sees; messages are not timed (no bus). Each walk's final error is printed beside its
times. Medians and p99; nothing is asserted.

    python benchmarks/bench_distributed.py [--sizes 2 4 8 16 32] [--alternate] [--json out.json]
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import time

import numpy as np

from coloco.models.gait import AgentGait, GaitSchedule, TeamGait
from coloco.models.lip import InterconnectedLIP
from coloco.simhost.lip_world import LIPWorld
from coloco.supervisor.admm import ADMMTeam
from coloco.supervisor.direct_loop import run_closed_loop
from coloco.supervisor.distributed import DelayedTeam
from coloco.supervisor.mpc import Plan, SupervisoryMPC


def chain(n: int, alternate: bool, domains: int = 24) -> tuple[InterconnectedLIP, TeamGait, np.ndarray]:
    phase = [i % 2 if alternate else 0 for i in range(n)]
    team = TeamGait(tuple(AgentGait((0.0, float(i)), (0.05, 0.0), GaitSchedule(domains, phase=phase[i]))
                          for i in range(n)))  # fmt: skip
    x0 = np.concatenate([team.starts().ravel(), np.zeros(2 * n)])
    return InterconnectedLIP(n), team, x0


def stats(values: list[float]) -> dict[str, float]:
    a = np.asarray(values, float)
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99))} if a.size else {}


class Timed:
    """A team planner whose per-agent (or, for the centralised MPC, whole) times are collected per event."""

    def __init__(self, planner) -> None:
        self.planner = planner
        #: Samples between events: the distributed teams' own (every sample by default), else one domain.
        self.event_samples = getattr(planner, "event_samples", planner.team.schedule.samples_per_domain)
        self.event_ms: list[float] = []
        self.solve_ms: list[float] = []
        self.cpu_ms: list[float] = []

    def solve(self, sample: int, x: np.ndarray, u_prev: np.ndarray) -> Plan:
        c0 = time.process_time()
        plan = self.planner.solve(sample, x, u_prev)
        cpu = (time.process_time() - c0) * 1e3
        p = self.planner
        if isinstance(p, DelayedTeam):  # the agents plan one after another here: CPU time per agent = team's / N
            self.event_ms += p.agent_event_ms.tolist()
            self.solve_ms += p.agent_solve_ms.tolist()
            self.cpu_ms.append(cpu / len(p.agents))
        elif isinstance(p, ADMMTeam):  # (includes the hosts' edge updates)
            self.event_ms += [node.event_ms for node in p.nodes]
            self.solve_ms += [node.event_ms / p.admm.iterations for node in p.nodes]
            self.cpu_ms.append(cpu / len(p.nodes))
        else:
            self.event_ms.append(plan.event_ms)
            self.solve_ms.append(plan.solve_ms)
            self.cpu_ms.append(cpu)
        return plan


def measure(n: int, alternate: bool) -> dict:
    model, team, x0 = chain(n, alternate)
    out: dict = {"n_agents": n}
    for name, planner in (("delayed", DelayedTeam(model, team)), ("admm", ADMMTeam(model, team)),
                          ("central", SupervisoryMPC(model, team))):  # fmt: skip
        timed = Timed(planner)
        gc.disable()
        try:
            walk = run_closed_loop(timed, LIPWorld(model, x0), team)
        finally:
            gc.enable()
        failures = len(getattr(planner, "failures", [])) + len(walk.failures)
        out[name] = {"event_ms": stats(timed.event_ms), "solve_ms": stats(timed.solve_ms),
                     "cpu_ms": stats(timed.cpu_ms), "final_error_m": walk.max_error_m, "outcome": walk.outcome,
                     "qp_failures": failures,
                     "events_per_domain": team.schedule.samples_per_domain // timed.event_samples}  # fmt: skip
    out["local_variables"] = DelayedTeam(model, team).agents[0].qp.n_variables
    out["central_variables"] = SupervisoryMPC(model, team).n_variables
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[2, 4, 8, 16, 32])
    ap.add_argument("--alternate", action="store_true", help="every other agent out of phase")
    ap.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}; load average {os.getloadavg()[0]:.2f}")  # fmt: skip
    print("per-agent ms per event (central: the whole team's event on one planner): CPU-time median, wall median/p99,")
    print("PIQP solve median (admm: per iteration, whole node step); err: the walk's largest final error (mm)")
    head = f"{'cpu':>7} {'wall med/p99':>15} {'solve':>7} {'err':>6}"
    print(f"{'N':>3} | {'delayed':^38} | {'admm (K = 10)':^38} | {'central':^38} | vars")
    print(f"{'':>3} | {head} | {head} | {head} | local/central")
    rows = []
    for n in args.sizes:
        r = measure(n, args.alternate)
        rows.append(r)
        cells = []
        for name in ("delayed", "admm", "central"):
            c = r[name]
            e, s_, cpu = c["event_ms"], c["solve_ms"], c["cpu_ms"]
            note = "" if c["outcome"] == "completed" and not c["qp_failures"] else "!"
            cells.append(f"{cpu['median']:7.3f} {e['median']:7.3f}/{e['p99']:7.1f} {s_['median']:7.3f} "
                         f"{1e3 * c['final_error_m']:5.1f}{note or ' '}")  # fmt: skip
        print(f"{n:>3} | {' | '.join(cells)} | {r['local_variables']}/{r['central_variables']}", flush=True)
    print("! = the walk diverged or had failed QPs: " + "; ".join(
        f"N={r['n_agents']} {k}: {r[k]['outcome']}, {r[k]['qp_failures']} failed QPs"
        for r in rows for k in ("delayed", "admm", "central") if r[k]["outcome"] != "completed" or r[k]["qp_failures"]
    ))  # fmt: skip
    last = rows[-1]
    per_domain = ", ".join(f"{k} {last[k]['events_per_domain']}" for k in ("delayed", "admm", "central"))
    print(f"events per domain: {per_domain}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
