# SPDX-License-Identifier: Apache-2.0
"""How well the leader's planner knew the team's state at its planning events, from the run log alone.

For every plan in the log (``plan/supervisor``, planned for the domain start t_k = sample · T_s at
the tick it was sent):

- **held**: per agent, the newest ``com/agent/<i>`` report (by the time of its state) that the link
  delivered to the supervisor by that tick: what the planner had;
- **truth**: the agent's own state at t_k, interpolated (cubic Hermite in position and velocity)
  between its reports just before and after t_k (events without a report within ``max_gap_ms`` of
  t_k are skipped);
- the state at t_k as each predictor gives it from the held reports:

  - ``planned``: the plan's first state, what the run used (after the full-order velocity
    projection onto the links, docs/COSIM.md);
  - ``held``: the newest report as it is (the plain scheme);
  - ``lip``: the planner's LIP prediction with the previous plan's COPs
    (:meth:`~coloco.supervisor.event_planner.EventPlanner.predict_to`);
  - ``const_acc``: each agent's last two held reports extrapolated with their constant acceleration
    (``comms.predict_model: const_acc``).

Errors are Euclidean in the world x-y plane, per agent and event; positions in m, velocities in
m/s, ages in ms (t_k minus the held state's time).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from coloco.bus.log_reader import iter_sent
from coloco.bus.messages import decode_message
from coloco.bus.protocol import PLAN_SUPERVISOR
from coloco.deploy.assemble import make_event_planner
from coloco.deploy.run.replay import scenario_from_log
from coloco.errors import ConfigError
from coloco.stats import summary_stats
from coloco.supervisor.mpc import Plan

Array = NDArray[np.float64]
PREDICTORS = ("planned", "held", "lip", "const_acc")


@dataclass(frozen=True)
class Report:
    """One ``com/agent/<i>`` report: state time (s), COM x-y (m), velocity (m/s), delivery tick at the
    supervisor (None: dropped)."""

    agent: int
    t: float
    com: Array
    vel: Array
    delivered: int | None


@dataclass
class PredictionCheck:
    """Per predictor, the errors (agents × events, flattened) and the held states' ages."""

    events: int
    skipped: int
    ages_ms: list[float]
    position_m: dict[str, list[float]]
    velocity_mps: dict[str, list[float]]

    def summary(self) -> dict[str, Any]:
        """JSON-ready statistics (:func:`~coloco.stats.summary_stats`: median, p99, max, count)."""
        return {
            "events": self.events,
            "skipped_events": self.skipped,
            "state_age_ms": summary_stats(self.ages_ms),
            "predictors": {
                name: {
                    "position_mm": summary_stats([1e3 * e for e in self.position_m[name]]),
                    "velocity_mm_s": summary_stats([1e3 * e for e in self.velocity_mps[name]]),
                }
                for name in PREDICTORS
            },
        }


def read_log(path: Path, n_agents: int) -> tuple[list[Report], list[tuple[int, Plan]]]:
    """The agents' COM reports and the supervisor's plans ``(tick sent, plan)`` of a run log."""
    keys = [f"com/agent/{i}" for i in range(1, n_agents + 1)] + [PLAN_SUPERVISOR]
    reports: list[Report] = []
    plans: list[tuple[int, Plan]] = []
    for env, _raw, deliveries in iter_sent(path, keys):
        m = decode_message(env)
        if env.key == PLAN_SUPERVISOR:
            plans.append((env.tick, Plan(m.sample, m.sample_time, np.asarray(m.states, float),
                                         np.asarray(m.cops, float), 0.0, 0, m.solve_ms, m.event_ms)))  # fmt: skip
        else:
            got = deliveries.get("supervisor") or []
            reports.append(Report(m.agent - 1, float(m.t), np.asarray(m.com, float), np.asarray(m.com_vel, float),
                                  min(got) if got else None))  # fmt: skip
    return reports, plans


