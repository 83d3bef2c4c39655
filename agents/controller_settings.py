# SPDX-License-Identifier: Apache-2.0
"""Settings of an agent's controller — the only place their defaults live: whole-body QP gains
(:class:`WbcGains`) and parameters (:class:`WbcSettings`, :mod:`coloco.agents.wbc`), and the shape of
the reference curves (:class:`ReferenceSettings`, :mod:`coloco.agents.references`). Plain values:
importing this module loads no solver or robot model."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from coloco.agents.task_rows import N_TASK_ROWS, ROW_COM, ROW_EE, ROW_TORSO, ROW_WRIST, foot_rows
from coloco.supervisor.planner_settings import MPCSettings

Array = NDArray[np.float64]
Gain = tuple[float, float]
LatePlan = Literal["rebuild", "keep"]


@dataclass(frozen=True)
class FollowSettings:
    """How an agent follows the planners over the links (scenario section ``comms``, docs/SCENARIOS.md).

    Attributes:
        com_period_ticks: the agent reports its COM state every this many 1 ms ticks.
        late_plan: what a full-order agent does with a plan for the current domain that arrives after the
            domain started: ``rebuild`` its references at once, or ``keep`` walking the previous plan.
    """

    com_period_ticks: int = 10
    late_plan: LatePlan = "rebuild"


@dataclass(frozen=True)
class WbcGains:
    """(K_P in 1/s², K_D in 1/s) per output group; FIELD-NOTES' working values."""

    com: Gain = (400.0, 40.0)
    torso: Gain = (400.0, 40.0)
    end_effector: Gain = (400.0, 40.0)
    wrist: Gain = (400.0, 40.0)
    swing_foot: Gain = (1500.0, 80.0)

    def __post_init__(self) -> None:
        for name in ("com", "torso", "end_effector", "wrist", "swing_foot"):
            kp, kd = getattr(self, name)
            if not (math.isfinite(kp) and math.isfinite(kd) and kp > 0 and kd > 0):
                raise ValueError(f"WbcGains.{name} must be two positive numbers (K_P, K_D), got {(kp, kd)!r}")

    def vectors(self) -> tuple[Array, Array]:
        """K_P, K_D (22,) in task-row layout."""
        kp, kd = np.zeros(N_TASK_ROWS), np.zeros(N_TASK_ROWS)
        groups = ((ROW_COM, self.com), (ROW_TORSO, self.torso), (ROW_EE, self.end_effector),
                  (slice(ROW_WRIST, ROW_WRIST + 1), self.wrist),
                  *((foot_rows(k), self.swing_foot) for k in range(4)))  # fmt: skip
        for rows, (p, d) in groups:
            kp[rows], kd[rows] = p, d
        return kp, kd


#: End-effector and wrist gains (K_P 1/s², K_D 1/s, critically damped) of the stiff arm setting: 6.25 × the
#: default K_P (a 2.5 × faster arm), the same for every controller of a comparison.
STIFF_ARM_GAIN: Gain = (2500.0, 100.0)


