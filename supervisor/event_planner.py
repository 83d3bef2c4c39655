# SPDX-License-Identifier: Apache-2.0
"""Event-based planning from whatever states have arrived: the logic shared by the supervisor
(leader deployment) and by every agent of the homogeneous deployment (Remark 4).

The planner keeps, per agent, the newest COM state received (by the time the state refers to,
so a late or reordered message never replaces a newer one). At each event tick — the start of
a domain — it assembles the network state and solves the MPC:

- plain (``predict_stale=False``, ``lead_ticks=0``, the paper's scheme): at the domain start,
  every agent's latest state is used as if it were current;
- ``predict_stale=True`` (a mitigation, measured in the studies): the states are first
  predicted to the event time — each agent alone (its LIP, its planned COPs) to the newest
  state's time, then the whole interconnected network, with the last plan's COPs;
- ``predict_model="const_acc"`` (with ``predict_stale``): each agent's newest state is instead
  carried to the event time alone, with the acceleration between its last two states (held
  constant; none if they are more than :data:`MAX_ACC_SPAN_S` apart): no model, no COPs;
- full-order worlds (``project_velocities``): the measured COM velocities are first replaced by
  the nearest ones that keep the link lengths (:meth:`InterconnectedLIP.project_velocities`);
- ``lead_ticks = L > 0`` (latency compensation): the event for domain start t_k is solved at
  t_k − L with the states predicted to t_k, so that the plan reaches the agents by t_k on a link
  slower than L ticks only.

An agent never heard from is taken at rest at its start. ``u[k−1]``, the linearisation
input, is the last plan's COP for the previous sample (or the COMs when none covers it).
A failed QP is counted and nothing is published: the agents keep executing the previous plan,
which spans ``horizon_domains`` domains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from coloco.models.lip import IndependentLIP, InterconnectedLIP, LIPNetwork
from coloco.stats import summary_stats
from coloco.supervisor.individual import IndividualMPC
from coloco.supervisor.mpc import Plan, PlanningError, SupervisoryMPC
from coloco.supervisor.planner_settings import EventSettings, PredictModel

Array = NDArray[np.float64]
#: Longest span (s) between two states from which ``const_acc`` takes an acceleration.
MAX_ACC_SPAN_S = 0.05


def event_sample(tick: int, lead_ticks: int, ticks_per_sample: int, ticks_per_domain: int,
                 n_samples: int) -> int | None:  # fmt: skip
    """The domain-start sample a planner plans for at ``tick``, or None: ``lead_ticks`` before each
    domain start within the walk, and the first domain at tick 0 (nothing can lead it)."""
    if tick == 0:
        return 0
    target = tick + lead_ticks
    if target % ticks_per_domain or target // ticks_per_sample >= n_samples:
        return None
    return target // ticks_per_sample


def next_event_tick(after: int, lead_ticks: int, ticks_per_sample: int, ticks_per_domain: int,
                    n_samples: int) -> int | None:  # fmt: skip
    """The first tick later than ``after`` at which :func:`event_sample` plans, or None after the last."""
    if after < 0:
        return 0
    target = ((after + lead_ticks) // ticks_per_domain + 1) * ticks_per_domain
    return target - lead_ticks if target // ticks_per_sample < n_samples else None


@dataclass
class EventRecord:
    """One planning event: when, from how old a state, how long, how it ended."""

    sample: int
    tick: int
    status: str
    event_ms: float
    solve_ms: float
    state_age_ms: float


class EventPlanner:
    """Plans at domain starts from the latest received states."""

    def __init__(
        self,
        planner: SupervisoryMPC | IndividualMPC,
        starts: Array,
        ticks_per_sample: int,
        samples_per_domain: int,
        n_samples: int,
        dt: float = 1e-3,
        predict_stale: bool = EventSettings.predict_stale,
        network: LIPNetwork | None = None,
        lead_ticks: int = 0,
        project_velocities: bool = False,
        predict_model: PredictModel = EventSettings.predict_model,
    ):
        self.planner = planner
        self.n = len(starts)
        self.dt = dt
        self.ticks_per_sample = ticks_per_sample
        self.ticks_per_domain = ticks_per_sample * samples_per_domain
        self.n_samples = n_samples
        if lead_ticks < 0 or lead_ticks >= self.ticks_per_domain:
            raise ValueError(f"lead_ticks must be in [0, {self.ticks_per_domain}), got {lead_ticks}")
        if project_velocities and not isinstance(network, InterconnectedLIP):
            raise ValueError("projecting velocities onto the links needs the interconnected network model")
        self.project_velocities = project_velocities
        if predict_model not in ("lip", "const_acc"):
            raise ValueError(f"predict_model must be 'lip' or 'const_acc', got {predict_model!r}")
        self.predict_model = predict_model
        self.predict_stale = predict_stale or lead_ticks > 0
        self.lead_ticks = lead_ticks
        self.network = network
        self._single = IndependentLIP(1)
        self.state_time = np.zeros(self.n)
        self.com = np.asarray(starts, float).copy()
        self.com_vel = np.zeros((self.n, 2))
        self.prev_time = np.full(self.n, -np.inf)  # the state held before the newest (const_acc)
        self.prev_vel = np.zeros((self.n, 2))
        self.last_plan: Plan | None = None
        self.events: list[EventRecord] = []

    def observe(self, agent: int, t: float, com: Array, com_vel: Array) -> None:
        """Take agent ``agent``'s (0-based) COM state at time ``t`` if newer than what is held."""
        if t >= self.state_time[agent]:
            if t > self.state_time[agent]:
                self.prev_time[agent], self.prev_vel[agent] = self.state_time[agent], self.com_vel[agent]
            self.state_time[agent] = t
            self.com[agent] = com
            self.com_vel[agent] = com_vel

    def event_sample(self, tick: int) -> int | None:
        """The domain-start sample to plan for at this tick, or None (:func:`event_sample`)."""
        return event_sample(tick, self.lead_ticks, self.ticks_per_sample, self.ticks_per_domain, self.n_samples)

    def is_event(self, tick: int) -> bool:
        """Is this a planning tick?"""
        return self.event_sample(tick) is not None

    def next_event_tick(self, after: int) -> int | None:
        """The first planning tick later than ``after``, or None if the walk has no more events."""
        return next_event_tick(after, self.lead_ticks, self.ticks_per_sample, self.ticks_per_domain, self.n_samples)

    def plan(self, tick: int) -> Plan | None:
        """Solve at event tick ``tick`` for its domain start (:meth:`event_sample`); returns the
        plan, or None if the QP failed (the failure is recorded)."""
        k = self.event_sample(tick)
        if k is None:
            raise ValueError(f"tick {tick} is not a planning tick")
        target = k * self.ticks_per_sample * self.dt
        com, vel = self.com.copy(), self.com_vel.copy()
        ages = target - self.state_time
        if self.predict_stale:
            com, vel = self._predict(com, vel, target)
        x = np.concatenate([com.ravel(), vel.ravel()])
        if self.project_velocities:
            x = self.network.project_velocities(x)  # type: ignore[union-attr]
        age_ms = float(ages.max() * 1e3)
        try:
            plan = self.planner.solve(k, x, self._u_prev(k, com))
        except PlanningError as exc:
            self.events.append(EventRecord(k, tick, exc.status, math.nan, math.nan, age_ms))
            return None
        self.last_plan = plan
        self.events.append(EventRecord(k, tick, "solved", plan.event_ms, plan.solve_ms, age_ms))
        return plan

    def predict_to(self, target: float) -> tuple[Array, Array]:
        """The held states predicted to time ``target`` (s) as :meth:`plan` predicts them with
        ``predict_stale`` (before any velocity projection): COM positions and velocities (N, 2)."""
        return self._predict(self.com.copy(), self.com_vel.copy(), target)

    def _u_prev(self, k: int, com: Array) -> Array:
        p = self.last_plan
        if p is not None and 0 <= k - 1 - p.sample < p.horizon:
            return p.cops[k - 1 - p.sample].copy()
        return com.ravel().copy()

    def _planned_cop(self, t: float, fallback: Array) -> Array:
        """The COPs (2N,) the agents apply at time t by the last plan (``fallback`` if none covers t)."""
        p = self.last_plan
        if p is not None:
            j = int(np.floor(t / (self.ticks_per_sample * self.dt) + 1e-9)) - p.sample
            if 0 <= j < p.horizon:
                return p.cops[j]
        return fallback

    def _predict(self, com: Array, vel: Array, target: float) -> tuple[Array, Array]:
        """States predicted to time ``target``: each agent alone to the newest state's time, then the
        network (or, without a network model, each agent alone) to ``target``; COPs from the plan."""
        if self.predict_model == "const_acc":
            return self._extrapolate(com, vel, target)
        newest = float(self.state_time.max())
        fallback = com.ravel().copy()
        for i in np.flatnonzero(self.state_time < newest - 0.5 * self.dt):
            com[i], vel[i] = self._alone(i, com[i], vel[i], float(self.state_time[i]), newest, fallback)
        if target <= newest + 0.5 * self.dt:
            return com, vel
        if self.network is None:
            for i in range(self.n):
                com[i], vel[i] = self._alone(i, com[i], vel[i], newest, target, fallback)
            return com, vel
        x = self._flow(self.network, np.concatenate([com.ravel(), vel.ravel()]),
                       lambda t: self._planned_cop(t, fallback), newest, target)  # fmt: skip
        return x[: 2 * self.n].reshape(self.n, 2), x[2 * self.n :].reshape(self.n, 2)

    def _extrapolate(self, com: Array, vel: Array, target: float) -> tuple[Array, Array]:
        """Each agent's state carried to ``target`` with the constant acceleration of its last two states."""
        span = self.state_time - self.prev_time
        ok = (span > 0) & (span <= MAX_ACC_SPAN_S)
        acc = np.zeros((self.n, 2))
        acc[ok] = (vel[ok] - self.prev_vel[ok]) / span[ok, None]
        tau = (target - self.state_time)[:, None]
        return com + vel * tau + 0.5 * acc * tau * tau, vel + acc * tau

    def _alone(self, i: int, com: Array, vel: Array, t0: float, t1: float, fallback: Array) -> tuple[Array, Array]:
        """Agent i's state carried from t0 to t1 by its own LIP with its planned COPs."""
        x = self._flow(self._single, np.concatenate([com, vel]),
                       lambda t: self._planned_cop(t, fallback)[2 * i : 2 * i + 2], t0, t1)  # fmt: skip
        return x[:2], x[2:]

    def _flow(self, model: LIPNetwork, x: Array, cop_at, t0: float, t1: float) -> Array:
        """x integrated from t0 to t1 with piecewise-constant COPs (one piece per sample), each
        piece by the exact ZOH flow of the model linearised at its start."""
        Ts = self.ticks_per_sample * self.dt
        t = t0
        while t < t1 - 1e-9:
            end = min(t1, (np.floor(t / Ts + 1e-9) + 1) * Ts)
            u = cop_at(t)
            A, B, d = model.linearize(x, u, end - t, "zoh")
            x = A @ x + B @ u + d
            t = end
        return x
    def summary(self) -> dict:
        """Event counts and timing statistics (JSON-serialisable)."""
        return summarize_events(self.events)


def summarize_events(events: list[EventRecord]) -> dict:
    """Event counts and timing statistics of planning events (JSON-serialisable; wall ms of solved ones)."""
    solved = [e for e in events if e.status == "solved"]
    return {
        "events": len(events),
        "qp_failures": len(events) - len(solved),
        "event_ms": summary_stats([e.event_ms for e in solved]),
        "solve_ms": summary_stats([e.solve_ms for e in solved]),
        "state_age_ms": summary_stats([e.state_age_ms for e in events]),
        "failures": [{"sample": e.sample, "tick": e.tick, "status": e.status} for e in events if e.status != "solved"],
    }
