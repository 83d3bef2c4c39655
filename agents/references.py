# SPDX-License-Identifier: Apache-2.0
"""Desired evolution h_d(t) of one agent's outputs over one domain (paper Sec. 4, Eq. 13).

Rebuilt at every domain start from the supervisor's plan, the gait and the measured pose; all
positions in the world frame (m), times in seconds from the domain start:

- **COM x-y**: a Bézier curve (order :attr:`ReferenceSettings.com_order`) fitted by least squares
  to the plan's optimal COM positions *and* velocities at the samples of the coming domain
  (paper: "a Bézier polynomial … best fit to the optimal COM trajectory … for the current
  domain"). It starts exactly at the plan's first state, which is the measured COM position and
  velocity, and ends free, so the COM keeps moving across domain switches (FIELD-NOTES: stop-and-go
  costs ≈ 15 % more knee torque).
- **COM z**: the nominal COM height above the estimated ground, reached from the previous
  reference height by a cubic with zero end velocity (constant on flat ground).
- **Torso**: roll = pitch = 0, yaw = the agent's heading (a constant rotation; the controller
  tracks it on SO(3)).
- **Swing feet** (foot-sphere centres): rest-to-rest Bézier curves of order
  :attr:`ReferenceSettings.swing_order` ≥ 6 from the measured lift-off position to the gait's
  touchdown foothold at the estimated ground height, with zero velocity and acceleration at both
  ends and an apex :attr:`ReferenceSettings.swing_apex` above the straight-line midpoint.
  Stance feet hold their measured position (they are contact constraints, not outputs).
- **End effector**: the desired COM plus its nominal offset from the COM (rotated by the heading).
- **Wrist pitch**: the nominal wrist joint angle (a 3-D end-effector target leaves one arm joint
  free; FIELD-NOTES: without this output the robot fell in 1.9 s).

Every curve is written with one common Bézier order, so one Bernstein basis per tick evaluates
all of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from coloco.agents.controller_settings import ReferenceSettings
from coloco.agents.task_rows import N_TASK_ROWS, ROW_COM, ROW_EE, ROW_WRIST, foot_rows
from coloco.models.bezier import Bezier, EndCondition, fit_bezier, rest_to_rest
from coloco.models.gait import AgentGait
from coloco.models.robot import RobotDescription

Array = NDArray[np.float64]


@dataclass(frozen=True)
class MeasuredPose:
    """What the agent knows of itself at a domain start (world frame, from its own kinematics).

    ``com`` (3,) m, ``com_velocity`` (3,) m/s, ``feet`` (4, 3) foot-sphere centres in m
    (canonical leg order).
    """

    com: Array
    com_velocity: Array
    feet: Array


class DomainReference:
    """h_d(t) of every task row for one domain; see the module docstring.

    Task rows follow :mod:`coloco.agents.dynamics`: COM (3), torso (3: no position reference,
    zero angular velocity and acceleration), end effector (3), wrist joint (1), feet (4 × 3).
    :meth:`evaluate` fills preallocated arrays; :attr:`stance` says which feet are in contact.
    """

    def __init__(self, domain: int, t0: float, curves: Bezier, stance: tuple[bool, ...], yaw: float,
                 wrist: float, com_samples: tuple[Array, Array, Array] | None = None):  # fmt: skip
        if curves.dim != 18:
            raise ValueError(f"a domain reference needs 18 curve dimensions (COM, EE, 4 feet), got {curves.dim}")
        self.domain = domain
        self.t0 = float(t0)
        self.duration = curves.duration
        self.stance = tuple(bool(s) for s in stance)
        self.yaw = float(yaw)
        self.wrist = float(wrist)
        self.curves = curves
        #: The plan samples the COM curve was fitted to: times (s, from t0), positions (m), velocities (m/s).
        self.com_samples = com_samples
        c, n = curves.coefficients, curves.order
        T = curves.duration
        self._c0 = c
        self._c1 = n * np.diff(c, axis=0) / T
        self._c2 = (n - 1) * np.diff(self._c1, axis=0) / T if n >= 2 else np.zeros((1, 18))
        self._orders = (n, max(n - 1, 0), max(n - 2, 0))
        self._binom = [np.array([math.comb(m, k) for k in range(m + 1)], float) for m in self._orders]
        self._k = [np.arange(m + 1, dtype=float) for m in self._orders]
        self._rows = np.r_[np.arange(ROW_COM.start, ROW_COM.stop), np.arange(ROW_EE.start, ROW_EE.stop),
                           np.arange(foot_rows(0).start, N_TASK_ROWS)]  # fmt: skip
        self.position = np.zeros(N_TASK_ROWS)
        self.velocity = np.zeros(N_TASK_ROWS)
        self.acceleration = np.zeros(N_TASK_ROWS)
        self.position[ROW_WRIST] = self.wrist

    def phase(self, t: float) -> float:
        """Normalised time s ∈ [0, 1] of world time ``t`` (s) in this domain (clamped)."""
        return min(max((t - self.t0) / self.duration, 0.0), 1.0)

    def _basis(self, which: int, s: float) -> Array:
        m = self._orders[which]
        k = self._k[which]
        return self._binom[which] * s**k * (1.0 - s) ** (m - k)

    def evaluate(self, t: float) -> tuple[Array, Array, Array]:
        """h_d, ḣ_d, ḧ_d (22,) at world time ``t`` (s); arrays owned by this object, overwritten per call.

        Outside the domain the curves hold their end values with zero velocity and acceleration.
        """
        s_raw = (t - self.t0) / self.duration
        s = min(max(s_raw, 0.0), 1.0)
        rows = self._rows
        self.position[rows] = self._basis(0, s) @ self._c0
        if 0.0 <= s_raw <= 1.0:
            self.velocity[rows] = self._basis(1, s) @ self._c1
            self.acceleration[rows] = self._basis(2, s) @ self._c2
        else:
            self.velocity[rows] = 0.0
            self.acceleration[rows] = 0.0
        return self.position, self.velocity, self.acceleration

    def com(self, t: float) -> Array:
        """Desired COM (3,) at world time ``t`` (a copy)."""
        return self.evaluate(t)[0][ROW_COM].copy()


class ReferenceGenerator:
    """Builds one agent's :class:`DomainReference` at each domain start."""

    def __init__(self, description: RobotDescription, gait: AgentGait, settings: ReferenceSettings | None = None):
        self.description = description
        self.gait = gait
        self.settings = settings = settings or ReferenceSettings()
        self.duration = gait.schedule.domain_duration
        self.order = max(settings.swing_order, settings.com_order)
        self.com_height = settings.com_height or description.params.nominal_com_height
        c, s = math.cos(gait.yaw), math.sin(gait.yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        offsets = description.nominal_offsets
        self.ee_offset = rot @ offsets[description.ee_frame]
        self.wrist = float(description.nominal_joint_positions[description.joint_index("wrist_pitch")])
        self._last_com_z: float | None = None

    def build(self, domain: int, t0: float, plan_times: ArrayLike, plan_positions: ArrayLike,
              plan_velocities: ArrayLike, measured: MeasuredPose) -> DomainReference:  # fmt: skip
        """The reference of ``domain`` (1-based) starting at world time ``t0`` (s).

        ``plan_times`` (m,) are the plan's sample times relative to ``t0`` (s; the first is 0 and
        they should cover the domain, [0, T]); ``plan_positions``/``plan_velocities`` (m, 2) the
        agent's optimal COM x-y (m, m/s, world). Samples past the domain are ignored.
        """
        S, T, desc = self.settings, self.duration, self.description
        times = np.asarray(plan_times, float)
        keep = (times >= -1e-9) & (times <= T + 1e-9)
        times = np.clip(times[keep], 0.0, T)
        pos = np.asarray(plan_positions, float).reshape(-1, 2)[keep]
        vel = np.asarray(plan_velocities, float).reshape(-1, 2)[keep]
        if len(times) < 2:
            raise ValueError(f"domain {domain}: the plan must cover the domain with ≥ 2 samples, got {len(times)}")
        com_xy = fit_bezier(times, pos, S.com_order, T, velocities=vel, velocity_weight=S.velocity_weight,
                            start=EndCondition(position=pos[0], velocity=vel[0])).elevate(self.order)
        stance = self.gait.schedule.stance(domain)
        feet = np.asarray(measured.feet, float).reshape(4, 3)
        ground = self._ground_estimate(feet, stance)
        z_target = ground + self.com_height
        z_start = z_target if self._last_com_z is None else self._last_com_z
        self._last_com_z = z_target
        com_z = Bezier(np.array([z_start, z_start, z_target, z_target]), T).elevate(self.order)
        com = np.hstack([com_xy.coefficients, com_z.coefficients])
        _, touch = self.gait.feet(domain)
        foot_z = ground + desc.foot_radius + S.touchdown_offset
        foot_curves = []
        for k in range(4):
            if stance[k]:
                foot_curves.append(np.tile(feet[k], (self.order + 1, 1)))
            else:
                target = np.array([touch[k, 0], touch[k, 1], foot_z])
                swing = rest_to_rest(feet[k], target, T, self.order, apex=[0.0, 0.0, S.swing_apex])
                foot_curves.append(swing.coefficients)
        coefficients = np.hstack([com, com + self.ee_offset, *foot_curves])
        return DomainReference(domain, t0, Bezier(coefficients, T), stance, self.gait.yaw, self.wrist,
                               (times, pos, vel))

    def _ground_estimate(self, feet: Array, stance: tuple[bool, ...]) -> float:
        """Ground height (m) under the agent: mean contact height of the feet in stance at the domain start.

        Proprioceptive only (the terrain is unknown to the controller); the feet standing in this
        domain touched down at the end of the previous one.
        """
        idx = [k for k in range(4) if stance[k]]
        return float(np.mean(feet[idx, 2])) - self.description.foot_radius
