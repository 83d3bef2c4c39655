# SPDX-License-Identifier: Apache-2.0
"""The ``agent/<i>`` role of reduced-order runs: applies its part of the newest plan.

Each tick the agent takes its own state from the world (onboard), updates its plans
(:class:`~coloco.agents.plan_follower.PlanFollower`) and sends the world the COP of the sample in
which the command will take effect (one tick later on the onboard link), from the newest plan
covering that sample, whenever it changes. A sample no plan covers holds the last COP (counted;
the world clips it to the current support).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from coloco.agents.agent_role import FollowingAgentRole
from coloco.agents.plan_follower import PlanFollower
from coloco.bus.protocol import AgentState, CopCommand, cmd_key
from coloco.bus.role import Delivery, Publish


class LIPAgentRole(FollowingAgentRole):
    """Agent ``follower.index`` (1-based) of a reduced-order team; ``start`` its start COM x-y (m), the
    COP it holds until a plan covers a sample."""

    state_type = AgentState

    def __init__(self, follower: PlanFollower, start: tuple[float, float], subscriptions: Sequence[str]):
        super().__init__(follower, subscriptions)
        self.own = follower.own_cols
        self.cop = np.asarray(start, float).copy()
        self.sent_cop: np.ndarray | None = None
        self.uncovered_samples = 0
        self._last_uncovered = -1

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        self.absorb(inbox)
        f = self.follower
        out: list[Publish] = []
        own = None if self.state is None else (self.state.t, self.state.com, self.state.com_vel)
        out += f.plan_if_event(tick, own)
        sample = (tick + 1) // f.ticks_per_sample  # the command takes effect next tick
        plan = f.covering(sample)
        if plan is not None:
            self.cop = plan.cops[sample - plan.sample][self.own].copy()
        elif sample != self._last_uncovered:
            self.uncovered_samples += 1
            self._last_uncovered = sample
        if self.sent_cop is None or not np.array_equal(self.cop, self.sent_cop):
            out.append(Publish(cmd_key(self.index), CopCommand(agent=self.index, sample=sample, cop=self.cop)))
            self.sent_cop = self.cop.copy()
        if self.state is not None:
            out += f.com_report(tick, self.state.t, self.state.com, self.state.com_vel)
        return out

    def summary(self) -> dict[str, Any]:
        return {**self.follower.summary(), "uncovered_samples": self.uncovered_samples}
