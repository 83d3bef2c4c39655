# SPDX-License-Identifier: Apache-2.0
"""The full-order world: N agents, the bars between them, payloads and terrain in PyBullet.

A plain class (no bus code) that simhost's process shell drives in lockstep: set each robot's
joint torques with :meth:`PyBulletWorld.apply_torques`, advance 1 ms with
:meth:`PyBulletWorld.step`, read states with :meth:`PyBulletWorld.state` (Pinocchio convention).

Physics settings, chosen to match the controllers' Pinocchio model:

- fixed step ``time_step`` (1 ms), gravity −9.81 m/s² along world z, deterministic overlapping
  pairs (same inputs ⇒ the same trajectory, bit for bit);
- URDF inertias used as written (``URDF_USE_INERTIA_FROM_FILE``), zero linear/angular link
  damping (PyBullet adds 0.04 by default), zero joint damping, velocity motors disabled;
- torques are clipped to the URDF effort limits by the world (PyBullet would not), and every
  clipped joint-step is counted (:meth:`PyBulletWorld.saturation_counts`). A command is held
  until replaced and re-sent to PyBullet before every step (PyBullet forgets torques after one);
- foot–ground friction μ = ``foot_friction``: PyBullet multiplies the two bodies'
  coefficients, so the feet get ``foot_friction`` and the ground 1.0;
- agent ``i`` starts in the nominal stance with its torso origin at ``starts[i]`` = (x, y),
  heading +x, feet on the ground; agents ``i`` and ``i + 1`` hold a bar between their end
  effectors (point contacts, :mod:`coloco.simhost.bars`);
- an unknown payload (kg) is a box rigidly fixed on agent ``i``'s torso (a fixed link added to
  that agent's URDF, so it holds exactly); the controllers' model does not contain it.

Fall criterion (:meth:`PyBulletWorld.fall_reason`): the torso origin is less than
``fall_height`` above the ground under it, or the torso z axis is tilted more than
``fall_tilt`` from vertical, or a link above the knees (torso, payload, hip, thigh, arm) touches
the ground, or a shank (lower leg) has touched the ground for ``fall_shank_contact_s``
continuously. A shank may graze a step edge while the robot walks on (measured on ±2 cm steps:
shank–riser contacts of 30–300 ms with the torso 0.52 m high and tilted < 3 mrad, the walk
completing to 2–7 mm); a robot lying on its legs keeps them on the ground. Shank contacts are
sampled at each :meth:`PyBulletWorld.fall_reason` call: "continuously" means seen at every call.
"""

from __future__ import annotations

import functools
import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coloco.simhost.quiet import quiet_stdout
from coloco.simhost.world_config import WorldConfig

with quiet_stdout():
    import pybullet
from numpy.typing import ArrayLike, NDArray
from pybullet_utils.bullet_client import BulletClient

from coloco.models.kinematic_tree import box_inertia
from coloco.models.robot import RobotDescription, robot_urdf
from coloco.models.state_map import BulletBaseState, bullet_to_pinocchio, pinocchio_to_bullet, quat_to_matrix
from coloco.simhost.bars import Bar, bar_ends, bar_forces, create_bar, holder_points
from coloco.simhost.terrain import StepProfile, build_terrain

Array = NDArray[np.float64]
PAYLOAD_LINK = "payload"


class _CachingBulletClient(BulletClient):
    """A ``BulletClient`` that binds each pybullet function to its client once: the base class builds a
    new ``functools.partial`` on every attribute access (~3 µs, tens of calls per tick)."""

    def __getattr__(self, name: str):
        attribute = super().__getattr__(name)
        if name != "disconnect" and isinstance(attribute, functools.partial):
            setattr(self, name, attribute)
        return attribute


@dataclass(frozen=True)
class Contacts:
    """Contacts of one robot after the last step.

    ``feet`` and ``foot_forces`` are in canonical leg order (fl, fr, rl, rr); forces are what the
    touched bodies exert on each foot (world frame, N: normal plus friction). ``other_links``
    names the non-foot links touching anything, ``ground_links`` those touching the ground.
    """

    feet: tuple[bool, ...]
    foot_forces: Array
    other_links: tuple[str, ...]
    ground_links: tuple[str, ...]

    @property
    def total_force(self) -> Array:
        """Sum of the foot forces (3,) (world, N)."""
        return self.foot_forces.sum(axis=0)


