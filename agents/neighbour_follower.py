# SPDX-License-Identifier: Apache-2.0
"""An agent's plans in the ``distributed`` deployment (one-step-delay protocol): it plans itself, with
the predictions its graph neighbours sent, and sends its own to them.

At each event (the first at tick 0 from the start, then every ``event_samples`` samples — by default every
sample — ``lead_ticks`` before the event sample starts) the agent predicts its own state to the domain start
(:func:`~coloco.supervisor.distributed.predict_own`), solves its local QP
(:class:`~coloco.supervisor.distributed.DelayedAgentPlanner`) and publishes its prediction on
``nplan/agent/<i>`` (to its neighbours, over the wireless links) and the event on ``event/agent/<i>``.
Predictions that arrive are used at the agent's next event; a late or lost one leaves the older one
in use (shifted), or the neighbour at rest at its start if none ever arrived. No COM reports are sent.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from coloco.agents.plan_book import PlanBook
from coloco.agents.plan_follower import PlanFollower
from coloco.bus.protocol import NeighbourPlan, PlannerEvent, event_key, neighbour_plan_key, sent_by_agent
from coloco.bus.role import Delivery, Publish
from coloco.supervisor import distributed as dist
from coloco.supervisor.event_planner import EventRecord, event_sample, summarize_events
from coloco.supervisor.mpc import PlanningError

Array = NDArray[np.float64]


def to_message(agent: int, message: dist.PlanMessage, sample_time: float, event_ms: float,
               solve_ms: float) -> NeighbourPlan:  # fmt: skip
    """The bus form of a core :class:`~coloco.supervisor.distributed.PlanMessage` (``agent`` 1-based)."""
    edges = sorted(message.bar_forces)
    forces = (np.concatenate([np.asarray(message.bar_forces[k], float) for k in edges])
              if edges else np.zeros((0, 2)))  # fmt: skip
    beliefs = (np.concatenate([np.asarray(message.bar_beliefs[k], float) for k in edges])
               if edges and message.bar_beliefs else np.zeros((0, 2)))  # fmt: skip
    return NeighbourPlan(agent=agent, sample=message.sample, sample_time=sample_time, event_ms=event_ms,
                         solve_ms=solve_ms, states=message.states, cops=message.cops,
                         bar_edges=np.array([k + 1 for k in edges], float), bar_forces=forces,
                         bar_beliefs=beliefs)  # fmt: skip


def from_message(m: NeighbourPlan) -> dist.PlanMessage:
    """The core form of a received :class:`NeighbourPlan` (0-based sender and edges)."""
    edges = [round(k) - 1 for k in np.asarray(m.bar_edges, float)]
    rows = np.asarray(m.bar_forces, float)
    h = len(rows) // len(edges) if edges else 0
    forces = {k: rows[j * h : (j + 1) * h] for j, k in enumerate(edges)}
    belief_rows = np.asarray(m.bar_beliefs, float)
    beliefs = {k: belief_rows[j * h : (j + 1) * h] for j, k in enumerate(edges)} if len(belief_rows) else {}
    return dist.PlanMessage(m.agent - 1, m.sample, np.asarray(m.states, float), np.asarray(m.cops, float), forces,
                            beliefs)  # fmt: skip


class NeighbourFollower(PlanFollower):
    """Agent ``index`` (1-based) of ``n_agents`` planning with ``planner`` (its 0-based index is
    ``index − 1``); ``lead_ticks`` the planning lead, ``n_samples`` the walk's samples, ``dt`` the tick (s);
    ``event_samples`` the samples between its events (1: every sample; ``samples_per_domain``: every domain)."""

    def __init__(self, index: int, n_agents: int, ticks_per_sample: int, samples_per_domain: int, n_samples: int,
                 lead_ticks: int, dt: float, planner: dist.DelayedAgentPlanner, start: tuple[float, float],
                 book: PlanBook | None = None, event_samples: int = dist.EVENT_SAMPLES):  # fmt: skip
        super().__init__(index, n_agents, ticks_per_sample, com_period=1, events=None, book=book)
        if planner.agent != index - 1:
            raise ValueError(f"planner of agent {planner.agent + 1} given to agent {index}")
        self.homogeneous = True  # no team plans to follow
        self.own_cols = slice(0, 2)  # the book holds the agent's own plan only
        self.planner = planner
        self.neighbours = frozenset(b.neighbour + 1 for b in planner.bars)
        if not 1 <= event_samples <= samples_per_domain:
            raise ValueError(f"event_samples must be 1 … {samples_per_domain}, got {event_samples}")
        self.ticks_per_event = ticks_per_sample * event_samples
        self.n_samples, self.lead_ticks, self.dt = n_samples, lead_ticks, dt
        self.start = np.asarray(start, float)
        self.records: list[EventRecord] = []
        self.ignored = 0  # neighbour plans from a non-neighbour or a sender that is not the agent it names

    def event_sample(self, tick: int) -> int | None:
        """The event sample planned at this tick (every ``event_samples`` samples, ``lead_ticks`` before it; the
        first at tick 0), by the leader's rule (:func:`event_sample`) with the event period for the domain."""
        return event_sample(tick, self.lead_ticks, self.ticks_per_sample, self.ticks_per_event, self.n_samples)

    def plans_at(self, tick: int) -> bool:
        """Only at its events does the agent need its own state."""
        return self.event_sample(tick) is not None

    def take(self, inbox: Sequence[Delivery]) -> None:
        for d in inbox:
            m = d.message
            if not isinstance(m, NeighbourPlan):
                continue
            if m.agent in self.neighbours and sent_by_agent(d.envelope.sender, m.agent, self.n_agents):
                self.planner.receive(from_message(m))
            else:
                self.ignored += 1

    def plan_if_event(self, tick: int, own: tuple[float, Array, Array] | None = None) -> list[Publish]:
        k = self.event_sample(tick)
        if k is None:
            return []
        target = k * self.ticks_per_sample * self.dt
        if own is None:
            t0, x = target, np.concatenate([self.start, np.zeros(2)])
        else:
            t0, x = own[0], np.concatenate([np.asarray(own[1], float), np.asarray(own[2], float)])
        x = dist.predict_own(self.planner, x, t0, target, self.dt)
        age_ms = (target - t0) * 1e3
        name = self.name
        try:
            plan, message = self.planner.plan(k, x)
        except PlanningError as exc:
            self.records.append(EventRecord(k, tick, exc.status, math.nan, math.nan, age_ms))
            return [Publish(event_key(name), PlannerEvent(planner=name, sample=k, status=exc.status, event_ms=0.0,
                                                          solve_ms=0.0, state_age_ms=age_ms))]  # fmt: skip
        p = self.planner
        self.records.append(EventRecord(k, tick, "solved", p.event_ms, p.solve_ms, age_ms))
        self.book.hold(plan.sample, plan.states, plan.cops)
        return [
            Publish(event_key(name), PlannerEvent(planner=name, sample=k, status="solved", event_ms=p.event_ms,
                                                  solve_ms=p.solve_ms, state_age_ms=age_ms)),
            Publish(neighbour_plan_key(self.index),
                    to_message(self.index, message, p.sample_time, p.event_ms, p.solve_ms)),
        ]  # fmt: skip

    def com_report(self, tick: int, t: float, com: Array, com_vel: Array) -> list[Publish]:
        return []  # nobody needs the COM state: the neighbours get predictions

    def summary(self) -> dict[str, Any]:
        return {"plans_received": len(self.planner.heard), "ignored_neighbour_plans": self.ignored,
                "planner": summarize_events(self.records)}  # fmt: skip
