# SPDX-License-Identifier: Apache-2.0
"""The base of the agent roles: the agent's own state from the world and a
:class:`~coloco.agents.plan_follower.PlanFollower` for everything about plans."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from coloco.agents.plan_follower import PlanFollower
from coloco.bus.keyexpr import matches
from coloco.bus.protocol import com_key
from coloco.bus.role import NEVER, Delivery, Role
from coloco.supervisor.event_planner import EventPlanner


class FollowingAgentRole(Role):
    """Base of the agent roles: its own state from the world on ``state/agent/<i>`` (newest by
    tick, of type ``state_type``) and a :class:`PlanFollower` for everything about plans."""

    #: Message type of the world's state messages for this agent (``tick`` and ``agent`` fields).
    state_type: type = object

    def __init__(self, follower: PlanFollower, subscriptions: Sequence[str]):
        self.follower = follower
        self.name = follower.name
        self.index = follower.index
        self._subscriptions = list(subscriptions)
        self.state: Any = None

    @property
    def events(self) -> EventPlanner | None:
        """The agent's own planner (homogeneous deployment) or None."""
        return self.follower.events

    def subscriptions(self) -> Sequence[str]:
        return self._subscriptions

    def next_send_tick(self, key: str, tick: int) -> int:
        """A receiver subscribed to ``key`` hears this agent's COM reports only every ``com_period`` ticks,
        and (homogeneous deployment) its plans and events only at its planning events; anything else
        (commands to the world, diagnostics) may come every tick."""
        own = f"agent/{self.index}"
        if not any(matches(key, k) for k in (com_key(self.index), f"plan/{own}", f"event/{own}")):
            return tick + 1
        if any(matches(key, k) for k in (f"cmd/{own}", f"diag/{own}", f"state/{own}")):
            return tick + 1  # a wildcard that also covers a key sent every tick
        nxt = self.follower.next_report_tick(tick) if matches(key, com_key(self.index)) else NEVER
        events = self.follower.events
        if events is not None and (matches(key, f"plan/{own}") or matches(key, f"event/{own}")):
            upcoming = events.next_event_tick(tick)
            nxt = min(nxt, NEVER if upcoming is None else upcoming)
        return nxt

    def absorb(self, inbox: Sequence[Delivery]) -> None:
        """Take the tick's inbox: the newest own state, plans, (homogeneous) the others' COM states."""
        for d in inbox:
            m = d.message
            newer = self.state is None or m.tick > self.state.tick if isinstance(m, self.state_type) else False
            if newer and m.agent == self.index:
                self.state = m
        self.follower.take(inbox)