@dataclass(frozen=True)
class WbcSettings:
    """QP parameters.

    Attributes:
        defect_weight: ω, the weight of the output defect δ (paper: 1e7).
        force_weight: ε, a tiny weight on ‖F‖² (N⁻²) making the forces unique.
        friction: μ the controllers assume (the planners' :class:`MPCSettings` value; a scenario sets both with
            ``mpc.friction``); the pyramid's faces are at μ/√2 so it lies inside the cone.
        min_normal_force, max_normal_force: bounds on each stance foot's F_z (N).
        torque_scale: fraction of the URDF torque limits the QP may use (≤ 1).
        max_iter: PIQP iteration cap per tick.
        ee_relative_to_com: track the end effector relative to the COM (output ``p_ee − p_com``,
            reference the nominal offset) instead of its world position (reference desired COM + offset).
        load_filter_time: time constant (s) of the end-effector load estimate (:class:`EndEffectorLoadEstimator`);
            0 = no estimate. The estimate enters the QP's dynamics as a known end-effector force.
        load_com_shift: with an estimate, track and report the COM of robot + the load's vertical part
            (as if it were a point mass at the end effector) instead of the model COM.
        actuation_delay_ticks: ticks between the measured state a torque is computed from and the tick
            the world starts applying it — 0 in the one-process loop, 1 behind the bus (the world applies
            a command from the tick after it arrives). The load estimate pairs each measured interval
            with the torque that actually acted over it.
        arm_hold: the end-effector rows (3) track the three proximal arm joint angles (shoulder yaw, shoulder
            pitch, elbow pitch) to their nominal values instead of the end-effector position: the arm held
            rigid in joint space, as the world's weld holds it (``wbc.arm: locked``, docs/CONTROLLER.md).
    """

    defect_weight: float = 1e7
    force_weight: float = 1e-9
    friction: float = MPCSettings.friction
    min_normal_force: float = 0.0
    max_normal_force: float = 1000.0
    torque_scale: float = 1.0
    max_iter: int = 60
    ee_relative_to_com: bool = True
    load_filter_time: float = 0.2
    load_com_shift: bool = False
    load_in_qp: bool = True
    actuation_delay_ticks: int = 0
    arm_hold: bool = False

    def __post_init__(self) -> None:
        checks = {
            "defect_weight": self.defect_weight > 0,
            "force_weight": self.force_weight >= 0,
            "friction": self.friction > 0,
            "min_normal_force": self.min_normal_force >= 0,
            "max_normal_force": self.max_normal_force > self.min_normal_force,
            "torque_scale": 0 < self.torque_scale <= 1,
            "max_iter": self.max_iter >= 1,
            "load_filter_time": self.load_filter_time >= 0,
            "actuation_delay_ticks": self.actuation_delay_ticks >= 0,
        }
        for name, ok in checks.items():
            value = getattr(self, name)
            if not ok or not math.isfinite(value):
                raise ValueError(f"WbcSettings.{name} is out of range: {value!r}")


@dataclass(frozen=True)
class ReferenceSettings:
    """Shape of the reference curves.

    Attributes:
        com_order: order of the COM x-y least-squares fit (≥ 2; start position and velocity are exact).
        velocity_weight: weight (s²) of the plan's velocities against its positions in the COM fit.
        swing_order: order of the swing-foot curves (≥ 6: zero velocity/acceleration at both ends plus an apex).
        swing_apex: swing-foot height above the straight line at mid-swing (m).
        touchdown_offset: touchdown height relative to the estimated ground (m, negative = below).
        com_height: nominal COM height above the ground (m); None = the robot's nominal stance height.
    """

    com_order: int = 5
    velocity_weight: float = 0.01
    swing_order: int = 6
    swing_apex: float = 0.08
    touchdown_offset: float = 0.0
    com_height: float | None = None

    def __post_init__(self) -> None:
        if self.com_order < 2:
            raise ValueError(f"ReferenceSettings.com_order must be ≥ 2, got {self.com_order}")
        if self.swing_order < 6:
            raise ValueError(f"ReferenceSettings.swing_order must be ≥ 6, got {self.swing_order}")
        if not (math.isfinite(self.velocity_weight) and self.velocity_weight >= 0):
            raise ValueError(f"ReferenceSettings.velocity_weight must be ≥ 0, got {self.velocity_weight}")
        if not (math.isfinite(self.swing_apex) and self.swing_apex >= 0):
            raise ValueError(f"ReferenceSettings.swing_apex must be ≥ 0 m, got {self.swing_apex}")
        if not math.isfinite(self.touchdown_offset):
            raise ValueError("ReferenceSettings.touchdown_offset must be finite")
        if self.com_height is not None and not self.com_height > 0:
            raise ValueError(f"ReferenceSettings.com_height must be positive, got {self.com_height}")
