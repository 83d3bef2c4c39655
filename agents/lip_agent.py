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

from coloco.agents.plan_follower import PlanFollower
from coloco.bus.protocol import AgentState, CopCommand, cmd_key
from coloco.bus.role import Delivery, Publish, Role
from coloco.deploy.scenario import Scenario


class LIPAgentRole(Role):
    """Agent ``index`` (1-based) of a reduced-order team."""

    def __init__(self, scenario: Scenario, index: int, dt: float = 1e-3):
        self.follower = PlanFollower(scenario, index, dt)
        self.name = self.follower.name
        self.index = index
        self.own = slice(2 * (index - 1), 2 * index)
        self.state: AgentState | None = None
        self.cop = np.asarray(scenario.agents[index - 1].start, float).copy()
        self.sent_cop: np.ndarray | None = None
        self.uncovered_samples = 0
        self._last_uncovered = -1

    @property
    def events(self):
        """The agent's own planner (homogeneous deployment) or None."""
        return self.follower.events

    def subscriptions(self) -> Sequence[str]:
        return [f"state/{self.name}", *self.follower.subscriptions()]

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        for d in inbox:
            m = d.message
            if isinstance(m, AgentState) and m.agent == self.index and (self.state is None or m.tick > self.state.tick):
                self.state = m
        f = self.follower
        f.take(inbox)
        out: list[Publish] = []
        if self.state is not None:
            out += f.plan_if_event(tick, self.state.t, self.state.com, self.state.com_vel)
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
