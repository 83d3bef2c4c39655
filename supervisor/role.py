# SPDX-License-Identifier: Apache-2.0
"""The ``supervisor`` role: the leader deployment's planner behind the bus (a thin shell)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from coloco.bus.protocol import PLAN_SUPERVISOR, ComState, PlanMessage, PlannerEvent, event_key, sent_by_agent
from coloco.bus.role import Delivery, Publish, Role
from coloco.deploy.scenario import Scenario
from coloco.supervisor.event_planner import EventPlanner
from coloco.supervisor.mpc import Plan

TICK_S = 1e-3


def make_event_planner(scenario: Scenario) -> EventPlanner:
    """An :class:`EventPlanner` for ``scenario`` (leader or homogeneous agent alike), configured by its
    ``comms`` section; it predicts with the model its controller plans with."""
    ticks = round(scenario.gait.sample_time / TICK_S)
    n_samples = (scenario.domains + scenario.settle_domains) * scenario.gait.samples_per_domain
    network = scenario.network_model(for_planner=True) if scenario.controller == "supervisory" else None
    return EventPlanner(scenario.planner(), scenario.initial_state()[: 2 * scenario.n_agents].reshape(-1, 2),
                        ticks, scenario.gait.samples_per_domain, n_samples, TICK_S, scenario.comms.predict_stale,
                        network, scenario.plan_lead_ms(),
                        project_velocities=network is not None and scenario.world == "pybullet",
                        predict_model=scenario.comms.predict_model)  # fmt: skip


def event_message(planner: str, events: EventPlanner) -> Publish:
    """The :class:`PlannerEvent` of ``events``' latest event, ready to publish."""
    e = events.events[-1]
    finite = e.status == "solved"
    return Publish(event_key(planner), PlannerEvent(
        planner=planner, sample=e.sample, status=e.status, event_ms=e.event_ms if finite else 0.0,
        solve_ms=e.solve_ms if finite else 0.0, state_age_ms=e.state_age_ms))  # fmt: skip


def plan_message(planner: str, plan: Plan, n_agents: int, state_age_ms: float) -> PlanMessage:
    return PlanMessage(planner=planner, sample=plan.sample, sample_time=plan.sample_time, n_agents=n_agents,
                       status="solved", event_ms=plan.event_ms, solve_ms=plan.solve_ms, state_age_ms=state_age_ms,
                       states=plan.states, cops=plan.cops)  # fmt: skip


class SupervisorRole(Role):
    """Receives the agents' COM states, plans at every domain start, publishes the plan."""

    def __init__(self, scenario: Scenario, name: str = "supervisor"):
        self.name = name
        self.scenario = scenario
        self.events = make_event_planner(scenario)

    def subscriptions(self) -> Sequence[str]:
        return ["com/agent/*"]

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        for d in inbox:
            m = d.message
            if isinstance(m, ComState) and sent_by_agent(d.envelope.sender, m.agent, self.scenario.n_agents):
                self.events.observe(m.agent - 1, m.t, m.com, m.com_vel)
        if not self.events.is_event(tick):
            return []
        plan = self.events.plan(tick)
        out = [event_message(self.name, self.events)]
        if plan is not None:
            age = self.events.events[-1].state_age_ms
            out.append(Publish(PLAN_SUPERVISOR, plan_message(self.name, plan, self.scenario.n_agents, age)))
        return out

    def summary(self) -> dict[str, Any]:
        return self.events.summary()
