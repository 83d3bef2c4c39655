# SPDX-License-Identifier: Apache-2.0
"""A robot in Foxglove: its links as primitives locked to their frames, and the frame tree of a state.

Frames: ``world`` → ``agent<i>/torso`` (the floating base, Pinocchio's ``q[:7]``) → one frame per
link, ``agent<i>/<link>``, through its joint (translation = joint origin in the parent frame,
rotation = the joint angle about its axis). Each link's visual primitive (box, cylinder, sphere
of :func:`coloco.models.robot.robot_tree`) is a frame-locked ``SceneEntity`` in its link frame, so
the bodies are published once and move with the transforms.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from foxglove import messages as fm

from coloco.deploy.foxglove.primitives import RGBA, Array, color, pose, quaternion, rpy_to_quat, timestamp, vector3
from coloco.models.kinematic_tree import Shape
from coloco.models.robot import _MATERIALS, RobotDescription  # the URDF's own colours

WORLD = "world"
PAYLOAD_COLOR: RGBA = (0.2, 0.4, 0.8, 1.0)


def frame(agent: int, link: str) -> str:
    """Foxglove frame id of ``link`` of agent ``agent`` (1-based)."""
    return f"agent{agent}/{link}"


def _primitive(shape: Shape, rgba: RGBA) -> dict[str, list]:
    """The SceneEntity keyword (cubes / cylinders / spheres) holding ``shape`` in its link frame."""
    where = pose(shape.origin, rpy_to_quat(shape.rpy))
    if shape.kind == "box":
        return {"cubes": [fm.CubePrimitive(pose=where, size=vector3(shape.size), color=color(rgba))]}
    if shape.kind == "cylinder":
        radius, length = shape.size
        size = vector3((2 * radius, 2 * radius, length))
        return {"cylinders": [fm.CylinderPrimitive(pose=where, size=size, bottom_scale=1.0, top_scale=1.0,
                                                   color=color(rgba))]}
    d = 2 * shape.size[0]
    return {"spheres": [fm.SpherePrimitive(pose=where, size=vector3((d, d, d)), color=color(rgba))]}


class RobotBody:
    """Bodies and frame transforms of the team's robots (all built from one :class:`RobotDescription`).

    ``payloads`` (kg per agent, empty for none) and the payload box (edge lengths and centre in the
    torso frame, m) as the PyBullet world adds them.
    """

    def __init__(self, description: RobotDescription, payloads: Sequence[float] = (),
                 payload_size: Sequence[float] = (0.30, 0.20, 0.10),
                 payload_offset: Sequence[float] = (0.0, 0.0, 0.13)):
        self.description = description
        self.tree = description.tree
        self.payloads = tuple(float(m) for m in payloads)
        self.payload_size = tuple(float(s) for s in payload_size)
        self.payload_offset = tuple(float(s) for s in payload_offset)
        self._joint_index = {name: k for k, name in enumerate(description.joint_names)}

    def entities(self, agent: int) -> list[fm.SceneEntity]:
        """Agent ``agent``'s links (and its payload box) as frame-locked entities, lifetime forever."""
        out = []
        for link in self.tree.links:
            if link.visual is None:
                continue
            rgba = _MATERIALS.get(link.material, (0.5, 0.5, 0.5, 1.0))
            out.append(fm.SceneEntity(frame_id=frame(agent, link.name), id=frame(agent, link.name),
                                      frame_locked=True, timestamp=timestamp(0), **_primitive(link.visual, rgba)))
        mass = self.payloads[agent - 1] if len(self.payloads) >= agent else 0.0
        if mass > 0.0:
            box = Shape("box", self.payload_size, self.payload_offset)
            out.append(fm.SceneEntity(frame_id=frame(agent, self.description.torso_frame), id=frame(agent, "payload"),
                                      frame_locked=True, timestamp=timestamp(0), **_primitive(box, PAYLOAD_COLOR),
                                      metadata=[fm.KeyValuePair(key="mass_kg", value=f"{mass:g}")]))
        return out

    def transforms(self, agent: int, tick: int, q: Array) -> list[fm.FrameTransform]:
        """The frame tree of agent ``agent`` in configuration ``q`` (Pinocchio, (23,)) at ``tick``."""
        q = np.asarray(q, float)
        stamp = timestamp(tick)
        out = [fm.FrameTransform(timestamp=stamp, parent_frame_id=WORLD, child_frame_id=frame(agent, self.tree.root),
                                 translation=vector3(q[:3]), rotation=quaternion(q[3:7]))]
        for j in self.tree.joints:
            if j.kind == "revolute":
                half = 0.5 * float(q[7 + self._joint_index[j.name]])
                axis = np.asarray(j.axis, float) / np.linalg.norm(j.axis)
                rot = fm.Quaternion(x=float(axis[0] * math.sin(half)), y=float(axis[1] * math.sin(half)),
                                    z=float(axis[2] * math.sin(half)), w=math.cos(half))
            else:
                rot = fm.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
            out.append(fm.FrameTransform(timestamp=stamp, parent_frame_id=frame(agent, j.parent),
                                         child_frame_id=frame(agent, j.child), translation=vector3(j.origin),
                                         rotation=rot))
        return out

    def frame_positions(self, q: Array) -> dict[str, Array]:
        """World position (3,) of every link frame for ``q`` (m)."""
        return self.description.frame_positions(np.asarray(q, float))

