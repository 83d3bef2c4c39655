# SPDX-License-Identifier: Apache-2.0
"""The ``agent/<i>`` role of reduced-order runs: applies its part of the newest plan.

Each tick the agent takes its own state from the world (onboard), updates its plans
(:class:`~coloco.agents.plan_follower.PlanFollower`) and sends the world the COP its
:class:`~coloco.agents.cop_schedule.CopSchedule` commands, whenever it changes.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from coloco.agents.agent_role import FollowingAgentRole
from coloco.agents.cop_schedule import CopSchedule
from coloco.agents.plan_follower import PlanFollower
from coloco.bus.keyexpr import matches
from coloco.bus.protocol import AgentState, CopCommand, cmd_key, state_key
from coloco.bus.role import NEVER, Delivery, Publish


class LIPAgentRole(FollowingAgentRole):
    """Agent ``follower.index`` (1-based) of a reduced-order team; ``start`` its start COM x-y (m), the
    COP it holds until a plan covers a sample."""

    state_type = AgentState

    def __init__(self, follower: PlanFollower, start: tuple[float, float], subscriptions: Sequence[str]):
        super().__init__(follower, subscriptions)
        self.cops = CopSchedule(start, follower.own_cols, follower.ticks_per_sample)

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        self.absorb(inbox)
        f = self.follower
        out: list[Publish] = []
        own = None if self.state is None else (self.state.t, self.state.com, self.state.com_vel)
        out += f.plan_if_event(tick, own)
        command = self.cops.command(tick, f.covering)
        if command is not None:
            sample, cop = command
            out.append(Publish(cmd_key(self.index), CopCommand(agent=self.index, sample=sample, cop=cop)))
        if self.state is not None:
            out += f.com_report(tick, self.state.t, self.state.com, self.state.com_vel)
        return out

    def next_command_tick(self, tick: int) -> int:
        """The COP changes only where its sample changes or its plan does: at the next sample boundary, at the
        agent's own next planning event (homogeneous), or when a plan arrives (:meth:`send_triggers`). The
        distributed and ADMM followers change their plans in their own ways: no promise (every tick)."""
        if type(self.follower) is not PlanFollower:
            return tick + 1
        nxt = self.cops.next_sample_tick(tick)
        events = self.follower.events
        if events is not None:
            upcoming = events.next_event_tick(tick)
            nxt = min(nxt, NEVER if upcoming is None else upcoming)
        return nxt

    def send_triggers(self, key: str) -> Sequence[str]:
        """Following the supervisor's plans, a command may follow any delivery but the agent's own state (the COP
        depends only on the tick and the plans held); its own planner's plans come at its events."""
        if self.follower.homogeneous or not matches(key, cmd_key(self.index)):
            return ()
        return [s for s in self.subscriptions() if s != state_key(self.index)]

    def summary(self) -> dict[str, Any]:
        return {**self.follower.summary(), "uncovered_samples": self.cops.uncovered_samples}
