# SPDX-License-Identifier: Apache-2.0
"""The base of the agent roles: the agent's own state from the world and a
:class:`~coloco.agents.plan_follower.PlanFollower` for everything about plans."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from coloco.agents.plan_follower import PlanFollower
from coloco.bus.role import Delivery, Role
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

    def absorb(self, inbox: Sequence[Delivery]) -> None:
        """Take the tick's inbox: the newest own state, plans, (homogeneous) the others' COM states."""
        for d in inbox:
            m = d.message
            newer = self.state is None or m.tick > self.state.tick if isinstance(m, self.state_type) else False
            if newer and m.agent == self.index:
                self.state = m
        self.follower.take(inbox)