@dataclass
class _Robot:
    body: int
    joints: list[int]  # PyBullet joint index of each canonical joint
    feet: list[int]  # PyBullet link index of each foot, canonical leg order
    ee: int  # PyBullet link index of the end effector
    payload: int | None  # PyBullet link index of the payload box, if any
    link_names: dict[int, str]
    masses: Array  # mass of base (index 0) and links 0 … n−1 (index 1 …), payload excluded
    command: Array  # held torque command (16,), clipped
    clipped: NDArray[np.bool_]  # which joints of the held command were clipped
    saturated: NDArray[np.int64]  # clipped steps per joint


class PyBulletWorld:
    """N agents in PyBullet (DIRECT mode, no display); see the module docstring for the physics."""

    def __init__(self, config: WorldConfig | None = None):
        self.config = config or WorldConfig()
        self.description = RobotDescription(self.config.params)
        with quiet_stdout():
            self.client = _CachingBulletClient(connection_mode=pybullet.DIRECT)
        self.profile = StepProfile.from_config(self.config.terrain)
        self._tmp = tempfile.TemporaryDirectory(prefix="coloco-urdf-")
        self._urdfs = [self._urdf_for(i) for i in range(self.config.n_agents)]
        self._limits = self.description.torque_limits
        self._base_com = np.asarray(self.config.params.torso_com_offset, float)
        self.robots: list[_Robot] = []
        self.bars: list[Bar] = []
        self.welds: list[int] = []
        self.terrain: list[int] = []
        self.tick = 0
        self.reset()

    # -- lifecycle ---------------------------------------------------------------------------
    def reset(self) -> None:
        """Rebuild the world in its initial state: time 0, zero torques, counters cleared."""
        c, cfg = self.client, self.config
        c.resetSimulation()
        c.setGravity(0.0, 0.0, -cfg.gravity)
        c.setPhysicsEngineParameter(fixedTimeStep=cfg.time_step, numSubSteps=0, deterministicOverlappingPairs=1)
        ys = [y for _, y in cfg.starts]
        xs = [x for x, _ in cfg.starts]
        self.terrain = build_terrain(c, self.profile, (min(ys) - 3.0, max(ys) + 3.0), (min(xs) - 3.0, max(xs) + 3.0),
                                     cfg.terrain.lateral_friction)
        self._terrain_ids = set(self.terrain)
        self.robots = [self._load_robot(i) for i in range(cfg.n_agents)]
        self.welds = [self._weld_arm(robot) for robot in self.robots] if cfg.arm_weld else []
        self.bars = []
        if cfg.bars:
            for ia, ib in cfg.bar_edges():
                a, b = self.robots[ia], self.robots[ib]
                self.bars.append(create_bar(c, ((a.body, a.ee), (b.body, b.ee)), cfg.bar_mass, cfg.bar_radius,
                                            cfg.bar_max_force))
        self.tick = 0
        #: Per robot: shank link name → tick since which it has touched the ground (fall criterion).
        self._shank_contact_since: list[dict[str, int]] = [{} for _ in self.robots]

    def close(self) -> None:
        """Disconnect from PyBullet and remove the generated URDF files."""
        if self.client is not None:
            self.client.disconnect()
            self.client = None  # type: ignore[assignment]
        self._tmp.cleanup()

    def __enter__(self) -> PyBulletWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- stepping ----------------------------------------------------------------------------
    @property
    def n_robots(self) -> int:
        return len(self.robots)

    @property
    def time(self) -> float:
        """Simulated time (s) since :meth:`reset`."""
        return self.tick * self.config.time_step

    def apply_torques(self, i: int, tau: ArrayLike) -> Array:
        """Set robot ``i``'s joint torques (16,) (N·m, canonical order), held until replaced.

        Torques beyond the URDF effort limits are clipped; the clipped command is returned.
        """
        robot = self._robot(i)
        tau = np.asarray(tau, float)
        if tau.shape != (self.description.n_actuated,) or not np.all(np.isfinite(tau)):
            raise ValueError(f"torques for robot {i} must be {self.description.n_actuated} finite values (N·m), "
                             f"got shape {tau.shape}")
        robot.command = np.clip(tau, -self._limits, self._limits)
        robot.clipped = np.abs(tau) > self._limits
        return robot.command.copy()

    def apply(self, i: int, command: ArrayLike) -> None:
        """:meth:`apply_torques` (the :class:`~coloco.simhost.world.World` interface)."""
        self.apply_torques(i, command)

    def step(self) -> None:
        """Advance one time step: re-send every held command, then step PyBullet."""
        c = self.client
        for robot in self.robots:
            c.setJointMotorControlArray(robot.body, robot.joints, pybullet.TORQUE_CONTROL, forces=robot.command)
            robot.saturated += robot.clipped
        c.stepSimulation()
        self.tick += 1

    def saturation_counts(self, i: int) -> NDArray[np.int64]:
        """Number of steps (16,) in which each joint's command of robot ``i`` was clipped."""
        return self._robot(i).saturated.copy()

    def apply_external_force(self, i: int, force: ArrayLike, point: ArrayLike | None = None) -> None:
        """Push robot ``i``'s torso with ``force`` (3,) (world, N) at world ``point`` (default: torso COM),
        during the next step only (a disturbance; PyBullet clears external forces after each step)."""
        robot = self._robot(i)
        if point is None:
            point = self.client.getBasePositionAndOrientation(robot.body)[0]
        force, point = np.asarray(force, float), np.asarray(point, float)
        if force.shape != (3,) or point.shape != (3,) or not np.all(np.isfinite(np.r_[force, point])):
            raise ValueError(f"an external force and its point must be finite 3-vectors, got {force!r}, {point!r}")
        self.client.applyExternalForce(robot.body, -1, force.tolist(), point.tolist(), pybullet.WORLD_FRAME)

    # -- state -------------------------------------------------------------------------------
    def state(self, i: int) -> tuple[Array, Array]:
        """Robot ``i``'s Pinocchio state ``q`` (23,), ``v`` (22,) (see :mod:`coloco.models.state_map`)."""
        robot = self._robot(i)
        c = self.client
        pos, orn = c.getBasePositionAndOrientation(robot.body)
        lin, ang = c.getBaseVelocity(robot.body)
        joints = c.getJointStates(robot.body, robot.joints)
        base = BulletBaseState(np.array(pos), np.array(orn), np.array(lin), np.array(ang))
        return bullet_to_pinocchio(base, [s[0] for s in joints], [s[1] for s in joints], self._base_com)

    def set_state(self, i: int, q: ArrayLike, v: ArrayLike) -> None:
        """Teleport robot ``i`` to the Pinocchio state ``(q, v)`` (a bar follows only through its pivot)."""
        robot = self._robot(i)
        q, v = np.asarray(q, float), np.asarray(v, float)
        if q.shape != (self.description.nq,) or v.shape != (self.description.nv,):
            raise ValueError(f"state must be q ({self.description.nq},), v ({self.description.nv},); "
                             f"got {q.shape}, {v.shape}")
        self._reset_state(robot, q, v)

    def com(self, i: int, with_payload: bool = False) -> Array:
        """Whole-body COM (3,) of robot ``i`` in the world (m); the payload only if ``with_payload``."""
        robot = self._robot(i)
        c = self.client
        positions = [c.getBasePositionAndOrientation(robot.body)[0]]
        links = c.getLinkStates(robot.body, list(range(len(robot.masses) - 1)), computeForwardKinematics=1)
        positions += [s[0] for s in links]
        masses = robot.masses
        if with_payload and robot.payload is not None:
            positions.append(c.getLinkState(robot.body, robot.payload, computeForwardKinematics=1)[0])
            masses = np.append(masses, self.config.payload(i))
        return masses @ np.array(positions) / masses.sum()

    def ee_in_torso(self, i: int) -> Array:
        """Position (3,) of robot ``i``'s end-effector link frame in its torso's inertial frame (m)."""
        robot = self._robot(i)
        c = self.client
        base_pos, base_orn = c.getBasePositionAndOrientation(robot.body)
        ee_pos = c.getLinkState(robot.body, robot.ee, computeForwardKinematics=1)[4]
        inv_pos, inv_orn = c.invertTransform(base_pos, base_orn)
        return np.array(c.multiplyTransforms(inv_pos, inv_orn, ee_pos, [0.0, 0.0, 0.0, 1.0])[0])

    def frame_position(self, i: int, frame: str) -> Array:
        """World position (3,) of robot ``i``'s link frame ``frame`` (a URDF link name, m)."""
        robot = self._robot(i)
        if frame == self.description.torso_frame:
            q, _ = self.state(i)
            return q[:3]
        for k, name in robot.link_names.items():
            if name == frame:
                return np.array(self.client.getLinkState(robot.body, k, computeForwardKinematics=1)[4])
        raise KeyError(f"robot {i} has no frame {frame!r}")

    def ground_height(self, x: float, y: float = 0.0) -> float:
        """Terrain height (m) at world ``(x, y)`` (the profile varies along x only)."""
        del y
        return float(self.profile.height_at(x))

    # -- contacts, bars, falls ---------------------------------------------------------------
    def contacts(self, i: int) -> Contacts:
        """Robot ``i``'s contacts found in the last step."""
        robot = self._robot(i)
        forces = np.zeros((len(robot.feet), 3))
        touching = [False] * len(robot.feet)
        other, ground = set(), set()
        for cp in self.client.getContactPoints(bodyA=robot.body):
            link = cp[3]
            if link in robot.feet:
                k = robot.feet.index(link)
                touching[k] = True
                # Normal on B points from B to A: the force on A is +normal, friction as reported.
                forces[k] += cp[9] * np.array(cp[7]) + cp[10] * np.array(cp[11]) + cp[12] * np.array(cp[13])
            else:
                name = robot.link_names.get(link, self.description.torso_frame)
                other.add(name)
                if cp[2] in self._terrain_ids:
                    ground.add(name)
        return Contacts(tuple(touching), forces, tuple(sorted(other)), tuple(sorted(ground)))

    def fall_reason(self, i: int) -> str | None:
        """Why robot ``i`` counts as fallen (see the module docstring), or None if it stands."""
        q, _ = self.state(i)
        height = q[2] - self.ground_height(q[0], q[1])
        if height < self.config.fall_height:
            return f"torso {height:.3f} m above ground (< {self.config.fall_height} m)"
        tilt = math.acos(max(-1.0, min(1.0, quat_to_matrix(q[3:7])[2, 2])))
        if tilt > self.config.fall_tilt:
            return f"torso tilted {tilt:.2f} rad (> {self.config.fall_tilt} rad)"
        ground = self.contacts(i).ground_links
        shanks = [name for name in ground if name.endswith("_shank")]
        others = [name for name in ground if name not in shanks]
        if others:
            return f"{', '.join(others)} touching the ground"
        since = self._shank_contact_since[i]
        since = {name: since.get(name, self.tick) for name in shanks}
        self._shank_contact_since[i] = since
        limit_ticks = round(self.config.fall_shank_contact_s / self.config.time_step)
        stuck = sorted(name for name, t in since.items() if self.tick - t >= limit_ticks)
        if stuck:
            return f"{', '.join(stuck)} on the ground for ≥ {self.config.fall_shank_contact_s} s"
        return None

    def fallen(self, i: int) -> bool:
        """True if robot ``i`` has fallen (:meth:`fall_reason` is not None)."""
        return self.fall_reason(i) is not None

    def bar_forces(self) -> Array:
        """Forces (n_bars, 2, 3) each bar exerts on the end effectors of its edge's two agents (world, N)."""
        return np.array([bar_forces(self.client, bar) for bar in self.bars]).reshape(len(self.bars), 2, 3)

    def bar_end_errors(self) -> Array:
        """Distances (n_bars, 2) between each bar end and the end-effector point holding it (m)."""
        return np.array([np.linalg.norm(bar_ends(self.client, bar) - holder_points(self.client, bar), axis=1)
                         for bar in self.bars]).reshape(len(self.bars), 2)

    # -- building ----------------------------------------------------------------------------
    def _robot(self, i: int) -> _Robot:
        if not 0 <= i < len(self.robots):
            raise IndexError(f"no robot {i}; the world has {len(self.robots)}")
        return self.robots[i]

    def _urdf_for(self, i: int) -> Path:
        payload = self.config.payload(i)
        if payload == 0.0 and self.description.urdf_path is not None:
            return self.description.urdf_path
        text = robot_urdf(self.config.params)
        if payload > 0.0:
            text = with_payload(text, payload, self.config.payload_size, self.config.payload_offset)
        path = Path(self._tmp.name) / f"agent{i}.urdf"
        path.write_text(text, encoding="utf-8")
        return path

    def _load_robot(self, i: int) -> _Robot:
        c, desc = self.client, self.description
        x, y = self.config.starts[i]
        q0 = desc.nominal_configuration(x, y)
        feet_xy = [desc.nominal_offsets[f][:2] - desc.nominal_offsets[desc.torso_frame][:2] for f in desc.foot_frames]
        ground = max(self.ground_height(x + dx, y + dy) for dx, dy in feet_xy)
        q0[2] += ground
        body = c.loadURDF(str(self._urdfs[i]), flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        joint_index, link_names = {}, {}
        for j in range(c.getNumJoints(body)):
            info = c.getJointInfo(body, j)
            joint_index[info[1].decode()] = j
            link_names[j] = info[12].decode()
        link_index = {name: k for k, name in link_names.items()}
        revolute = [j for j in range(c.getNumJoints(body)) if c.getJointInfo(body, j)[2] == pybullet.JOINT_REVOLUTE]
        c.setJointMotorControlArray(body, revolute, pybullet.VELOCITY_CONTROL, forces=[0.0] * len(revolute))
        for link in range(-1, c.getNumJoints(body)):
            c.changeDynamics(body, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0)
        for foot in desc.foot_frames:
            c.changeDynamics(body, link_index[foot], lateralFriction=self.config.foot_friction)
        own = sorted(link_index[link.name] for link in desc.tree.links if link.name != desc.torso_frame)
        if own != list(range(len(own))):
            raise RuntimeError("the payload link must come after the agent's own links in the URDF")
        masses = np.array([c.getDynamicsInfo(body, k)[0] for k in [-1, *own]])
        n = desc.n_actuated
        joints = [joint_index[name] for name in desc.joint_names]
        feet = [link_index[f] for f in desc.foot_frames]
        robot = _Robot(body, joints, feet, link_index[desc.ee_frame], link_index.get(PAYLOAD_LINK), link_names,
                       masses, np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=np.int64))
        self._reset_state(robot, q0, np.zeros(desc.nv))
        return robot

    def _weld_arm(self, robot: _Robot) -> int:
        """A ``JOINT_FIXED`` constraint holding ``robot``'s end-effector link at its current pose in the
        torso's inertial frame; its id."""
        c = self.client
        base_pos, base_orn = c.getBasePositionAndOrientation(robot.body)
        state = c.getLinkState(robot.body, robot.ee, computeForwardKinematics=1)
        inv_pos, inv_orn = c.invertTransform(base_pos, base_orn)
        rel_pos, rel_orn = c.multiplyTransforms(inv_pos, inv_orn, state[0], state[1])  # the link's COM frame
        cid = c.createConstraint(robot.body, -1, robot.body, robot.ee, pybullet.JOINT_FIXED, [0.0, 0.0, 0.0],
                                 rel_pos, [0.0, 0.0, 0.0], parentFrameOrientation=rel_orn)
        c.changeConstraint(cid, maxForce=self.config.arm_weld_max_force)
        return cid

    def _reset_state(self, robot: _Robot, q: Array, v: Array) -> None:
        base, qj, vj = pinocchio_to_bullet(q, v, self._base_com)
        c = self.client
        c.resetBasePositionAndOrientation(robot.body, base.position, base.orientation)
        c.resetBaseVelocity(robot.body, base.linear_velocity, base.angular_velocity)
        for k, j in enumerate(robot.joints):
            c.resetJointState(robot.body, j, qj[k], vj[k])


