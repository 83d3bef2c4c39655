# SPDX-License-Identifier: Apache-2.0
"""The base of the agent roles: the agent's own state from the world and a
:class:`~coloco.agents.plan_follower.PlanFollower` for everything about plans."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from coloco.agents.plan_follower import PlanFollower
from coloco.bus.keyexpr import matches
from coloco.bus.protocol import cmd_key, com_key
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
        self._key_kinds: dict[str, tuple[bool, bool, bool, bool]] = {}

    @property
    def events(self) -> EventPlanner | None:
        """The agent's own planner (homogeneous deployment) or None."""
        return self.follower.events

    def subscriptions(self) -> Sequence[str]:
        return self._subscriptions

    def next_send_tick(self, key: str, tick: int) -> int:
        """A receiver subscribed to ``key`` hears this agent's COM reports only every ``com_period`` ticks,
        its commands to the world when :meth:`next_command_tick` says, (homogeneous deployment) its plans
        and events only at its planning events, its diagnostics every tick, and nothing else."""
        every, com, cmd, plan = self._kinds(key)
        if every:
            return tick + 1  # a key sent every tick (or a wildcard that also covers one)
        if not (com or cmd or plan):
            # A plain follower publishes on nothing else; the distributed and ADMM ones have keys of their own.
            return NEVER if type(self.follower) is PlanFollower else tick + 1
        nxt = self.follower.next_report_tick(tick) if com else NEVER
        if cmd:
            nxt = min(nxt, self.next_command_tick(tick))
        events = self.follower.events
        if events is not None and plan:
            upcoming = events.next_event_tick(tick)
            nxt = min(nxt, NEVER if upcoming is None else upcoming)
        return nxt

    def _kinds(self, key: str) -> tuple[bool, bool, bool, bool]:
        """Which of its keys a receiver expression covers: (diagnostics or state, COM, command, plan or event)."""
        kinds = self._key_kinds.get(key)
        if kinds is None:
            own = f"agent/{self.index}"
            kinds = self._key_kinds[key] = (
                matches(key, f"diag/{own}") or matches(key, f"state/{own}"), matches(key, com_key(self.index)),
                matches(key, cmd_key(self.index)), matches(key, f"plan/{own}") or matches(key, f"event/{own}"))
        return kinds

    def next_command_tick(self, tick: int) -> int:
        """The first tick after ``tick`` at which the agent may send the world a command, unless an input
        named by :meth:`send_triggers` arrives earlier (default: every tick)."""
        return tick + 1

    def absorb(self, inbox: Sequence[Delivery]) -> None:
        """Take the tick's inbox: the newest own state, plans, (homogeneous) the others' COM states."""
        for d in inbox:
            m = d.message
            newer = self.state is None or m.tick > self.state.tick if isinstance(m, self.state_type) else False
            if newer and m.agent == self.index:
                self.state = m
        self.follower.take(inbox)