def check_predictions(path: str | Path, max_gap_ms: float = 2.0) -> PredictionCheck:
    """Compare the predictors at every planning event of a leader-deployment log (module docstring)."""
    path = Path(path)
    scenario = scenario_from_log(path)
    if scenario.deployment != "leader":
        raise ConfigError(str(path), "deployment", "prediction checks need a leader-deployment log (plan/supervisor)")
    n = scenario.n_agents
    reports, plans = read_log(path, n)
    if not plans:
        raise ConfigError(str(path), "plan/supervisor", "the log holds no plans")
    planners = {model: make_event_planner(dataclasses.replace(scenario, comms=dataclasses.replace(
        scenario.comms, predict_stale=True, predict_model=model))) for model in ("lip", "const_acc")}  # fmt: skip
    own = {i: sorted((r for r in reports if r.agent == i), key=lambda r: r.t) for i in range(n)}
    arrivals = sorted((r for r in reports if r.delivered is not None), key=lambda r: int(r.delivered or 0))
    out = PredictionCheck(0, 0, [], {p: [] for p in PREDICTORS}, {p: [] for p in PREDICTORS})
    held = planners["lip"]  # its held states: the newest report per agent, as the run's planner kept them
    heard: set[int] = set()
    previous: Plan | None = None
    a = 0
    for tick, plan in sorted(plans, key=lambda tp: tp[0]):
        while a < len(arrivals) and int(arrivals[a].delivered or 0) <= tick:
            r = arrivals[a]
            a += 1
            heard.add(r.agent)
            for planner in planners.values():
                planner.observe(r.agent, r.t, r.com, r.vel)
        target = plan.sample * plan.sample_time
        truth = [_truth(own[i], target, max_gap_ms * 1e-3) for i in range(n)]
        if plan.sample == 0 or any(t is None for t in truth) or len(heard) < n:
            out.skipped += plan.sample != 0
            previous = plan
            continue
        out.events += 1
        guesses = {
            "planned": (plan.states[0][: 2 * n].reshape(n, 2), plan.states[0][2 * n :].reshape(n, 2)),
            "held": (held.com.copy(), held.com_vel.copy()),
        }
        for model, planner in planners.items():
            planner.last_plan = previous
            guesses[model] = planner.predict_to(target)
        for i in range(n):
            true_com, true_vel = truth[i]  # type: ignore[misc]
            out.ages_ms.append(1e3 * (target - held.state_time[i]))
            for name in PREDICTORS:
                com, vel = guesses[name]
                out.position_m[name].append(float(np.linalg.norm(com[i] - true_com)))
                out.velocity_mps[name].append(float(np.linalg.norm(vel[i] - true_vel)))
        previous = plan
    return out


def _truth(reports: list[Report], t: float, max_gap: float) -> tuple[Array, Array] | None:
    """The agent's own state at ``t`` (s): the cubic Hermite curve through its reports just before and
    after ``t`` (positions and velocities), or its report at ``t``; None if no report lies within
    ``max_gap`` (s) of ``t`` or ``t`` is not between two reports."""
    times = np.array([r.t for r in reports])
    k = int(np.searchsorted(times, t + 1e-9, side="right")) - 1  # the newest report at or before t
    if k < 0:
        return None
    r0 = reports[k]
    if t - r0.t <= 1e-9:
        return r0.com, r0.vel
    if k + 1 >= len(reports) or min(t - r0.t, reports[k + 1].t - t) > max_gap + 1e-9:
        return None
    r1 = reports[k + 1]
    h = r1.t - r0.t
    s = (t - r0.t) / h
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
    com = h00 * r0.com + h10 * h * r0.vel + h01 * r1.com + h11 * h * r1.vel
    vel = (d00 * r0.com + d01 * r1.com) / h + d10 * r0.vel + d11 * r1.vel
    return com, vel


def format_check(check: PredictionCheck, log: Path) -> str:
    """The comparison as a table."""
    age = summary_stats(check.ages_ms)
    lines = [f"{log}: the supervisor's view of the team at {check.events} planning events"
             + (f" ({check.skipped} skipped: no truth or state)" if check.skipped else ""),
             "  held state age (ms): " + (f"median {age['median']:.1f}, max {age['max']:.1f}"
                                          if age["median"] is not None else "none"),
             f"  {'PREDICTOR':10s} {'POSITION ERROR median / p99 / max (mm)':>40s} {'VELOCITY (mm/s)':>26s}"]
    s = check.summary()["predictors"]
    for name in PREDICTORS:
        p, v = s[name]["position_mm"], s[name]["velocity_mm_s"]
        if p["median"] is None or v["median"] is None:
            continue
        lines.append(f"  {name:10s} {p['median']:>20.2f} / {p['p99']:7.2f} / {p['max']:7.2f}"
                     f" {v['median']:>12.1f} / {v['p99']:6.1f} / {v['max']:6.1f}")  # fmt: skip
    return "\n".join(lines) + "\n"
