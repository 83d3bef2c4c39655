# SPDX-License-Identifier: Apache-2.0
"""The 22-DOF agent: a Vision-60-like quadruped (12 leg joints) with a 4-DOF arm on its torso.

Everything here is pure computation: :class:`RobotParams` (dimensions, masses, limits) →
:func:`robot_tree` (links and joints) → :func:`robot_urdf` (URDF text) and
:class:`RobotDescription` (what controllers need: joint and frame names, limits, the
selection matrix, the nominal stance). The default URDF ships as
``coloco/models/urdf/coloco_agent.urdf`` (:func:`default_urdf_path`); regenerate it with
``python -m coloco.models.robot --write`` after changing the defaults.

Frames and conventions (all SI: metres, kilograms, radians, N·m):

- Torso frame (the URDF root link ``torso``, Pinocchio's free-flyer frame): origin at the centre
  of the torso box, x forward, y left, z up. The agent walks along +x; teammates stand side by
  side along y.
- Legs ``fl``, ``fr``, ``rl``, ``rr`` (front/rear, left/right). Each has hip roll (about x),
  hip pitch (about y) and knee (about y). Hip roll axes pass through ``(±hip_x, ±hip_y, 0)``;
  the thigh plane sits ``thigh_offset`` further out. Right-hand rule: positive hip pitch
  swings the foot backwards (−x); the knee bends with negative angles (knees point back).
- Foot frames ``<leg>_foot`` sit at the foot sphere centres; the ground contact point is the
  sphere's lowest point, ``centre − foot_radius · e_z`` in the world (not a body-fixed point,
  see :meth:`RobotDescription.contact_point`).
- Arm: shoulder yaw (about z) on a mount at the front of the torso top, then shoulder pitch,
  elbow pitch and wrist pitch (about y). At zero angles the arm points straight up. The
  end-effector frame ``ee`` is the wrist tip, where a bar is held by a point contact.
- Canonical joint order (16 actuated joints): for each leg in ``fl, fr, rl, rr``: hip roll, hip
  pitch, knee; then the four arm joints. The URDF is written depth-first in this order and
  the names are chosen so that Pinocchio's order (it visits sibling joints by name) is the
  canonical order too (a test checks it): the generalised velocity is
  ``v = [v_torso (3, local), ω_torso (3, local), q̇ (16, canonical)]``.

Nominal posture: the arm folds so that the wrist link points forward, horizontal, with the end
effector above the front half of the torso on its centre line (y = 0). Two agents standing 1 m
apart along y, in the same posture, hold a horizontal bar along y between their end effectors.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, fields
from functools import cached_property
from importlib.resources import files
from pathlib import Path

import numpy as np

from coloco.models.kinematic_tree import (
    Array,
    JointSpec,
    KinematicTree,
    LinkSpec,
    Shape,
    Vec3,
    box_inertia,
    cylinder_inertia,
    sphere_inertia,
)
from coloco.models.state_map import name_permutation, quat_to_matrix

#: Leg prefixes in canonical order, with the signs of their hip position (x, y) in the torso frame.
LEGS: tuple[tuple[str, int, int], ...] = (("fl", 1, 1), ("fr", 1, -1), ("rl", -1, 1), ("rr", -1, -1))
#: Per-leg joint suffixes in canonical order.
LEG_JOINTS: tuple[str, ...] = ("hip_roll", "hip_pitch", "knee")
#: Arm joint names in canonical order.
#: (Pinocchio orders sibling joints by name; "shoulder_yaw" sorts after the "rr_" leg, so its order is canonical.)
ARM_JOINTS: tuple[str, ...] = ("shoulder_yaw", "shoulder_pitch", "elbow_pitch", "wrist_pitch")
#: Arm link names, one per arm joint (the link that joint moves).
ARM_LINKS: tuple[str, ...] = ("arm_base", "arm_upper", "arm_forearm", "arm_wrist")
TORSO_FRAME = "torso"
EE_FRAME = "ee"
URDF_NAME = "coloco_agent.urdf"

# Radii of the visual/collision primitives (m); they also set the inertias.
_HIP_RADIUS = 0.05
_THIGH_RADIUS = 0.025
_SHANK_RADIUS = 0.015
_ARM_RADII = (0.04, 0.035, 0.03, 0.03)

_MATERIALS: dict[str, tuple[float, float, float, float]] = {
    "torso": (0.55, 0.57, 0.60, 1.0),
    "leg": (0.20, 0.21, 0.23, 1.0),
    "foot": (0.05, 0.05, 0.05, 1.0),
    "arm": (0.95, 0.55, 0.10, 1.0),
    "ee": (0.85, 0.10, 0.10, 1.0),
}


@dataclass(frozen=True)
class RobotParams:
    """Dimensions (m), masses (kg), actuation and joint limits of one agent.

    The torso mass is not a parameter: it is ``total_mass`` minus every other link, so the agent
    weighs exactly ``total_mass``. Leg joint torque limits are ``motor_torque_limit · gear_ratio``
    (the paper's ±5 N·m is before the gearbox; the ratio 17.5 is an assumption, Ghost Robotics
    publishes none). Arm limits are per joint, Kinova-like assumptions.
    """

    total_mass: float = 35.0
    torso_size: tuple[float, float, float] = (0.80, 0.25, 0.16)
    #: Torso COM in the torso frame (m): 3 cm forward (battery forward) puts the nominal whole-body
    #: COM over the centre of the feet (within 1 mm along x).
    torso_com_offset: tuple[float, float, float] = (0.03, 0.0, 0.0)
    hip_x: float = 0.34
    hip_y: float = 0.095
    thigh_offset: float = 0.0975
    thigh_length: float = 0.34
    shank_length: float = 0.34
    foot_radius: float = 0.03
    hip_mass: float = 2.0
    thigh_mass: float = 1.5
    shank_mass: float = 0.4
    foot_mass: float = 0.1
    #: Shoulder-yaw axis position on the torso (torso frame, m): front half of the top face.
    arm_mount: tuple[float, float, float] = (0.20, 0.0, 0.08)
    #: Shoulder-yaw link, upper arm, forearm, wrist-to-tip lengths (m).
    arm_lengths: tuple[float, float, float, float] = (0.10, 0.29, 0.20, 0.12)
    arm_masses: tuple[float, float, float, float] = (0.9, 1.2, 0.8, 0.6)
    gear_ratio: float = 17.5
    #: Leg motor torque limit before the gearbox (N·m).
    motor_torque_limit: float = 5.0
    #: Arm joint torque limits (N·m), canonical arm order.
    arm_torque_limits: tuple[float, float, float, float] = (30.0, 30.0, 30.0, 10.0)
    leg_velocity_limit: float = 30.0
    arm_velocity_limit: float = 5.0
    hip_roll_limits: tuple[float, float] = (-0.75, 0.75)
    hip_pitch_limits: tuple[float, float] = (-1.2, 2.6)
    knee_limits: tuple[float, float] = (-2.8, 0.0)
    arm_limits: tuple[tuple[float, float], ...] = ((-2.6, 2.6), (-2.2, 2.2), (-2.6, 2.6), (-2.0, 2.0))
    #: Height of the whole-body COM above flat ground in the nominal stance (m).
    nominal_com_height: float = 0.5
    #: Nominal arm joint angles (rad), canonical arm order: wrist link forward and horizontal.
    nominal_arm_positions: tuple[float, float, float, float] = (0.0, -0.9, 2.0, 0.5 * math.pi - 1.1)

    def __post_init__(self) -> None:
        for f in fields(self):
            values = np.ravel(np.asarray(getattr(self, f.name), float))
            if not np.all(np.isfinite(values)):
                raise ValueError(f"RobotParams.{f.name} must be finite, got {getattr(self, f.name)!r}")
        positive = ("total_mass", "hip_x", "hip_y", "thigh_offset", "thigh_length", "shank_length", "foot_radius",
                    "hip_mass", "thigh_mass", "shank_mass", "foot_mass", "gear_ratio", "motor_torque_limit",
                    "leg_velocity_limit", "arm_velocity_limit", "nominal_com_height")
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ValueError(f"RobotParams.{name} must be positive, got {getattr(self, name)!r}")
        for name in ("torso_size", "arm_lengths", "arm_masses", "arm_torque_limits"):
            if min(getattr(self, name)) <= 0.0:
                raise ValueError(f"RobotParams.{name} must be all positive, got {getattr(self, name)!r}")
        if len(self.arm_limits) != len(ARM_JOINTS) or len(self.nominal_arm_positions) != len(ARM_JOINTS):
            raise ValueError(f"RobotParams.arm_limits and nominal_arm_positions need {len(ARM_JOINTS)} entries")
        limits = {
            "hip_roll_limits": self.hip_roll_limits,
            "hip_pitch_limits": self.hip_pitch_limits,
            "knee_limits": self.knee_limits,
        } | {f"arm_limits[{k}]": lim for k, lim in enumerate(self.arm_limits)}
        for name, (lo, hi) in limits.items():
            if not lo < hi:
                raise ValueError(f"RobotParams.{name} must have lower < upper, got {(lo, hi)!r}")
        for k, (angle, (lo, hi)) in enumerate(zip(self.nominal_arm_positions, self.arm_limits, strict=True)):
            if not lo <= angle <= hi:
                raise ValueError(f"RobotParams.nominal_arm_positions[{k}] = {angle} is outside {(lo, hi)}")
        if self.torso_mass <= 0.0:
            raise ValueError(
                f"RobotParams: limbs weigh {self.total_mass - self.torso_mass:.3f} kg, "
                f"not less than total_mass = {self.total_mass} kg"
            )

    @property
    def leg_torque_limit(self) -> float:
        """Joint-side torque limit of every leg joint (N·m)."""
        return self.motor_torque_limit * self.gear_ratio

    @property
    def torso_mass(self) -> float:
        """Torso mass (kg): whatever makes the agent weigh ``total_mass``."""
        legs = 4.0 * (self.hip_mass + self.thigh_mass + self.shank_mass + self.foot_mass)
        return self.total_mass - legs - sum(self.arm_masses)


def _solid(name: str, mass: float, inertia: Vec3, visual: Shape, collision: Shape | None, material: str) -> LinkSpec:
    """A link whose COM is the centre of its visual primitive."""
    return LinkSpec(name, mass, visual.origin, inertia, visual, collision, material)


def _revolute(
    name: str, parent: str, child: str, origin: Vec3, axis: Vec3, limits: tuple[float, float], effort: float, vel: float
) -> JointSpec:
    return JointSpec(name, "revolute", parent, child, origin, axis, limits[0], limits[1], effort, vel)


def robot_tree(params: RobotParams) -> KinematicTree:
    """Links and joints of the agent, depth-first in canonical joint order."""
    P = params
    x_axis, y_axis, z_axis = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
    torso_box = Shape("box", P.torso_size)
    torso_inertia = box_inertia(P.torso_mass, P.torso_size)
    links = [LinkSpec(TORSO_FRAME, P.torso_mass, P.torso_com_offset, torso_inertia, torso_box, torso_box, "torso")]
    joints: list[JointSpec] = []
    tau, vel = P.leg_torque_limit, P.leg_velocity_limit
    for leg, sx, sy in LEGS:
        hip, thigh, shank, foot = (f"{leg}_{part}" for part in ("hip", "thigh", "shank", "foot"))
        # Hip pod: a cylinder along y from the roll axis out to the thigh plane.
        pod = Shape("cylinder", (_HIP_RADIUS, P.thigh_offset), (0.0, sy * P.thigh_offset / 2, 0.0), (math.pi / 2, 0, 0))
        links.append(_solid(hip, P.hip_mass, cylinder_inertia(P.hip_mass, _HIP_RADIUS, P.thigh_offset, "y"),
                            pod, pod, "leg"))
        joints.append(_revolute(f"{leg}_hip_roll", TORSO_FRAME, hip, (sx * P.hip_x, sy * P.hip_y, 0.0), x_axis,
                                P.hip_roll_limits, tau, vel))
        rod = Shape("cylinder", (_THIGH_RADIUS, P.thigh_length), (0.0, 0.0, -P.thigh_length / 2))
        links.append(_solid(thigh, P.thigh_mass, cylinder_inertia(P.thigh_mass, _THIGH_RADIUS, P.thigh_length, "z"),
                            rod, rod, "leg"))
        joints.append(_revolute(f"{leg}_hip_pitch", hip, thigh, (0.0, sy * P.thigh_offset, 0.0), y_axis,
                                P.hip_pitch_limits, tau, vel))
        rod = Shape("cylinder", (_SHANK_RADIUS, P.shank_length), (0.0, 0.0, -P.shank_length / 2))
        # The shank's collision stops at the foot sphere, so only the sphere touches the ground.
        reach = P.shank_length - P.foot_radius
        stub = Shape("cylinder", (_SHANK_RADIUS, reach), (0.0, 0.0, -reach / 2))
        links.append(_solid(shank, P.shank_mass, cylinder_inertia(P.shank_mass, _SHANK_RADIUS, P.shank_length, "z"),
                            rod, stub, "leg"))
        joints.append(_revolute(f"{leg}_knee", thigh, shank, (0.0, 0.0, -P.thigh_length), y_axis, P.knee_limits,
                                tau, vel))
        ball = Shape("sphere", (P.foot_radius,))
        links.append(_solid(foot, P.foot_mass, sphere_inertia(P.foot_mass, P.foot_radius), ball, ball, "foot"))
        joints.append(JointSpec(f"{leg}_foot_fixed", "fixed", shank, foot, (0.0, 0.0, -P.shank_length)))
    parent, origin = TORSO_FRAME, P.arm_mount
    for k, (joint, link, axis) in enumerate(zip(ARM_JOINTS, ARM_LINKS, (z_axis, y_axis, y_axis, y_axis), strict=True)):
        length, mass, radius = P.arm_lengths[k], P.arm_masses[k], _ARM_RADII[k]
        rod = Shape("cylinder", (radius, length), (0.0, 0.0, length / 2))
        links.append(_solid(link, mass, cylinder_inertia(mass, radius, length, "z"), rod, rod, "arm"))
        joints.append(_revolute(joint, parent, link, origin, axis, P.arm_limits[k], P.arm_torque_limits[k],
                                P.arm_velocity_limit))
        parent, origin = link, (0.0, 0.0, length)
    # The end effector: a massless frame at the wrist tip (a small sphere, visual only).
    links.append(LinkSpec(EE_FRAME, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), Shape("sphere", (0.02,)), None, "ee"))
    joints.append(JointSpec("ee_fixed", "fixed", parent, EE_FRAME, origin))
    return KinematicTree(tuple(links), tuple(joints))


# -- URDF --------------------------------------------------------------------------------------
def _num(x: float) -> str:
    text = format(float(x), ".12g")
    return "0" if text == "-0" else text


def _vec(values: tuple[float, ...]) -> str:
    return " ".join(_num(v) for v in values)


def _geometry(shape: Shape) -> str:
    if shape.kind == "box":
        return f'<box size="{_vec(shape.size)}"/>'
    if shape.kind == "cylinder":
        return f'<cylinder radius="{_num(shape.size[0])}" length="{_num(shape.size[1])}"/>'
    return f'<sphere radius="{_num(shape.size[0])}"/>'


def _shape_xml(tag: str, shape: Shape, material: str | None) -> list[str]:
    lines = [
        f"    <{tag}>",
        f'      <origin xyz="{_vec(shape.origin)}" rpy="{_vec(shape.rpy)}"/>',
        f"      <geometry>{_geometry(shape)}</geometry>",
    ]
    if material is not None:
        lines.append(f'      <material name="{material}"/>')
    return [*lines, f"    </{tag}>"]


def robot_urdf(params: RobotParams | None = None, name: str = "coloco_agent") -> str:
    """URDF text of the agent: explicit inertias, visuals and collisions, limited revolute joints.

    Load it in PyBullet with ``URDF_USE_INERTIA_FROM_FILE`` (otherwise PyBullet recomputes the
    inertias from the collision shapes) and in Pinocchio with a free-flyer root joint.
    """
    tree = robot_tree(params or RobotParams())
    out = [
        '<?xml version="1.0"?>',
        "<!-- SPDX-License-Identifier: Apache-2.0 -->",
        "<!-- Generated from RobotParams() by coloco.models.robot (run it with the write flag); do not edit. -->",
        f'<robot name="{name}">',
    ]
    for material, rgba in _MATERIALS.items():
        out.append(f'  <material name="{material}"><color rgba="{_vec(rgba)}"/></material>')
    for link in tree.links:
        ixx, iyy, izz = link.inertia
        out += [
            f'  <link name="{link.name}">',
            "    <inertial>",
            f'      <origin xyz="{_vec(link.com)}" rpy="0 0 0"/>',
            f'      <mass value="{_num(link.mass)}"/>',
            f'      <inertia ixx="{_num(ixx)}" ixy="0" ixz="0" iyy="{_num(iyy)}" iyz="0" izz="{_num(izz)}"/>',
            "    </inertial>",
        ]
        if link.visual is not None:
            out += _shape_xml("visual", link.visual, link.material)
        if link.collision is not None:
            out += _shape_xml("collision", link.collision, None)
        out.append("  </link>")
    for j in tree.joints:
        out += [
            f'  <joint name="{j.name}" type="{j.kind}">',
            f'    <parent link="{j.parent}"/>',
            f'    <child link="{j.child}"/>',
            f'    <origin xyz="{_vec(j.origin)}" rpy="0 0 0"/>',
        ]
        if j.kind == "revolute":
            out += [
                f'    <axis xyz="{_vec(j.axis)}"/>',
                f'    <limit lower="{_num(j.lower)}" upper="{_num(j.upper)}" effort="{_num(j.effort)}" '
                f'velocity="{_num(j.velocity)}"/>',
                '    <dynamics damping="0" friction="0"/>',
            ]
        out.append("  </joint>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def default_urdf_path() -> Path:
    """Path of the shipped URDF of the default :class:`RobotParams` (package data)."""
    return Path(str(files("coloco.models") / "urdf" / URDF_NAME))


def write_urdf(path: str | Path, params: RobotParams | None = None) -> Path:
    """Write :func:`robot_urdf` of ``params`` to ``path`` and return it (for non-default agents)."""
    path = Path(path)
    path.write_text(robot_urdf(params), encoding="utf-8")
    return path


# -- the description controllers use ----------------------------------------------------------
class RobotDescription:
    """Names, limits and nominal stance of an agent built from :class:`RobotParams`.

    Pinocchio layout for this agent: ``nq = 23`` (``[xyz, quaternion xyzw, 16 joints]``),
    ``nv = 22`` (``[linear, angular]`` in the local torso frame, then 16 joint rates), joints in
    :attr:`joint_names` order.
    """

    def __init__(self, params: RobotParams | None = None):
        self.params = params or RobotParams()
        self.tree = robot_tree(self.params)
        P = self.params
        #: The 16 actuated joints, canonical order (legs fl, fr, rl, rr × hip roll, hip pitch, knee; arm).
        self.leg_joint_names = tuple(f"{leg}_{j}" for leg, _, _ in LEGS for j in LEG_JOINTS)
        self.arm_joint_names = ARM_JOINTS
        self.joint_names = self.leg_joint_names + self.arm_joint_names
        #: Foot frames (sphere centres), canonical leg order.
        self.foot_frames = tuple(f"{leg}_foot" for leg, _, _ in LEGS)
        self.leg_names = tuple(leg for leg, _, _ in LEGS)
        self.ee_frame = EE_FRAME
        self.torso_frame = TORSO_FRAME
        self.foot_radius = P.foot_radius
        self.total_mass = self.tree.total_mass
        self.n_actuated = len(self.joint_names)
        self.nv = 6 + self.n_actuated
        self.nq = 7 + self.n_actuated
        spec = {j.name: j for j in self.tree.actuated_joints}
        if tuple(spec) != self.joint_names:
            raise RuntimeError(f"tree joint order {tuple(spec)} differs from canonical {self.joint_names}")
        #: Joint torque limits (N·m), lower/upper position limits (rad), canonical order (16,).
        self.torque_limits = np.array([spec[n].effort for n in self.joint_names])
        self.lower_limits = np.array([spec[n].lower for n in self.joint_names])
        self.upper_limits = np.array([spec[n].upper for n in self.joint_names])
        self.velocity_limits = np.array([spec[n].velocity for n in self.joint_names])
        #: The shipped URDF for the default parameters, else None (write one with :func:`write_urdf`).
        self.urdf_path = default_urdf_path() if self.params == RobotParams() else None

    def urdf(self) -> str:
        """URDF text of this agent."""
        return robot_urdf(self.params)

    # -- index helpers --------------------------------------------------------------------------
    def joint_index(self, name: str) -> int:
        """Position of joint ``name`` in the canonical order (0 … 15)."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise KeyError(f"unknown joint {name!r}; joints are {self.joint_names}") from None

    def leg_joint_indices(self, leg: str) -> tuple[int, int, int]:
        """Canonical indices of ``leg``'s hip roll, hip pitch and knee (``leg`` in fl, fr, rl, rr)."""
        if leg not in self.leg_names:
            raise KeyError(f"unknown leg {leg!r}; legs are {self.leg_names}")
        k = 3 * self.leg_names.index(leg)
        return (k, k + 1, k + 2)

    @property
    def arm_joint_indices(self) -> tuple[int, ...]:
        """Canonical indices of the four arm joints."""
        return tuple(range(12, 16))

    def selection_matrix(self, velocity_joint_order: Sequence[str] | None = None) -> Array:
        """``Y`` (22, 16) mapping joint torques τ (canonical order) to generalised forces.

        ``velocity_joint_order`` names the joints of ``v[6:]`` (e.g. Pinocchio's ``model.names[2:]``);
        by default the canonical order, where ``Y = [0₆; I₁₆]``.
        """
        order = self.joint_names if velocity_joint_order is None else tuple(velocity_joint_order)
        Y = np.zeros((self.nv, self.n_actuated))
        Y[6 + name_permutation(order, self.joint_names), np.arange(self.n_actuated)] = 1.0
        return Y

    def contact_point(self, foot_centre_world: Array) -> Array:
        """World point where a foot sphere centred at ``foot_centre_world`` (3,) touches level ground."""
        return np.asarray(foot_centre_world, float) - np.array([0.0, 0.0, self.foot_radius])

    # -- nominal stance ------------------------------------------------------------------------
    @cached_property
    def _stance(self) -> tuple[Array, float]:
        return _solve_stance(self.tree, self.params, self.joint_names)

    @property
    def nominal_joint_positions(self) -> Array:
        """Joint angles (16,) of the nominal stance: feet under the hip-pitch axes, COM at its height."""
        return self._stance[0].copy()

    @property
    def nominal_torso_height(self) -> float:
        """Height (m) of the torso frame above flat ground in the nominal stance."""
        return self._stance[1]

    def nominal_configuration(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0, ground: float = 0.0) -> Array:
        """Pinocchio ``q`` (23,) standing in the nominal stance at ``(x, y)`` on ground at height ``ground``.

        ``(x, y)`` is the torso-frame origin, ``yaw`` (rad) its heading about world z.
        """
        quat = np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)])
        base = np.array([x, y, ground + self.nominal_torso_height])
        return np.concatenate([base, quat, self.nominal_joint_positions])

    @cached_property
    def nominal_offsets(self) -> dict[str, Array]:
        """Frame positions minus the whole-body COM (3,) in the nominal stance, heading along +x (m).

        Keys: the foot frames, :attr:`ee_frame` and :attr:`torso_frame`. The paper's end-effector
        reference is the COM reference plus ``nominal_offsets[ee_frame]``.
        """
        q = self.nominal_configuration()
        com = self.center_of_mass(q)
        frames = self.frame_positions(q)
        return {name: frames[name] - com for name in (*self.foot_frames, self.ee_frame, self.torso_frame)}

    def frame_positions(self, q: Array) -> dict[str, Array]:
        """World position (3,) of every link frame for a Pinocchio ``q`` (23,) (numpy FK, no simulator)."""
        poses = self._poses(q)
        return {name: p for name, (_, p) in poses.items()}

    def center_of_mass(self, q: Array) -> Array:
        """Whole-body COM (3,) in the world for a Pinocchio ``q`` (23,)."""
        return self.tree.center_of_mass(self._poses(q))

    def _poses(self, q: Array) -> dict[str, tuple[Array, Array]]:
        q = np.asarray(q, float)
        if q.shape != (self.nq,):
            raise ValueError(f"q must have shape ({self.nq},), got {q.shape}")
        joints = dict(zip(self.joint_names, q[7:], strict=True))
        return self.tree.forward_kinematics(joints, q[:3], quat_to_matrix(q[3:7]))


