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
from coloco.bus.protocol import AgentState, CopCommand, cmd_key
from coloco.bus.role import Delivery, Publish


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

    def summary(self) -> dict[str, Any]:
        return {**self.follower.summary(), "uncovered_samples": self.cops.uncovered_samples}
