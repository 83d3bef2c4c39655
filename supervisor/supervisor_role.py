# SPDX-License-Identifier: Apache-2.0
"""The ``supervisor`` role: the leader deployment's planner behind the bus (a thin shell)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from coloco.bus.protocol import PLAN_SUPERVISOR, ComState, PlanMessage, PlannerEvent, event_key, sent_by_agent
from coloco.bus.role import NEVER, Delivery, Publish, Role
from coloco.supervisor.event_planner import EventPlanner
from coloco.supervisor.mpc import Plan


def event_message(planner: str, events: EventPlanner) -> Publish:
    """The :class:`PlannerEvent` of ``events``' latest event, ready to publish."""
    e = events.events[-1]
    finite = e.status == "solved"
    return Publish(event_key(planner), PlannerEvent(
        planner=planner, sample=e.sample, status=e.status, event_ms=e.event_ms if finite else 0.0,
        solve_ms=e.solve_ms if finite else 0.0, state_age_ms=e.state_age_ms))  # fmt: skip


def plan_message(planner: str, plan: Plan, n_agents: int, state_age_ms: float) -> PlanMessage:
    return PlanMessage(planner=planner, sample=plan.sample, sample_time=plan.sample_time, n_agents=n_agents,
                       status="solved", event_ms=plan.event_ms, solve_ms=plan.solve_ms, state_age_ms=state_age_ms,
                       states=plan.states, cops=plan.cops)  # fmt: skip


class SupervisorRole(Role):
    """Receives the agents' COM states, plans at every domain start (``events``), publishes the plan."""

    def __init__(self, events: EventPlanner, n_agents: int, subscriptions: Sequence[str], name: str = "supervisor"):
        self.name = name
        self.n_agents = n_agents
        self.events = events
        self._subscriptions = list(subscriptions)

    def subscriptions(self) -> Sequence[str]:
        return self._subscriptions

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        for d in inbox:
            m = d.message
            if isinstance(m, ComState) and sent_by_agent(d.envelope.sender, m.agent, self.n_agents):
                self.events.observe(m.agent - 1, m.t, m.com, m.com_vel)
        if not self.events.is_event(tick):
            return []
        plan = self.events.plan(tick)
        out = [event_message(self.name, self.events)]
        if plan is not None:
            age = self.events.events[-1].state_age_ms
            out.append(Publish(PLAN_SUPERVISOR, plan_message(self.name, plan, self.n_agents, age)))
        return out

    def next_send_tick(self, key: str, tick: int) -> int:
        """It publishes (plan and event) only at its planning events."""
        nxt = self.events.next_event_tick(tick)
        return NEVER if nxt is None else nxt

    def summary(self) -> dict[str, Any]:
        return self.events.summary()
