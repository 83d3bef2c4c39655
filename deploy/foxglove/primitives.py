# SPDX-License-Identifier: Apache-2.0
"""Small conversions from numpy values (SI units, world frame) to ``foxglove.messages`` values."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from foxglove import messages as fm
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]
#: Simulated ns per 1 ms tick (the run log's ``log_time`` unit).
NS_PER_TICK = 1_000_000
RGBA = tuple[float, float, float, float]


def timestamp(tick: int) -> fm.Timestamp:
    """The simulated time of ``tick`` (1 tick = 1 ms) as a Foxglove timestamp."""
    ns = max(int(tick), 0) * NS_PER_TICK
    return fm.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def vector3(v: ArrayLike) -> fm.Vector3:
    x, y, z = (float(c) for c in np.asarray(v, float).reshape(3))
    return fm.Vector3(x=x, y=y, z=z)


def point3(v: ArrayLike) -> fm.Point3:
    x, y, z = (float(c) for c in np.asarray(v, float).reshape(3))
    return fm.Point3(x=x, y=y, z=z)


def quaternion(xyzw: ArrayLike) -> fm.Quaternion:
    """A Foxglove quaternion from ``(x, y, z, w)``, normalised."""
    q = np.asarray(xyzw, float).reshape(4)
    q = q / np.linalg.norm(q)
    return fm.Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))


def rpy_to_quat(rpy: Sequence[float]) -> Array:
    """Quaternion ``(x, y, z, w)`` of URDF roll-pitch-yaw angles (rad): R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (0.5 * float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
                     cr * cp * cy + sr * sp * sy])


def pose(position: ArrayLike = (0.0, 0.0, 0.0), xyzw: ArrayLike = (0.0, 0.0, 0.0, 1.0)) -> fm.Pose:
    return fm.Pose(position=vector3(position), orientation=quaternion(xyzw))


def color(rgba: RGBA) -> fm.Color:
    r, g, b, a = (float(c) for c in rgba)
    return fm.Color(r=r, g=g, b=b, a=a)


#: One colour per agent (agent i uses ``AGENT_COLORS[(i - 1) % len]``), RGBA in [0, 1].
AGENT_COLORS: tuple[RGBA, ...] = (
    (0.12, 0.47, 0.71, 1.0), (1.00, 0.50, 0.05, 1.0), (0.17, 0.63, 0.17, 1.0), (0.84, 0.15, 0.16, 1.0),
    (0.58, 0.40, 0.74, 1.0), (0.55, 0.34, 0.29, 1.0),
)


def agent_color(agent: int, alpha: float = 1.0) -> RGBA:
    """The colour of agent ``agent`` (1-based) with opacity ``alpha``."""
    r, g, b, _ = AGENT_COLORS[(agent - 1) % len(AGENT_COLORS)]
    return (r, g, b, alpha)


def force_color(force: float, full_scale: float) -> RGBA:
    """Green (0 N) through yellow to red (≥ ``full_scale`` N): the colour of a bar carrying ``force``."""
    s = min(max(float(force) / full_scale, 0.0), 1.0) if full_scale > 0 else 0.0
    return (min(1.0, 2.0 * s), min(1.0, 2.0 * (1.0 - s)), 0.1, 1.0)
