# SPDX-License-Identifier: Apache-2.0
"""Scenario sections of the full-order world (``world: pybullet``): bars, terrain, robot, whole-body controller.

Frozen dataclasses validated like the rest of a scenario (:mod:`coloco.deploy.config.schema`); every
key has a default, so reduced-order scenarios need none of them. Every key takes its default from
the settings it maps onto (:class:`~coloco.models.robot.RobotParams`, :mod:`coloco.agents.controller_settings`,
:mod:`coloco.simhost.world_config`), which hold the only values. docs/CONTROLLER.md explains the controller keys.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from coloco.agents.controller_settings import ReferenceSettings as _Refs
from coloco.agents.controller_settings import WbcGains as _Gains
from coloco.agents.controller_settings import WbcSettings as _Wbc
from coloco.deploy.config.schema import require
from coloco.models.robot import RobotParams as _Robot
from coloco.simhost.world_config import TerrainConfig as _Terrain
from coloco.simhost.world_config import TerrainKind
from coloco.simhost.world_config import WorldConfig as _World


@dataclass(frozen=True)
class BarSpec:
    """Bars between adjacent agents' end effectors in the full-order world (unknown to the controllers)."""

    enabled: bool = _World.bars
    #: Bar mass (kg); 0 = massless (the paper's nominal case; 0.5 kg in its robustness runs).
    mass_kg: float = _World.bar_mass

    def validate(self, file: str, path: str) -> None:
        require(0 <= self.mass_kg <= 100, file, f"{path}.mass_kg", f"must be in [0, 100] kg, got {self.mass_kg}")


@dataclass(frozen=True)
class TerrainSpec:
    """Ground of the full-order world: flat, or seeded random steps along x (paper: ±1, ±2 cm)."""

    kind: TerrainKind = _Terrain.kind
    heights_cm: tuple[float, ...] = tuple(round(h * 100.0, 9) for h in _Terrain.heights)
    #: Seed of the step heights; None (default): the scenario's ``seed`` (so a sweep's seeds draw the profiles).
    seed: int | None = None
    #: Length of one step cell along x (m).
    cell_m: float = _Terrain.cell_length
    #: The steps start at this x (m); flat before (where the robots start).
    start_x: float = _Terrain.start_x
    #: Length of the stepped stretch (m).
    length_m: float = _Terrain.length

    def validate(self, file: str, path: str) -> None:
        require(bool(self.heights_cm) and all(abs(h) <= 20 for h in self.heights_cm), file, f"{path}.heights_cm",
                f"must be a non-empty list of heights within ±20 cm, got {list(self.heights_cm)}")  # fmt: skip
        require(0.05 <= self.cell_m <= 5, file, f"{path}.cell_m", f"must be in [0.05, 5] m, got {self.cell_m}")
        require(0 < self.length_m <= 100, file, f"{path}.length_m", f"must be in (0, 100] m, got {self.length_m}")


@dataclass(frozen=True)
class RobotSpec:
    """Full-order agent parameters that scenarios may change (see :class:`coloco.models.robot.RobotParams`)."""

    #: Leg gearbox ratio: leg joint torque limit = motor limit × ratio (17.5 → 87.5 N·m, an assumption).
    gear_ratio: float = _Robot.gear_ratio
    #: Leg motor torque limit before the gearbox (N·m; the paper's ±5).
    motor_torque_limit: float = _Robot.motor_torque_limit
    #: Foot–ground friction coefficient of the simulated world (the controllers assume ``mpc.friction``).
    foot_friction: float = _World.foot_friction

    def validate(self, file: str, path: str) -> None:
        ranges = (("gear_ratio", 1.0, 200.0), ("motor_torque_limit", 0.1, 100.0), ("foot_friction", 0.05, 5.0))
        for name, lo, hi in ranges:
            v = getattr(self, name)
            require(lo <= v <= hi, file, f"{path}.{name}", f"must be in [{lo}, {hi}], got {v}")


@dataclass(frozen=True)
class WbcSpec:
    """Whole-body QP controller (paper Sec. 4): (K_P 1/s², K_D 1/s) per output group and QP settings.

    See :class:`coloco.agents.wbc.WbcGains`, :class:`coloco.agents.wbc.WbcSettings` and
    :class:`coloco.agents.references.ReferenceSettings` for the meaning of each key.
    """

    com: tuple[float, float] = _Gains.com
    torso: tuple[float, float] = _Gains.torso
    end_effector: tuple[float, float] = _Gains.end_effector
    wrist: tuple[float, float] = _Gains.wrist
    swing_foot: tuple[float, float] = _Gains.swing_foot
    defect_weight: float = _Wbc.defect_weight
    min_normal_force: float = _Wbc.min_normal_force
    swing_apex_m: float = _Refs.swing_apex
    touchdown_offset_m: float = _Refs.touchdown_offset
    #: Track the end effector relative to the COM rather than in the world (WbcSettings.ee_relative_to_com).
    ee_relative_to_com: bool = _Wbc.ee_relative_to_com
    #: Time constant (s) of the proprioceptive end-effector load estimate; 0 = none (WbcSettings.load_filter_time).
    load_filter_time_s: float = _Wbc.load_filter_time
    #: With an estimate: track and report the COM of robot + load instead of the robot's (WbcSettings.load_com_shift;
    #: off by default, docs/CONTROLLER.md "End-effector load estimate").
    load_com_shift: bool = _Wbc.load_com_shift
    #: With an estimate: put the load in the QP's dynamics (WbcSettings.load_in_qp).
    load_in_qp: bool = _Wbc.load_in_qp
    #: How strongly the arm couples the robot to its bar (docs/CONTROLLER.md "Arm stiffness"): ``compliant``
    #: uses ``end_effector`` and ``wrist`` as given; ``stiff`` replaces both by
    #: :data:`coloco.agents.wbc.STIFF_ARM_GAIN`; ``locked`` adds a rigid weld of the end effector to the
    #: torso in the world (and the stiff gains).
    arm: Literal["compliant", "stiff", "locked"] = "compliant"

    def validate(self, file: str, path: str) -> None:
        for name in ("com", "torso", "end_effector", "wrist", "swing_foot"):
            kp, kd = getattr(self, name)
            require(kp > 0 and kd > 0, file, f"{path}.{name}", f"needs positive (K_P, K_D), got {[kp, kd]}")
        require(self.defect_weight > 0, file, f"{path}.defect_weight", f"must be positive, got {self.defect_weight}")
        require(self.min_normal_force >= 0, file, f"{path}.min_normal_force",
                f"must be ≥ 0 N, got {self.min_normal_force}")  # fmt: skip
        require(0 <= self.swing_apex_m <= 0.3, file, f"{path}.swing_apex_m",
                f"must be in [0, 0.3] m, got {self.swing_apex_m}")  # fmt: skip
        require(abs(self.touchdown_offset_m) <= 0.05, file, f"{path}.touchdown_offset_m",
                f"must be within ±0.05 m, got {self.touchdown_offset_m}")  # fmt: skip
        require(0 <= self.load_filter_time_s <= 10, file, f"{path}.load_filter_time_s",
                f"must be in [0, 10] s, got {self.load_filter_time_s}")  # fmt: skip
