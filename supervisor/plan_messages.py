# SPDX-License-Identifier: Apache-2.0
"""A planner's results as bus messages: an event's :class:`~coloco.bus.protocol.PlannerEvent` and a
plan's :class:`~coloco.bus.protocol.PlanMessage` — the same for the leader's supervisor and for an
agent planning for itself (homogeneous deployment)."""

from __future__ import annotations

from coloco.bus.protocol import PlanMessage, PlannerEvent, event_key
from coloco.bus.role import Publish
from coloco.supervisor.event_planner import EventPlanner
from coloco.supervisor.mpc import Plan


def event_message(planner: str, events: EventPlanner) -> Publish:
    """The :class:`PlannerEvent` of ``events``' latest event, ready to publish."""
    e = events.events[-1]
    finite = e.status == "solved"
    return Publish(event_key(planner), PlannerEvent(
        planner=planner, sample=e.sample, status=e.status, event_ms=e.event_ms if finite else 0.0,
        solve_ms=e.solve_ms if finite else 0.0, state_age_ms=e.state_age_ms))  # fmt: skip


def plan_message(planner: str, plan: Plan, n_agents: int, state_age_ms: float) -> PlanMessage:
    """The :class:`PlanMessage` of ``planner``'s ``plan`` for a team of ``n_agents``, planned from states
    up to ``state_age_ms`` old."""
    return PlanMessage(planner=planner, sample=plan.sample, sample_time=plan.sample_time, n_agents=n_agents,
                       status="solved", event_ms=plan.event_ms, solve_ms=plan.solve_ms, state_age_ms=state_age_ms,
                       states=plan.states, cops=plan.cops)  # fmt: skip
