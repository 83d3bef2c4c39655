# SPDX-License-Identifier: Apache-2.0
"""Conversions between PyBullet's and Pinocchio's floating-base states.

PyBullet reports the base by its *centre of mass*: position ``p_com`` and orientation of the
base inertial frame (world), linear velocity ``v_com`` and angular velocity ``ω`` in the world
frame; joints in file order (PyBullet joint indices). Pinocchio's free flyer uses the base
*link frame*: ``q = [p (3), quaternion xyzw (4), joints]`` and ``v = [v_local (3), ω_local (3),
joint rates]`` with ``v_local``, ``ω_local`` expressed in the base frame; joints in depth-first
order. With ``R`` the base orientation and ``c`` the base COM in the base frame:

    p = p_com − R c,    v_local = Rᵀ (v_com − ω × (R c)),    ω_local = Rᵀ ω.

This assumes the base inertial frame is parallel to the link frame (URDF inertial ``rpy = 0``
and a diagonal inertia), which :func:`coloco.models.robot.robot_urdf` guarantees. Joint arrays
here are already in the caller's chosen order; use :func:`name_permutation` to build the
index map between PyBullet's and Pinocchio's joint orders by name, never by position.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class BulletBaseState:
    """Base state as PyBullet reports it: COM position (m), orientation quaternion xyzw,
    COM linear velocity (m/s) and angular velocity (rad/s), all in the world frame."""

    position: Array
    orientation: Array
    linear_velocity: Array
    angular_velocity: Array


def quat_to_matrix(quat_xyzw: ArrayLike) -> Array:
    """Rotation matrix (3, 3) of a quaternion ``(x, y, z, w)``; it is normalised first."""
    x, y, z, w = (float(c) for c in quat_xyzw)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _cross(a: Array, b: Array) -> Array:
    """Cross product of two 3-vectors (np.cross is slow for one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _unit_quat(quat: ArrayLike) -> Array:
    q = np.asarray(quat, float)
    return q / math.sqrt(float(q @ q))


def bullet_to_pinocchio(
    base: BulletBaseState, joint_positions: ArrayLike, joint_velocities: ArrayLike, base_com: ArrayLike
) -> tuple[Array, Array]:
    """Pinocchio ``(q, v)`` from a PyBullet base state and joint arrays (already in Pinocchio order).

    ``base_com`` is ``c``, the base COM in the base link frame (m).
    """
    quat = _unit_quat(base.orientation)
    R = quat_to_matrix(quat)
    rc = R @ np.asarray(base_com, float)
    omega = np.asarray(base.angular_velocity, float)
    p = np.asarray(base.position, float) - rc
    v_lin = (np.asarray(base.linear_velocity, float) - _cross(omega, rc)) @ R
    q = np.concatenate([p, quat, np.asarray(joint_positions, float)])
    v = np.concatenate([v_lin, omega @ R, np.asarray(joint_velocities, float)])
    return q, v


def pinocchio_to_bullet(q: ArrayLike, v: ArrayLike, base_com: ArrayLike) -> tuple[BulletBaseState, Array, Array]:
    """Inverse of :func:`bullet_to_pinocchio`: PyBullet base state and joint arrays (Pinocchio order)."""
    q = np.asarray(q, float)
    v = np.asarray(v, float)
    if q.shape[0] != v.shape[0] + 1 or q.shape[0] < 7:
        raise ValueError(f"free-flyer q and v need len(q) = len(v) + 1 ≥ 7, got {q.shape[0]} and {v.shape[0]}")
    quat = _unit_quat(q[3:7])
    R = quat_to_matrix(quat)
    rc = R @ np.asarray(base_com, float)
    omega = R @ v[3:6]
    base = BulletBaseState(
        position=q[:3] + rc, orientation=quat, linear_velocity=R @ v[:3] + _cross(omega, rc), angular_velocity=omega
    )
    return base, q[7:].copy(), v[6:].copy()


def name_permutation(source: Sequence[str], target: Sequence[str]) -> NDArray[np.int64]:
    """Indices ``perm`` with ``source[perm[k]] == target[k]``: ``x_target = x_source[perm]``.

    Raises ``KeyError`` naming the first target name missing from ``source``.
    """
    where = {name: k for k, name in enumerate(source)}
    missing = [name for name in target if name not in where]
    if missing:
        raise KeyError(f"joint {missing[0]!r} not found among {list(source)}")
    return np.array([where[name] for name in target], dtype=np.int64)
