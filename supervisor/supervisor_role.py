# SPDX-License-Identifier: Apache-2.0
"""The ``supervisor`` role: the leader deployment's planner behind the bus (a thin shell)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from coloco.bus.keyexpr import covers_any
from coloco.bus.protocol import PLAN_SUPERVISOR, ComState, event_key, sent_by_agent
from coloco.bus.role import NEVER, Delivery, Publish, Role
from coloco.supervisor.event_planner import EventPlanner
from coloco.supervisor.plan_messages import event_message, plan_message


class SupervisorRole(Role):
    """Receives the agents' COM states, plans at every domain start (``events``), publishes the plan."""

    def __init__(self, events: EventPlanner, n_agents: int, subscriptions: Sequence[str], name: str = "supervisor"):
        self.name = name
        self.n_agents = n_agents
        self.events = events
        self._subscriptions = list(subscriptions)
        self._keys = (PLAN_SUPERVISOR, event_key(name))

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
        """It publishes its plan and event only at its planning events, and nothing else (so the world, which
        subscribes to commands only, never waits for it)."""
        if not covers_any(key, self._keys):
            return NEVER
        nxt = self.events.next_event_tick(tick)
        return NEVER if nxt is None else nxt

    def summary(self) -> dict[str, Any]:
        return self.events.summary()