def with_payload(urdf: str, mass: float, size: Sequence[float], offset: Sequence[float]) -> str:
    """``urdf`` with a box of ``mass`` (kg), edge lengths ``size`` (m), centred at ``offset`` in the
    torso frame (m), fixed to the torso as link :data:`PAYLOAD_LINK`."""
    ixx, iyy, izz = box_inertia(mass, size)
    box = " ".join(f"{s:.12g}" for s in size)
    xyz = " ".join(f"{s:.12g}" for s in offset)
    link = f"""  <link name="{PAYLOAD_LINK}">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="{mass:.12g}"/>
      <inertia ixx="{ixx:.12g}" ixy="0" ixz="0" iyy="{iyy:.12g}" iyz="0" izz="{izz:.12g}"/>
    </inertial>
    <visual>
      <geometry><box size="{box}"/></geometry>
      <material name="payload"><color rgba="0.2 0.4 0.8 1"/></material>
    </visual>
    <collision><geometry><box size="{box}"/></geometry></collision>
  </link>
  <joint name="{PAYLOAD_LINK}_fixed" type="fixed">
    <parent link="torso"/>
    <child link="{PAYLOAD_LINK}"/>
    <origin xyz="{xyz}" rpy="0 0 0"/>
  </joint>
"""
    head, tail = urdf.rsplit("</robot>", 1)
    return head + link + "</robot>" + tail
