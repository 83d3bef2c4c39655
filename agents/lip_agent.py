# SPDX-License-Identifier: Apache-2.0
"""The ``agent/<i>`` role of reduced-order runs: applies its part of the newest plan.

Each tick the agent takes its own state from the world (onboard), keeps the two newest plans
(by event sample; a plan older than the newest held is ignored; a plan arriving late is used
late) and sends the world the COP of the sample in which the command will take effect (one tick
later on the onboard link), from the newest plan covering that sample, whenever it changes.
A sample no plan covers holds the last COP.
Every ``com_period`` ticks it reports its COM state on ``com/agent/<i>``, one tick before the
period boundary so that on an ideal link it arrives at the boundary.

In the homogeneous deployment (Remark 4) the agent also listens to the other agents' COM
states, runs its own planner at every domain start and applies its own rows of its own plan
(publishing the plan on ``plan/agent/<i>`` for the log).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from coloco.bus.protocol import (
    PLAN_SUPERVISOR,
    AgentState,
    ComState,
    CopCommand,
    PlanMessage,
    agent_role,
    cmd_key,
    com_key,
    sent_by_agent,
)
from coloco.bus.role import Delivery, Publish, Role
from coloco.deploy.scenario import Scenario
from coloco.supervisor.role import event_message, make_event_planner, plan_message


class LIPAgentRole(Role):
    """Agent ``index`` (1-based) of a reduced-order team."""

    def __init__(self, scenario: Scenario, index: int, dt: float = 1e-3):
        if not 1 <= index <= scenario.n_agents:
            raise ValueError(f"agent index {index} outside 1 … {scenario.n_agents}")
        self.index = index
        self.name = agent_role(index)
        self.scenario = scenario
        self.com_period = scenario.comms.com_period_ms
        self.ticks_per_sample = round(scenario.gait.sample_time / dt)
        self.own = slice(2 * (index - 1), 2 * index)
        start = np.asarray(scenario.agents[index - 1].start, float)
        self.state: AgentState | None = None
        self.plans: list[tuple[int, np.ndarray]] = []  # (event sample, cops), newest last, at most 2
        self.cop = start.copy()
        self.sent_cop: np.ndarray | None = None
        self.homogeneous = scenario.deployment == "homogeneous"
        self.events = make_event_planner(scenario) if self.homogeneous else None
        self.uncovered_samples = 0
        self._last_uncovered = -1
        self.plans_received = 0
        self.stale_plans = 0

    def subscriptions(self) -> Sequence[str]:
        subs = [f"state/{self.name}"]
        return [*subs, "com/agent/*"] if self.homogeneous else [*subs, PLAN_SUPERVISOR]

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        out: list[Publish] = []
        for d in inbox:
            m = d.message
            if isinstance(m, AgentState) and m.agent == self.index:
                if self.state is None or m.tick > self.state.tick:
                    self.state = m
            elif isinstance(m, PlanMessage) and not self.homogeneous:
                self._take_plan(m.sample, m.cops)
            elif (isinstance(m, ComState) and self.events is not None and m.agent != self.index
                  and sent_by_agent(d.envelope.sender, m.agent, self.scenario.n_agents)):  # fmt: skip
                self.events.observe(m.agent - 1, m.t, m.com, m.com_vel)
        if self.events is not None:
            if self.state is not None:
                self.events.observe(self.index - 1, self.state.t, self.state.com, self.state.com_vel)
            if self.events.is_event(tick):
                plan = self.events.plan(tick)
                out.append(event_message(self.name, self.events))
                if plan is not None:
                    self._take_plan(plan.sample, plan.cops)
                    age = self.events.events[-1].state_age_ms
                    out.append(Publish(f"plan/{self.name}", plan_message(self.name, plan, self.scenario.n_agents, age)))
        sample = (tick + 1) // self.ticks_per_sample  # the command takes effect next tick
        covering = [(k, c) for k, c in self.plans if 0 <= sample - k < len(c)]
        if covering:
            k, cops = covering[-1]
            self.cop = cops[sample - k][self.own].copy()
        elif sample != self._last_uncovered:
            self.uncovered_samples += 1
            self._last_uncovered = sample
        if self.sent_cop is None or not np.array_equal(self.cop, self.sent_cop):
            out.append(Publish(cmd_key(self.index), CopCommand(agent=self.index, sample=sample, cop=self.cop)))
            self.sent_cop = self.cop.copy()
        if self.state is not None and (tick + 1) % self.com_period == 0:
            s = self.state
            out.append(Publish(com_key(self.index), ComState(agent=self.index, t=s.t, com=s.com, com_vel=s.com_vel)))
        return out

    def _take_plan(self, sample: int, cops: np.ndarray) -> None:
        self.plans_received += 1
        if self.plans and sample <= self.plans[-1][0]:
            self.stale_plans += 1  # older than the one held (reordered or duplicated): ignored
            return
        self.plans = [*self.plans[-1:], (sample, np.asarray(cops, float))]

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"plans_received": self.plans_received, "stale_plans": self.stale_plans,
                               "uncovered_samples": self.uncovered_samples}  # fmt: skip
        if self.events is not None:
            out["planner"] = self.events.summary()
        return out
