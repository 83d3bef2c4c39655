# SPDX-License-Identifier: Apache-2.0
"""What the PyBullet world simulates — the only place its defaults live: :class:`WorldConfig` (robots,
bars, payloads, friction, fall limits) and :class:`TerrainConfig` (flat ground or a seeded step
profile; :mod:`coloco.simhost.terrain` builds it). Plain values: importing this module loads no
physics engine. Metres, kilograms, seconds, radians; positions in the world frame."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from coloco.models.robot import RobotParams

TerrainKind = Literal["flat", "steps"]
#: Depth of the terrain boxes below their top face (m).
BOX_DEPTH = 0.5


@dataclass(frozen=True)
class TerrainConfig:
    """Ground description. Lengths in metres, along world x unless said otherwise."""

    kind: TerrainKind = "flat"
    #: Length of one step cell along x (m).
    cell_length: float = 0.25
    #: Heights a cell may take (m), drawn uniformly: the paper's ±1, ±2 cm.
    heights: tuple[float, ...] = (-0.02, -0.01, 0.01, 0.02)
    seed: int = 0
    #: The steps start here (m); the ground is flat at z = 0 before.
    start_x: float = 0.6
    #: Length of the stepped stretch (m); flat at z = 0 after ``start_x + length``.
    length: float = 8.0
    #: Ground friction coefficient as set in PyBullet (PyBullet multiplies the two bodies').
    lateral_friction: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in ("flat", "steps"):
            raise ValueError(f"TerrainConfig.kind must be 'flat' or 'steps', got {self.kind!r}")
        for name in ("cell_length", "length", "lateral_friction"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0.0:
                raise ValueError(f"TerrainConfig.{name} must be a positive number, got {value!r}")
        if not np.isfinite(self.start_x):
            raise ValueError(f"TerrainConfig.start_x must be finite, got {self.start_x!r}")
        if self.kind == "steps":
            if not self.heights or not all(np.isfinite(h) and abs(h) < BOX_DEPTH for h in self.heights):
                raise ValueError(f"TerrainConfig.heights must be finite values within ±{BOX_DEPTH} m, "
                                 f"got {self.heights!r}")
            if round(self.length / self.cell_length) < 1:
                raise ValueError("TerrainConfig.length must hold at least one cell")


@dataclass(frozen=True)
class WorldConfig:
    """What to simulate. Metres, kilograms, seconds, radians; positions in the world frame."""

    #: Torso-origin start (x, y) of each agent.
    starts: tuple[tuple[float, float], ...] = ((0.0, 0.0),)
    #: The bars as 0-based agent pairs (a, b), one bar per edge; None = the path (i, i + 1).
    edges: tuple[tuple[int, int], ...] | None = None
    #: Unknown payload per agent (kg), empty for none; one entry per agent otherwise.
    payloads: tuple[float, ...] = ()
    #: Payload box: full edge lengths and centre in the torso frame (on top of the torso).
    payload_size: tuple[float, float, float] = (0.30, 0.20, 0.10)
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.13)
    #: Hold a bar between the end effectors of the two agents of every edge (needs ≥ 2 agents to matter).
    bars: bool = True
    #: Mass of each bar (kg); 0 means "massless" (:data:`coloco.simhost.bars.MASSLESS_BAR_MASS`).
    bar_mass: float = 0.0
    bar_radius: float = 0.015
    #: Force cap of each bar pivot (N); PyBullet's default is 500 N.
    bar_max_force: float = 1.0e4
    #: Lock each robot's end effector to its torso: a ``JOINT_FIXED`` constraint from the torso to the
    #: end-effector link at their initial relative pose (a rigid weld of the arm; the controllers are not told).
    arm_weld: bool = False
    #: Force cap of each weld (N).
    arm_weld_max_force: float = 1.0e5
    terrain: TerrainConfig = field(default_factory=TerrainConfig)
    #: Foot–ground friction coefficient μ.
    foot_friction: float = 0.6
    time_step: float = 1.0e-3
    gravity: float = 9.81
    params: RobotParams = field(default_factory=RobotParams)
    #: Fallen if the torso origin is lower than this above the ground under it (m)…
    fall_height: float = 0.25
    #: … or the torso z axis tilts more than this from vertical (rad) …
    fall_tilt: float = 0.8
    #: … or a link above the knees touches the ground, or a shank has touched it this long (s).
    fall_shank_contact_s: float = 0.5

    def bar_edges(self) -> tuple[tuple[int, int], ...]:
        """The bars' agent pairs (0-based): ``edges``, or the path (i, i + 1)."""
        if self.edges is not None:
            return tuple(self.edges)
        return tuple((i, i + 1) for i in range(len(self.starts) - 1))

    def __post_init__(self) -> None:
        if not self.starts:
            raise ValueError("WorldConfig.starts must hold at least one (x, y) start")
        for k, start in enumerate(self.starts):
            if len(start) != 2 or not all(math.isfinite(c) for c in start):
                raise ValueError(f"WorldConfig.starts[{k}] must be a finite (x, y) pair, got {start!r}")
        if self.payloads and len(self.payloads) != len(self.starts):
            raise ValueError(f"WorldConfig.payloads has {len(self.payloads)} entries for {len(self.starts)} agents")
        for k, (a, b) in enumerate(self.bar_edges()):
            if not (0 <= a < len(self.starts) and 0 <= b < len(self.starts)) or a == b:
                raise ValueError(f"WorldConfig.edges[{k}] = ({a}, {b}) must join two different agents")
        if any(not math.isfinite(m) or m < 0.0 for m in self.payloads):
            raise ValueError(f"WorldConfig.payloads must be non-negative masses (kg), got {self.payloads!r}")
        if not math.isfinite(self.bar_mass) or self.bar_mass < 0.0:
            raise ValueError(f"WorldConfig.bar_mass must be a non-negative mass (kg), got {self.bar_mass!r}")
        for name in ("bar_radius", "bar_max_force", "foot_friction", "time_step", "gravity", "fall_height",
                     "fall_tilt", "fall_shank_contact_s", "arm_weld_max_force"):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"WorldConfig.{name} must be a positive number, got {value!r}")
        if min(self.payload_size) <= 0.0:
            raise ValueError(f"WorldConfig.payload_size must be positive, got {self.payload_size!r}")

    @property
    def n_agents(self) -> int:
        return len(self.starts)

    def payload(self, i: int) -> float:
        """Payload of agent ``i`` (kg)."""
        return float(self.payloads[i]) if self.payloads else 0.0
