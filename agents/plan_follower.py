# SPDX-License-Identifier: Apache-2.0
"""What every agent role does with plans, whatever its world: the part shared by the
reduced-order COP follower and the full-order whole-body controller.

- keeps the two newest plans (by event sample; an older plan than the newest held — reordered
  or duplicated — is ignored and counted; a late plan is used late);
- answers "which plan covers sample s" with the newest one that does;
- in the homogeneous deployment (Remark 4) runs its own planner at every event on its own
  state and the other agents' reported states, publishing the plan and the event for the log;
- reports its COM state every ``com_period_ms``, one tick before the period boundary so that on
  an ideal link it reaches the planners at the boundary.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from coloco.bus.protocol import PLAN_SUPERVISOR, ComState, PlanMessage, agent_role, com_key, sent_by_agent
from coloco.bus.role import Delivery, Publish, Role
from coloco.deploy.scenario import Scenario
from coloco.supervisor.role import event_message, make_event_planner, plan_message

Array = NDArray[np.float64]


@dataclass(frozen=True)
class HeldPlan:
    """A plan as an agent holds it: event sample, predicted states (N_h + 1, 4N), COPs (N_h, 2N)."""

    sample: int
    states: Array
    cops: Array

    def covers(self, sample: int) -> bool:
        return 0 <= sample - self.sample < len(self.cops)


class PlanFollower:
    """Plan bookkeeping of agent ``index`` (1-based)."""

    def __init__(self, scenario: Scenario, index: int, dt: float = 1e-3):
        if not 1 <= index <= scenario.n_agents:
            raise ValueError(f"agent index {index} outside 1 … {scenario.n_agents}")
        self.scenario = scenario
        self.index = index
        self.name = agent_role(index)
        self.dt = dt
        self.ticks_per_sample = round(scenario.gait.sample_time / dt)
        self.com_period = scenario.comms.com_period_ms
        self.homogeneous = scenario.deployment == "homogeneous"
        self.events = make_event_planner(scenario) if self.homogeneous else None
        self.plans: list[HeldPlan] = []
        self.plans_received = 0
        self.stale_plans = 0

    def subscriptions(self) -> list[str]:
        """The planning keys: the supervisor's plans, or (homogeneous) every agent's COM reports."""
        return ["com/agent/*"] if self.homogeneous else [PLAN_SUPERVISOR]

    def take(self, inbox: Sequence[Delivery]) -> None:
        """Absorb the plans and (homogeneous) the other agents' COM states of a tick's inbox."""
        n = self.scenario.n_agents
        for d in inbox:
            m = d.message
            if isinstance(m, PlanMessage) and not self.homogeneous:
                self._hold(m.sample, m.states, m.cops)
            elif (isinstance(m, ComState) and self.events is not None and m.agent != self.index
                  and sent_by_agent(d.envelope.sender, m.agent, n)):  # fmt: skip
                self.events.observe(m.agent - 1, m.t, m.com, m.com_vel)

    def plan_if_event(self, tick: int, own: tuple[float, Array, Array] | None = None) -> list[Publish]:
        """Homogeneous deployment: at an event tick, plan on the own state ``own = (t, com, com_vel)``
        and the others' reported ones.

        ``own`` is None before the world's first state has arrived (tick 0): the first domain is then
        planned from the scenario's starts, as the leader's supervisor plans it.
        """
        if self.events is None:
            return []
        if own is not None:
            self.events.observe(self.index - 1, *own)
        if not self.events.is_event(tick):
            return []
        plan = self.events.plan(tick)
        out = [event_message(self.name, self.events)]
        if plan is not None:
            self._hold(plan.sample, plan.states, plan.cops)
            age = self.events.events[-1].state_age_ms
            out.append(Publish(f"plan/{self.name}", plan_message(self.name, plan, self.scenario.n_agents, age)))
        return out

    def covering(self, sample: int) -> HeldPlan | None:
        """The newest plan held that covers ``sample``, if any."""
        for p in reversed(self.plans):
            if p.covers(sample):
                return p
        return None

    def report_due(self, tick: int) -> bool:
        """Is a COM report due at this tick (every ``com_period`` ticks)?"""
        return (tick + 1) % self.com_period == 0

    def com_report(self, tick: int, t: float, com: Array, com_vel: Array) -> list[Publish]:
        """The COM report due at this tick, if any (state of time ``t``)."""
        if not self.report_due(tick):
            return []
        return [Publish(com_key(self.index), ComState(agent=self.index, t=t, com=com, com_vel=com_vel))]

    def _hold(self, sample: int, states: Array, cops: Array) -> None:
        self.plans_received += 1
        if self.plans and sample <= self.plans[-1].sample:
            self.stale_plans += 1
            return
        self.plans = [*self.plans[-1:], HeldPlan(sample, np.asarray(states, float), np.asarray(cops, float))]

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"plans_received": self.plans_received, "stale_plans": self.stale_plans}
        if self.events is not None:
            out["planner"] = self.events.summary()
        return out


class FollowingAgentRole(Role):
    """Base of the agent roles: its own state from the world on ``state/agent/<i>`` (newest by
    tick, of type ``state_type``) and a :class:`PlanFollower` for everything about plans."""

    #: Message type of the world's state messages for this agent (``tick`` and ``agent`` fields).
    state_type: type = object

    def __init__(self, scenario: Scenario, index: int, dt: float = 1e-3):
        self.follower = PlanFollower(scenario, index, dt)
        self.name = self.follower.name
        self.index = index
        self.state: Any = None

    @property
    def events(self):
        """The agent's own planner (homogeneous deployment) or None."""
        return self.follower.events

    def subscriptions(self) -> Sequence[str]:
        return [f"state/{self.name}", *self.follower.subscriptions()]

    def absorb(self, inbox: Sequence[Delivery]) -> None:
        """Take the tick's inbox: the newest own state, plans, (homogeneous) the others' COM states."""
        for d in inbox:
            m = d.message
            newer = self.state is None or m.tick > self.state.tick if isinstance(m, self.state_type) else False
            if newer and m.agent == self.index:
                self.state = m
        self.follower.take(inbox)
