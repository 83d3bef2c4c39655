# SPDX-License-Identifier: Apache-2.0
"""Bars carried between two agents' end effectors, held by point contacts.

A bar is a free rigid cylinder whose two ends are pinned to the end-effector links of two
robots by PyBullet ``JOINT_POINT2POINT`` constraints (ball joints: forces, no torques, as the
paper's point contact between bar and gripper). Pivots are given relative to the link's COM
frame, which for the massless end-effector link is the link frame itself. The bar collides
with nothing (its collision shape exists only to give it an inertia), so it never fights the
arms that hold it. A "massless" bar is approximated by :data:`MASSLESS_BAR_MASS`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet
from numpy.typing import NDArray
from pybullet_utils.bullet_client import BulletClient

Array = NDArray[np.float64]
#: Mass (kg) standing in for a massless bar (PyBullet needs a positive mass for a free body).
MASSLESS_BAR_MASS = 1e-3


@dataclass(frozen=True)
class Bar:
    """A bar between holders ``(body, link)``; its local z axis runs from holder 0 to holder 1."""

    body: int
    constraints: tuple[int, int]
    holders: tuple[tuple[int, int], tuple[int, int]]
    length: float
    mass: float


def _quat_z_to(direction: Array) -> list[float]:
    """Quaternion xyzw turning the z axis onto the unit vector ``direction``."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, direction)
    s, c = np.linalg.norm(axis), float(np.dot(z, direction))
    if s < 1e-12:
        return [0.0, 0.0, 0.0, 1.0] if c > 0 else [1.0, 0.0, 0.0, 0.0]
    half = 0.5 * np.arctan2(s, c)
    return [*(np.sin(half) * axis / s), float(np.cos(half))]


def create_bar(client: BulletClient, holders: tuple[tuple[int, int], tuple[int, int]], mass: float, radius: float,
               max_force: float) -> Bar:
    """A bar spanning the current positions of the two holders' link COM frames (world, m).

    ``mass`` ≤ 0 means massless (:data:`MASSLESS_BAR_MASS`). ``max_force`` (N) caps each pivot's
    constraint force (PyBullet's default of 500 N is raised by the caller).
    """
    ends = np.array([client.getLinkState(body, link, computeForwardKinematics=1)[0] for body, link in holders])
    span = ends[1] - ends[0]
    length = float(np.linalg.norm(span))
    if length < 1e-6:
        raise ValueError("a bar needs two distinct end points; the holders' end effectors coincide")
    mass = float(mass) if mass > 0.0 else MASSLESS_BAR_MASS
    shape = client.createCollisionShape(pybullet.GEOM_CYLINDER, radius=radius, height=length)
    visual = client.createVisualShape(pybullet.GEOM_CYLINDER, radius=radius, length=length,
                                      rgbaColor=[0.80, 0.10, 0.10, 1.0])
    body = client.createMultiBody(mass, shape, visual, basePosition=0.5 * (ends[0] + ends[1]),
                                  baseOrientation=_quat_z_to(span / length))
    client.setCollisionFilterGroupMask(body, -1, 0, 0)
    client.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0)
    constraints = []
    for (holder, link), end in zip(holders, (-0.5 * length, 0.5 * length), strict=True):
        cid = client.createConstraint(holder, link, body, -1, pybullet.JOINT_POINT2POINT, [0.0, 0.0, 0.0],
                                      [0.0, 0.0, 0.0], [0.0, 0.0, end])
        client.changeConstraint(cid, maxForce=max_force)
        constraints.append(cid)
    return Bar(body, (constraints[0], constraints[1]), holders, length, mass)


def bar_ends(client: BulletClient, bar: Bar) -> Array:
    """World positions (2, 3) of the bar's two ends (m), holder order."""
    pos, orn = client.getBasePositionAndOrientation(bar.body)
    axis = np.array(client.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 2]
    return np.array(pos) + np.outer([-0.5 * bar.length, 0.5 * bar.length], axis)


def holder_points(client: BulletClient, bar: Bar) -> Array:
    """World positions (2, 3) of the pivots on the holders (their link COM frames, m)."""
    return np.array([client.getLinkState(body, link, computeForwardKinematics=1)[0] for body, link in bar.holders])


def bar_forces(client: BulletClient, bar: Bar) -> Array:
    """Forces (2, 3) the bar exerts on each holder's end effector (world, N), holder order.

    PyBullet's ``getConstraintState`` reports the force on the child (the bar); the holder feels
    the opposite. At rest a bar of mass m pulls each end down by m g / 2.
    """
    return -np.array([client.getConstraintState(cid) for cid in bar.constraints], float)
