# SPDX-License-Identifier: Apache-2.0
"""One legged agent's low-level control: references from the supervisor's plan + the QP controller.

:class:`LocomotionAgent` is what a role process (or the one-process loop of
:mod:`coloco.deploy.fullorder`) holds per robot. Its inputs are the robot's own state ``(q, v)``
(Pinocchio convention, :mod:`coloco.agents.dynamics`), the time ``t`` (s) and, at each domain
start, the supervisor's plan; its outputs are joint torques (N·m, canonical order) and per-tick
diagnostics. It never sees the other agents' full states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from coloco.agents.dynamics import AgentDynamics
from coloco.agents.references import DomainReference, MeasuredPose, ReferenceGenerator, ReferenceSettings
from coloco.agents.wbc import TickDiagnostics, WbcGains, WbcSettings, WholeBodyController
from coloco.models.gait import AgentGait
from coloco.models.robot import RobotDescription

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ComState:
    """The reduced-order state an agent reports to the supervisor: COM x-y position (m) and
    velocity (m/s), world frame, from its own kinematic model."""

    position: Array
    velocity: Array


class LocomotionAgent:
    """References + whole-body QP for agent ``index`` of a team (see the module docstring)."""

    def __init__(self, index: int, gait: AgentGait, description: RobotDescription | None = None,
                 gains: WbcGains | None = None, settings: WbcSettings | None = None,
                 reference_settings: ReferenceSettings | None = None):  # fmt: skip
        self.index = index
        self.gait = gait
        self.dynamics = AgentDynamics(description)
        self.description = self.dynamics.description
        self.controller = WholeBodyController(self.description, gains, settings, self.dynamics)
        self.references = ReferenceGenerator(self.description, gait, reference_settings)
        self.reference: DomainReference | None = None

    def measure(self, q: ArrayLike, v: ArrayLike, with_load: bool = True) -> ComState:
        """COM x-y position and velocity at state ``(q, v)``: what the agent tracks and reports — with
        ``wbc.load_com_shift`` the COM of robot + estimated end-effector load — or, if not
        ``with_load``, the robot's own COM (its kinematic model, which is exact: the simulator
        loads the same description)."""
        self.dynamics.update(np.asarray(q, float), np.asarray(v, float))
        shift = self.controller.com_shift() if with_load else 0.0
        return ComState(self.dynamics.com[:2] + shift, self.dynamics.com_velocity[:2].copy())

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
