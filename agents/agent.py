# SPDX-License-Identifier: Apache-2.0
"""One legged agent's low-level control: plans in, references, the QP controller, torques out.

:class:`LocomotionAgent` is what both full-order loops hold per robot — the bus role
(:mod:`coloco.agents.wbc_agent_role`) and the one-process loop of :mod:`coloco.deploy.run.fullorder` —
and its :meth:`~LocomotionAgent.tick` is the one per-robot step they share: plan book, domain
schedule, the late-plan rule, the optional one-tick prediction and the QP. Its inputs are the
robot's own state ``(q, v)`` (Pinocchio convention, :mod:`coloco.agents.dynamics`), the time
``t`` (s) and the plans put into its :attr:`~LocomotionAgent.book`; its outputs are joint torques
(N·m, canonical order) and per-tick diagnostics. It never sees the other agents' full states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from coloco.agents.controller_settings import LatePlan, ReferenceSettings, WbcGains, WbcSettings
from coloco.agents.dynamics import AgentDynamics
from coloco.agents.plan_book import PlanBook, plan_samples
from coloco.agents.references import DomainReference, MeasuredPose, ReferenceGenerator
from coloco.agents.wbc import TickDiagnostics, WholeBodyController
from coloco.models.gait import AgentGait
from coloco.models.robot import RobotDescription
from coloco.models.timing import Timing

Array = NDArray[np.float64]


@dataclass(frozen=True)
class MeasuredCom:
    """The reduced-order state an agent measures and reports to the planners: COM x-y position (m)
    and velocity (m/s), world frame, from its own kinematic model."""

    position: Array
    velocity: Array


@dataclass(frozen=True)
class StepSettings:
    """How :meth:`LocomotionAgent.tick` follows plans.

    Attributes:
        timing: the walk's ticks (dt, samples, domains).
        n_agents: team size (rows of a plan's states).
        walk_domains: domains of the gait schedule; settle domains continue the last one.
        late_plan: ``rebuild`` the current domain's references when a plan for its start arrives
            after it started, or ``keep`` the previous plan for it (a domain no plan covered takes
            the late plan at once).
        predict_delay: control the state one tick ahead (when the torques will act behind the bus).
        own_plans: the plans put into the book are the agent's own (states (N_h + 1, 4), COPs (N_h, 2):
            the distributed deployment, where it plans for itself), not the team's (4N and 2N columns).
    """

    timing: Timing
    n_agents: int
    walk_domains: int
    late_plan: LatePlan
    predict_delay: bool
    own_plans: bool = False


class LocomotionAgent:
    """References + whole-body QP for agent ``index`` (0-based) of a team (see the module docstring).

    Without ``step_settings`` only :meth:`start_domain` and :meth:`step` are usable (no schedule).
    """

    def __init__(self, index: int, gait: AgentGait, description: RobotDescription | None = None,
                 gains: WbcGains | None = None, settings: WbcSettings | None = None,
                 reference_settings: ReferenceSettings | None = None,
                 step_settings: StepSettings | None = None):  # fmt: skip
        self.index = index
        self.gait = gait
        self.dynamics = AgentDynamics(description)
        self.description = self.dynamics.description
        self.controller = WholeBodyController(self.description, gains, settings, self.dynamics)
        self.references = ReferenceGenerator(self.description, gait, reference_settings)
        self.reference: DomainReference | None = None
        self.step_settings = step_settings
        self.book = PlanBook()
        self.domain = 0
        self.domains_without_plan = 0
        self.late_rebuilds = 0
        self._plan_sample = -1
        self._domain_start_state: tuple[Array, Array] = (np.zeros(0), np.zeros(0))
        self._v_prev: Array | None = None

    def measure(self, q: ArrayLike, v: ArrayLike, with_load: bool = True) -> MeasuredCom:
        """COM x-y position and velocity at state ``(q, v)``: what the agent tracks and reports — with
        ``wbc.load_com_shift`` the COM of robot + estimated end-effector load — or, if not
        ``with_load``, the robot's own COM (its kinematic model, which is exact: the simulator
        loads the same description)."""
        self.dynamics.update(np.asarray(q, float), np.asarray(v, float))
        shift = self.controller.com_shift() if with_load else 0.0
        return MeasuredCom(self.dynamics.com[:2] + shift, self.dynamics.com_velocity[:2].copy())

    # -- the per-robot step of both loops --------------------------------------------------------
    def tick(self, tick: int, q: Array, v: Array, t: float) -> TickDiagnostics:
        """One control tick on the state ``(q, v)`` measured at tick ``tick``, time ``t`` (s).

        At each domain start the references are built from the newest plan in :attr:`book` covering
        the domain's first sample (without one the agent holds its measured COM); a plan for the
        current domain that arrived after it started is taken as :attr:`StepSettings.late_plan` says.
        """
        s = self._settings()
        domain = min(tick // s.timing.ticks_per_domain + 1, s.walk_domains)
        if domain != self.domain:
            self._start_planned_domain(domain, q, v)
        elif self._late_plan_for(domain) and (s.late_plan == "rebuild" or self._plan_sample < 0):
            # ('keep' still takes a late plan for a domain that had none)
            self._start_planned_domain(domain, q, v, late=True)
        if not s.predict_delay:
            return self.step(q, v, t)
        q_ctl, v_ctl, t_ctl = self._predicted(q, v, t)
        return self.step(q_ctl, v_ctl, t_ctl, measured=(q, v, t))

    def _settings(self) -> StepSettings:
        if self.step_settings is None:
            raise RuntimeError(f"agent {self.index}: tick() needs step_settings")
        return self.step_settings

    def _predicted(self, q: Array, v: Array, t: float) -> tuple[Array, Array, float]:
        """The state one tick ahead, when the torques will act (onboard-link delay compensation):
        ``q ⊕ v dt`` on the configuration manifold, ``v + v̇ dt`` with v̇ the finite difference of
        the last two measured velocities."""
        dt = self._settings().timing.dt
        v_prev, self._v_prev = self._v_prev, v
        acc = (v - v_prev) / dt if v_prev is not None else np.zeros_like(v)
        return pin.integrate(self.dynamics.model, q, v * dt), v + acc * dt, t + dt

    def _late_plan_for(self, domain: int) -> bool:
        """Has a plan for this domain's start arrived after the domain's references were built?"""
        plan = self.book.covering((domain - 1) * self._settings().timing.samples_per_domain)
        return plan is not None and plan.sample > self._plan_sample

    def _start_planned_domain(self, domain: int, q: Array, v: Array, late: bool = False) -> None:
        """Build the domain's references from the newest plan covering its start, the first sample
        being the COM measured at the domain start (continuity). A plan that arrives after the domain
        started rebuilds them as if it had arrived in time — from the state measured at the domain
        start, so the swing feet and the COM up to now are unchanged (a late plan is used late)."""
        if late:
            q, v = self._domain_start_state
        else:
            self._domain_start_state = (q.copy(), v.copy())
        s = self._settings()
        n_g = s.timing.samples_per_domain
        k = (domain - 1) * n_g
        plan = self.book.covering(k)
        if plan is None:
            self.domains_without_plan += 1
        else:
            self.late_rebuilds += late
        com = self.measure(q, v)
        column, columns = (0, 1) if s.own_plans else (self.index, s.n_agents)
        times, pos, vel = plan_samples(plan, column, columns, k, n_g, s.timing.sample_time,
                                       com.position, com.velocity)  # fmt: skip
        self.start_domain(domain, (domain - 1) * s.timing.ticks_per_domain * s.timing.dt, times, pos, vel, q, v)
        self.domain = domain
        self._plan_sample = plan.sample if plan is not None else -1

    # -- the cores ------------------------------------------------------------------------------
    def start_domain(self, domain: int, t0: float, plan_times: ArrayLike, plan_positions: ArrayLike,
                     plan_velocities: ArrayLike, q: ArrayLike, v: ArrayLike) -> DomainReference:  # fmt: skip
        """Rebuild the references for ``domain`` starting at ``t0`` (s) from this agent's part of the
        plan (times relative to ``t0`` in s, COM x-y positions (m) and velocities (m/s), world)."""
        dyn = self.dynamics
        dyn.update(np.asarray(q, float), np.asarray(v, float))
        pose = MeasuredPose(dyn.com.copy(), dyn.com_velocity.copy(), dyn.feet().copy())
        self.reference = self.references.build(domain, t0, plan_times, plan_positions, plan_velocities, pose)
        return self.reference

    def step(self, q: ArrayLike, v: ArrayLike, t: float,
             measured: tuple[ArrayLike, ArrayLike, float] | None = None) -> TickDiagnostics:  # fmt: skip
        """Torques and diagnostics for one tick; needs :meth:`start_domain` first. ``measured``: the
        measured state when ``(q, v, t)`` is a prediction (:meth:`WholeBodyController.step`)."""
        if self.reference is None:
            raise RuntimeError(f"agent {self.index}: no reference yet (call start_domain first)")
        return self.controller.step(q, v, t, self.reference, measured)

    @property
    def qp_failures(self) -> int:
        return self.controller.failures
