# SPDX-License-Identifier: Apache-2.0
"""The ``agent/<i>`` role of full-order runs: the whole-body QP controller at 1 kHz behind the bus.

Each tick the agent takes its own full state from the world (onboard link), updates its plans
(:class:`~coloco.agents.plan_follower.PlanFollower`), and at every domain start rebuilds its
references (:class:`~coloco.agents.agent.LocomotionAgent`) from the newest plan covering that
domain — a plan made one domain earlier still covers it (plans span ``horizon_domains`` = 2),
and without any plan the agent holds its measured COM. Then it solves its QP (19) and sends
the torques (applied by the world from the next tick) with the tick's diagnostics; every
``com_period_ms`` it reports its COM x-y state from its own kinematic model.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from coloco.agents.agent import LocomotionAgent
from coloco.agents.plan_follower import FollowingAgentRole, HeldPlan
from coloco.bus.protocol import AgentDiagnostics, FullState, TorqueCommand, cmd_key, diag_key
from coloco.bus.role import Delivery, Publish
from coloco.deploy.fullorder import controller_parts, fullorder_scenario, robot_params
from coloco.deploy.scenario import Scenario
from coloco.models.robot import RobotDescription

Array = np.ndarray


def plan_samples(plan: HeldPlan | None, i: int, n: int, k: int, n_g: int, T_s: float, com: np.ndarray,
                 com_vel: np.ndarray) -> tuple[Array, Array, Array]:  # fmt: skip
    """Agent i's (0-based) planned COM samples k … k + n_g: times from sample k (s), x-y (m), velocities (m/s).

    The first sample is the measured COM (continuity at the domain start); samples the plan does
    not cover hold its last state at rest; without a plan the agent holds its measured COM.
    """
    times = np.arange(n_g + 1) * T_s
    if plan is None:
        return times, np.tile(com[:2], (n_g + 1, 1)), np.zeros((n_g + 1, 2))
    rel = np.arange(k, k + n_g + 1) - plan.sample
    j = np.clip(rel, 0, len(plan.states) - 1)
    pos = plan.states[j, 2 * i : 2 * i + 2].copy()
    vel = plan.states[j, 2 * n + 2 * i : 2 * n + 2 * i + 2].copy()
    vel[rel > len(plan.states) - 1] = 0.0
    pos[0], vel[0] = com[:2], com_vel[:2]
    return times, pos, vel


class WBCAgentRole(FollowingAgentRole):
    """Agent ``index`` (1-based) of a full-order team."""

    state_type = FullState

    def __init__(self, scenario: Scenario, index: int, dt: float = 1e-3):
        desc = RobotDescription(robot_params(scenario))
        self.scenario = fullorder_scenario(scenario, desc)
        super().__init__(self.scenario, index, dt)
        self.dt = dt
        gains, settings, refs = controller_parts(self.scenario)
        settings = dataclasses.replace(settings, actuation_delay_ticks=1)  # applied from the tick after it arrives
        self.agent = LocomotionAgent(index - 1, self.scenario.team().agents[index - 1], desc, gains, settings, refs)
        self.ticks_per_domain = self.follower.ticks_per_sample * self.scenario.gait.samples_per_domain
        self.domain = 0
        self.domains_without_plan = 0
        self.late_rebuilds = 0
        self._plan_sample = -1
        self._domain_start_state: tuple[np.ndarray, np.ndarray] = (np.zeros(0), np.zeros(0))
        self.predict_delay = True
        self.rebuild_late = self.scenario.comms.late_plan == "rebuild"
        self._model = self.agent.dynamics.model
        self._v_prev: np.ndarray | None = None

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        self.absorb(inbox)
        f = self.follower
        if self.state is None:  # tick 0: no state yet; the homogeneous planner plans domain 1 from the starts
            return f.plan_if_event(tick)
        q, v, t = self.state.q, self.state.v, self.state.t
        out: list[Publish] = []
        com = self.agent.measure(q, v) if f.homogeneous or f.report_due(tick) else None
        if com is not None and f.homogeneous:
            out += f.plan_if_event(tick, (t, com.position, com.velocity))
        domain = min(tick // self.ticks_per_domain + 1, self.scenario.domains)
        if domain != self.domain:
            self._start_domain(domain, q, v)
        elif self._late_plan_for(domain) and (self.rebuild_late or self._plan_sample < 0):
            self._start_domain(domain, q, v, late=True)  # ('keep' still takes a plan for a domain that had none)
        q_ctl, v_ctl, t_ctl = self._predicted(q, v, t)
        diag = self.agent.step(q_ctl, v_ctl, t_ctl, measured=(q, v, t))
        dyn = self.agent.dynamics
        ref = self.agent.reference
        out.append(Publish(cmd_key(self.index), TorqueCommand(agent=self.index, tick=self.state.tick, tau=diag.tau)))
        delta_norm = diag.delta_norm if np.isfinite(diag.delta_norm) else -1.0  # −1: no QP solution this tick
        out.append(Publish(diag_key(self.index), AgentDiagnostics(
            agent=self.index, tick=self.state.tick, domain=domain, status=diag.status, fallback=diag.fallback,
            delta_norm=delta_norm, iterations=diag.iterations, solve_ms=diag.solve_ms, model_ms=diag.model_ms,
            tick_ms=diag.tick_ms, y=diag.y, ydot=diag.ydot, com=dyn.com,
            com_ref=ref.position[:3] if ref is not None else dyn.com,
            forces=np.nan_to_num(diag.forces.ravel()))))  # fmt: skip
        if com is not None and f.report_due(tick):
            out += f.com_report(tick, t, com.position, com.velocity)
        return out

    def _predicted(self, q: np.ndarray, v: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """The state one tick ahead, when the torques will act (onboard-link delay compensation):
        ``q ⊕ v dt`` on the configuration manifold, ``v + v̇ dt`` with v̇ the finite difference of
        the last two measured velocities. Off when ``predict_delay`` is set to False."""
        v_prev, self._v_prev = self._v_prev, v
        if not self.predict_delay:
            return q, v, t
        acc = (v - v_prev) / self.dt if v_prev is not None else np.zeros_like(v)
        return pin.integrate(self._model, q, v * self.dt), v + acc * self.dt, t + self.dt

    def _late_plan_for(self, domain: int) -> bool:
        """Has a plan for this domain's start arrived after the domain's references were built?"""
        k = (domain - 1) * self.scenario.gait.samples_per_domain
        plan = self.follower.covering(k)
        return plan is not None and plan.sample > self._plan_sample

    def _start_domain(self, domain: int, q: np.ndarray, v: np.ndarray, late: bool = False) -> None:
        """Build the domain's references from the newest plan covering its start, the first sample
        being the COM measured at the domain start (continuity). A plan that arrives after the domain
        started rebuilds them as if it had arrived in time — from the state measured at the domain
        start, so the swing feet and the COM up to now are unchanged (a late plan is used late)."""
        if late:
            q, v = self._domain_start_state
        else:
            self._domain_start_state = (q.copy(), v.copy())
        s = self.scenario
        n_g = s.gait.samples_per_domain
        k = (domain - 1) * n_g
        plan = self.follower.covering(k)
        if plan is None:
            self.domains_without_plan += 1
        else:
            self.late_rebuilds += late
        com = self.agent.measure(q, v)
        times, pos, vel = plan_samples(plan, self.index - 1, s.n_agents, k, n_g, s.gait.sample_time,
                                       com.position, com.velocity)  # fmt: skip
        self.agent.start_domain(domain, (domain - 1) * self.ticks_per_domain * self.dt, times, pos, vel, q, v)
        self.domain = domain
        self._plan_sample = plan.sample if plan is not None else -1

    def summary(self) -> dict[str, Any]:
        return {**self.follower.summary(), "domains_without_plan": self.domains_without_plan,
                "late_rebuilds": self.late_rebuilds, "qp_failures": self.agent.qp_failures}  # fmt: skip
