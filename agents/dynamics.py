# SPDX-License-Identifier: Apache-2.0
"""Pinocchio terms of one agent per control tick: D⁻¹, H, task Jacobians and their drifts.

The controller's model is the agent's own URDF with a free-flyer root (no payload, no bar):
``q = [p_torso (3, world), quaternion xyzw (4), joints (16, canonical order)]``,
``v = [v_torso (3, torso frame), ω_torso (3, torso frame), q̇ (16)]`` (Pinocchio convention,
:mod:`coloco.models.state_map`). The dynamics (paper Eq. 14) are ``D(q) q̈ + H(q, q̇) = Y τ + J_cᵀ F``.

:meth:`AgentDynamics.update` fills, for every *task point* (COM, the four foot-sphere centres,
the end effector), its world position, world velocity ``J v``, Jacobian ``J`` (3, 22) with the
linear velocity in the world frame (Pinocchio ``LOCAL_WORLD_ALIGNED``), and drift ``J̇ q̇``
(the point's classical acceleration at ``q̈ = 0``, world frame). The torso's angular velocity
in the world frame is ``J_ω v`` with drift 0 (for a free flyer ``ω_world = R ω_local`` and
``d/dt(R ω_local) = R ω̇_local`` at ``q̈ = 0`` is zero). All arrays are preallocated and
overwritten in place at every update (read them, do not keep references across ticks).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from coloco.agents.task_rows import N_TASK_ROWS, ROW_COM, ROW_EE, ROW_TORSO, ROW_WRIST, foot_rows
from coloco.models.robot import RobotDescription

Array = NDArray[np.float64]


class AgentDynamics:
    """Pinocchio model of one agent and its per-tick terms (see the module docstring)."""

    def __init__(self, description: RobotDescription | None = None, urdf_path: str | None = None):
        self.description = desc = description or RobotDescription()
        path = urdf_path or (str(desc.urdf_path) if desc.urdf_path is not None else None)
        if path is None:
            self.model = pin.buildModelFromXML(desc.urdf(), pin.JointModelFreeFlyer())
        else:
            self.model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        names = tuple(self.model.names[2:])
        if names != desc.joint_names:
            raise RuntimeError(f"Pinocchio joint order {names} differs from the canonical {desc.joint_names}")
        self.nv = self.model.nv
        self.mass = float(pin.computeTotalMass(self.model))
        self.gravity = float(-self.model.gravity.linear[2])
        self._feet = [self.model.getFrameId(f) for f in desc.foot_frames]
        self._ee = self.model.getFrameId(desc.ee_frame)
        self._torso = self.model.getFrameId(desc.torso_frame)
        self._wrist_v = 6 + desc.joint_index("wrist_pitch")
        self._a0 = np.zeros(self.nv)
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        #: D⁻¹ (22, 22) and H (22,) (N, N·m per unit generalised coordinate).
        self.Minv = np.zeros((self.nv, self.nv))
        self.h = np.zeros(self.nv)
        #: Stacked task Jacobians (22, nv), drifts J̇q̇ (22,), positions (22,) and velocities J v (22,).
        #: Torso rows: angular velocity (no position; see :attr:`torso_rotation`). Wrist row: joint angle.
        self.J = np.zeros((N_TASK_ROWS, self.nv))
        self.drift = np.zeros(N_TASK_ROWS)
        self.position = np.zeros(N_TASK_ROWS)
        self.velocity = np.zeros(N_TASK_ROWS)
        #: Torso rotation matrix (3, 3), torso frame → world.
        self.torso_rotation = np.eye(3)
        self.J[ROW_WRIST, self._wrist_v] = 1.0
        self._check_minverse_symmetry()

    def _check_minverse_symmetry(self) -> None:
        q = self.description.nominal_configuration()
        Minv = pin.computeMinverse(self.model, self.data, q)
        self._symmetrize = not np.allclose(Minv, Minv.T)

    def update(self, q: Array, v: Array) -> None:
        """Recompute every term at the state ``(q (23,), v (22,))``."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, q, v, self._a0)
        pin.updateFramePlacements(m, d)
        pin.computeJointJacobians(m, d)
        pin.centerOfMass(m, d, q, v, self._a0)
        J, drift, pos = self.J, self.drift, self.position
        J[ROW_COM] = pin.jacobianCenterOfMass(m, d, False)
        drift[ROW_COM] = d.acom[0]
        pos[ROW_COM] = d.com[0]
        J[ROW_TORSO] = pin.getFrameJacobian(m, d, self._torso, self._lwa)[3:]
        self.torso_rotation[:] = d.oMf[self._torso].rotation
        pos[ROW_TORSO] = 0.0
        frames = ((ROW_EE, self._ee), *((foot_rows(k), f) for k, f in enumerate(self._feet)))
        for rows, fid in frames:
            J[rows] = pin.getFrameJacobian(m, d, fid, self._lwa)[:3]
            drift[rows] = pin.getFrameClassicalAcceleration(m, d, fid, self._lwa).linear
            pos[rows] = d.oMf[fid].translation
        pos[ROW_WRIST] = q[7 + self._wrist_v - 6]
        np.matmul(J, v, out=self.velocity)
        Minv = pin.computeMinverse(m, d, q)
        if self._symmetrize:
            Minv = np.triu(Minv) + np.triu(Minv, 1).T
        self.Minv[:] = Minv
        self.h[:] = pin.nonLinearEffects(m, d, q, v)

    # -- convenience views --------------------------------------------------------------------
    @property
    def com(self) -> Array:
        """Whole-body COM (3,) of the model, world frame (m)."""
        return self.position[ROW_COM]

    @property
    def com_velocity(self) -> Array:
        """COM velocity (3,), world frame (m/s)."""
        return self.velocity[ROW_COM]

    def foot(self, k: int) -> Array:
        """Foot-sphere centre (3,) of leg ``k`` (canonical order), world frame (m)."""
        return self.position[foot_rows(k)]

    def feet(self) -> Array:
        """All foot-sphere centres (4, 3), world frame (m)."""
        return self.position[10:22].reshape(4, 3)