def _solve_stance(tree: KinematicTree, P: RobotParams, names: tuple[str, ...]) -> tuple[Array, float]:
    """Joint angles and torso height such that each foot sits under its hip-pitch axis on the
    ground (hip roll 0) and the COM is ``P.nominal_com_height`` above it; bisection on hip pitch."""

    def stance(theta: float) -> tuple[Array, float, float]:
        # Shank direction angle φ = θ + κ puts the foot under the hip: L_t sin θ + L_s sin φ = 0.
        phi = -math.asin(min(1.0, P.thigh_length * math.sin(theta) / P.shank_length))
        knee = phi - theta
        foot_drop = P.thigh_length * math.cos(theta) + P.shank_length * math.cos(phi)
        angles = dict.fromkeys(names, 0.0)
        for leg, _, _ in LEGS:
            angles[f"{leg}_hip_pitch"], angles[f"{leg}_knee"] = theta, knee
        angles.update(zip(ARM_JOINTS, P.nominal_arm_positions, strict=True))
        height = P.foot_radius + foot_drop
        com_z = tree.center_of_mass(tree.forward_kinematics(angles, (0.0, 0.0, height)))[2]
        return np.array([angles[n] for n in names]), height, com_z

    lo, hi = 1e-3, 1.4
    if not stance(hi)[2] <= P.nominal_com_height <= stance(lo)[2]:
        raise ValueError(
            f"RobotParams.nominal_com_height = {P.nominal_com_height} m is out of the legs' reach "
            f"[{stance(hi)[2]:.3f}, {stance(lo)[2]:.3f}] m"
        )
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if stance(mid)[2] > P.nominal_com_height:
            lo = mid
        else:
            hi = mid
    angles, height, _ = stance(0.5 * (lo + hi))
    for k, name in enumerate(names):
        spec = next(j for j in tree.actuated_joints if j.name == name)
        if not spec.lower <= angles[k] <= spec.upper:
            raise ValueError(f"nominal stance puts {name} at {angles[k]:.3f} rad, outside its limits")
    return angles, height


def main(argv: list[str] | None = None) -> int:
    """``python -m coloco.models.robot [--write | --check]``: regenerate or verify the shipped URDF."""
    parser = argparse.ArgumentParser(prog="python -m coloco.models.robot", description=main.__doc__)
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--write", action="store_true", help="write the default URDF into the package")
    group.add_argument("--check", action="store_true", help="exit 1 if the shipped URDF is stale")
    args = parser.parse_args(argv)
    text = robot_urdf()
    target = Path(__file__).resolve().parent / "urdf" / URDF_NAME
    if args.write:
        target.parent.mkdir(exist_ok=True)
        target.write_text(text, encoding="utf-8")
        print(f"wrote {target}")
        return 0
    if args.check:
        stale = not target.exists() or target.read_text(encoding="utf-8") != text
        print(f"{target}: {'stale' if stale else 'up to date'}")
        return int(stale)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
