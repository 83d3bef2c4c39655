# SPDX-License-Identifier: Apache-2.0
"""A minimal kinematic tree: links, revolute/fixed joints, forward kinematics, centre of mass.

This is the data :mod:`coloco.models.robot` turns into URDF, and a small numpy forward
kinematics over it. Conventions match URDF with every joint origin's ``rpy = 0``: the child
frame of joint ``j`` is ``T_parent · Trans(origin_j) · Rot(axis_j, q_j)``. All inertias are
diagonal about the link's COM in the link frame's axes (inertial ``rpy = 0``), which keeps
PyBullet's inertial frames parallel to the link frames.

The forward kinematics here is independent of Pinocchio and PyBullet: the tests use it as a
third opinion, and :class:`~coloco.models.robot.RobotDescription` uses it to solve the nominal
stance without loading any simulator.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Vec3 = tuple[float, float, float]
ShapeKind = Literal["box", "cylinder", "sphere"]
JointKind = Literal["revolute", "fixed"]


@dataclass(frozen=True)
class Shape:
    """A geometric primitive placed in its link frame.

    ``size`` is ``(x, y, z)`` full edge lengths for a box, ``(radius, length)`` for a cylinder
    (URDF cylinders run along their local z; ``rpy`` turns them), ``(radius,)`` for a sphere.
    Metres and radians (URDF roll-pitch-yaw).
    """

    kind: ShapeKind
    size: tuple[float, ...]
    origin: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class LinkSpec:
    """A rigid link: mass (kg), COM in the link frame (m), diagonal inertia about the COM (kg·m²)."""

    name: str
    mass: float
    com: Vec3
    inertia: Vec3
    visual: Shape | None = None
    collision: Shape | None = None
    material: str = "grey"


@dataclass(frozen=True)
class JointSpec:
    """A joint from ``parent`` to ``child`` link; ``origin`` in the parent frame (m), unit ``axis``.

    Revolute joints carry position limits (rad), an effort limit (N·m) and a velocity limit
    (rad/s); fixed joints ignore them.
    """

    name: str
    kind: JointKind
    parent: str
    child: str
    origin: Vec3
    axis: Vec3 = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 0.0
    velocity: float = 0.0


@dataclass(frozen=True)
class KinematicTree:
    """Links and joints in depth-first order (each joint after its parent link's joint)."""

    links: tuple[LinkSpec, ...]
    joints: tuple[JointSpec, ...]

    @property
    def root(self) -> str:
        """Name of the root link (the floating base)."""
        return self.links[0].name

    @property
    def actuated_joints(self) -> tuple[JointSpec, ...]:
        """The revolute joints, in tree order."""
        return tuple(j for j in self.joints if j.kind == "revolute")

    @property
    def total_mass(self) -> float:
        """Sum of all link masses (kg)."""
        return float(sum(link.mass for link in self.links))

    def link(self, name: str) -> LinkSpec:
        """The link called ``name``; ``KeyError`` names it if absent."""
        for link in self.links:
            if link.name == name:
                return link
        raise KeyError(f"no link named {name!r}")

    def forward_kinematics(
        self,
        joint_positions: Mapping[str, float],
        base_position: Sequence[float] = (0.0, 0.0, 0.0),
        base_rotation: Array | None = None,
    ) -> dict[str, tuple[Array, Array]]:
        """World pose ``(R (3, 3), p (3,))`` of every link frame.

        ``joint_positions`` maps revolute joint names to angles (rad); missing joints are 0.
        ``base_position`` is the root link frame's origin in the world (m), ``base_rotation``
        its orientation (identity if None).
        """
        R0 = np.eye(3) if base_rotation is None else np.asarray(base_rotation, float)
        poses: dict[str, tuple[Array, Array]] = {self.root: (R0, np.asarray(base_position, float))}
        for j in self.joints:
            R_parent, p_parent = poses[j.parent]
            p = p_parent + R_parent @ np.asarray(j.origin, float)
            R = R_parent
            if j.kind == "revolute":
                R = R_parent @ axis_angle(j.axis, float(joint_positions.get(j.name, 0.0)))
            poses[j.child] = (R, p)
        return poses

    def center_of_mass(self, poses: Mapping[str, tuple[Array, Array]]) -> Array:
        """Whole-body COM (3,) in the world (m) for link poses from :meth:`forward_kinematics`."""
        total = np.zeros(3)
        for link in self.links:
            R, p = poses[link.name]
            total += link.mass * (p + R @ np.asarray(link.com, float))
        return total / self.total_mass


def axis_angle(axis: Sequence[float], angle: float) -> Array:
    """Rotation matrix (3, 3) of ``angle`` (rad) about the unit vector ``axis`` (Rodrigues)."""
    k = np.asarray(axis, float)
    k = k / np.linalg.norm(k)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


# -- inertias of uniform solids about their COM, axes along the link frame ---------------------
def box_inertia(mass: float, size: Sequence[float]) -> Vec3:
    """Diagonal inertia (kg·m²) of a uniform box with full edge lengths ``size = (x, y, z)`` (m)."""
    x, y, z = size
    return (mass * (y * y + z * z) / 12.0, mass * (x * x + z * z) / 12.0, mass * (x * x + y * y) / 12.0)


def cylinder_inertia(mass: float, radius: float, length: float, axis: Literal["x", "y", "z"]) -> Vec3:
    """Diagonal inertia (kg·m²) of a uniform solid cylinder whose axis is the link's ``axis``."""
    along = 0.5 * mass * radius * radius
    across = mass * (3.0 * radius * radius + length * length) / 12.0
    return {"x": (along, across, across), "y": (across, along, across), "z": (across, across, along)}[axis]


def sphere_inertia(mass: float, radius: float) -> Vec3:
    """Diagonal inertia (kg·m²) of a uniform solid sphere of ``radius`` (m)."""
    i = 0.4 * mass * radius * radius
    return (i, i, i)
