# SPDX-License-Identifier: Apache-2.0
"""Both full-order loops run one per-robot step (:meth:`LocomotionAgent.tick`): the states and plans
``coloco full`` fed its agents, delivered to the bus agent role instead, give the same torques."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from coloco.agents.agent import LocomotionAgent
from coloco.agents.plan_follower import PlanFollower
from coloco.agents.wbc_agent_role import WBCAgentRole
from coloco.bus.envelope import Envelope
from coloco.bus.messages import Message
from coloco.bus.protocol import PLAN_SUPERVISOR, FullState, PlanMessage, TorqueCommand, state_key, subscriptions
from coloco.bus.role import Delivery
from coloco.deploy.assemble import agent_controller, full_order, timing
from coloco.deploy.config.scenario import parse_scenario
from coloco.deploy.run.fullorder import run_fullorder

DOMAINS = 2


def _scenario():
    agents = [{"start": [0.0, 0.0]}, {"start": [0.0, 1.0]}]
    return parse_scenario({"name": "one-step", "world": "pybullet", "agents": agents, "step": [0.05, 0.0],
                           "domains": 6, "bars": {"mass_kg": 0.5}})  # fmt: skip


@pytest.fixture(scope="module")
def fullorder_inputs() -> tuple[Any, list[list[tuple[int, np.ndarray, np.ndarray, float]]]]:
    """A 2-domain ``coloco full`` run and, per agent, the (tick, q, v, t) its loop passed to the step."""
    seen: dict[int, list[tuple[int, np.ndarray, np.ndarray, float]]] = {}
    original = LocomotionAgent.tick

    def spy(self: LocomotionAgent, tick: int, q: np.ndarray, v: np.ndarray, t: float):
        seen.setdefault(self.index, []).append((tick, q.copy(), v.copy(), t))
        return original(self, tick, q, v, t)

    mp = pytest.MonkeyPatch()
    mp.setattr(LocomotionAgent, "tick", spy)
    try:
        result = run_fullorder(_scenario(), domains=DOMAINS)
    finally:
        mp.undo()
    return result, [seen[i] for i in sorted(seen)]


def _delivery(key: str, sender: str, message: Message, tick: int) -> Delivery:
    env = Envelope("one-step", key, sender, 0, tick, 0, message.TYPE, message.VERSION, {})
    return Delivery(env, message, tick)


def _bus_role(index: int, behind_bus: bool) -> WBCAgentRole:
    full, desc = full_order(_scenario())
    agent = agent_controller(full, desc, index - 1, behind_bus=behind_bus)
    follower = PlanFollower(index, full.n_agents, timing(full).ticks_per_sample, full.comms.com_period_ms,
                            book=agent.book)  # fmt: skip
    return WBCAgentRole(follower, agent, subscriptions(f"agent/{index}", "pybullet", "leader"))


def _drive(role: WBCAgentRole, inputs, plans) -> np.ndarray:
    """The role's torques, tick by tick, for the states ``inputs`` and each domain's plan at its first tick."""
    ticks_per_domain = timing(_scenario()).ticks_per_domain
    taus = []
    for tick, q, v, t in inputs:
        inbox = [_delivery(state_key(role.index), "simhost", FullState(agent=role.index, tick=tick, t=t, q=q, v=v),
                           tick)]  # fmt: skip
        plan = plans[tick // ticks_per_domain] if tick % ticks_per_domain == 0 else None
        if plan is not None:
            inbox.append(_delivery(PLAN_SUPERVISOR, "supervisor", PlanMessage(
                planner="supervisor", sample=plan.sample, sample_time=plan.sample_time, n_agents=2, status="solved",
                event_ms=0.0, solve_ms=0.0, state_age_ms=0.0, states=plan.states, cops=plan.cops), tick))  # fmt: skip
        (cmd,) = [p.message for p in role.on_tick(tick, inbox) if isinstance(p.message, TorqueCommand)]
        taus.append(cmd.tau)
    return np.array(taus)


@pytest.mark.parametrize("index", [1, 2])
def test_the_bus_agent_on_coloco_full_inputs_gives_its_torques(fullorder_inputs, index: int) -> None:
    result, inputs = fullorder_inputs
    assert result.record.ticks == DOMAINS * 320 and all(p is not None for p in result.record.plans)
    mine = inputs[index - 1]
    assert [tick for tick, *_ in mine] == list(range(result.record.ticks))
    taus = _drive(_bus_role(index, behind_bus=False), mine, result.record.plans)
    np.testing.assert_array_equal(taus, result.record.tau[:, index - 1])


def test_behind_the_bus_the_same_step_controls_the_predicted_state(fullorder_inputs) -> None:
    """The one difference of the bus agents is configuration (one-tick prediction, actuation delay), not code."""
    result, inputs = fullorder_inputs
    taus = _drive(_bus_role(1, behind_bus=True), inputs[0][:50], result.record.plans)
    assert np.all(np.isfinite(taus)) and not np.array_equal(taus, result.record.tau[:50, 0])
    agent = _bus_role(1, behind_bus=True).agent
    assert agent.step_settings is not None and agent.step_settings.predict_delay
    assert dataclasses.replace(agent.step_settings, predict_delay=False) == \
        _bus_role(1, behind_bus=False).agent.step_settings  # fmt: skip
