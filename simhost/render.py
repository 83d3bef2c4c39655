# SPDX-License-Identifier: Apache-2.0
"""Headless pictures of a :class:`~coloco.simhost.pybullet_world.PyBulletWorld`.

Frames come from PyBullet's software TinyRenderer (``ER_TINY_RENDERER``: no display, no GPU);
PNG and animated GIF files are written with Pillow (a dependency of matplotlib).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pybullet
from numpy.typing import ArrayLike, NDArray
from PIL import Image

if TYPE_CHECKING:
    from coloco.simhost.pybullet_world import PyBulletWorld

Frame = NDArray[np.uint8]


def snapshot(world: PyBulletWorld, width: int = 640, height: int = 480, target: ArrayLike | None = None,
             distance: float | None = None, yaw: float = 35.0, pitch: float = -25.0, fov: float = 50.0) -> Frame:
    """An RGB image (height, width, 3) of the world.

    The camera looks at ``target`` (world, m; default: the mean torso position of the robots)
    from ``distance`` (m; default: enough to frame the team), turned ``yaw`` degrees about world z
    and ``pitch`` degrees about the horizontal (negative looks down), with a vertical field of
    view ``fov`` (degrees).
    """
    if width < 1 or height < 1:
        raise ValueError(f"image size must be positive, got {width} × {height}")
    torsos = np.array([world.state(i)[0][:3] for i in range(world.n_robots)])
    if target is None:
        target = torsos.mean(axis=0) if len(torsos) else np.zeros(3)
    if distance is None:
        spread = float(np.ptp(torsos[:, :2], axis=0).max()) if len(torsos) else 0.0
        distance = 2.2 + 1.2 * spread
    c = world.client
    view = c.computeViewMatrixFromYawPitchRoll(list(np.asarray(target, float)), distance, yaw, pitch, 0.0, 2)
    projection = c.computeProjectionMatrixFOV(fov, width / height, 0.05, 50.0)
    _, _, rgba, _, _ = c.getCameraImage(width, height, view, projection, shadow=1, lightDirection=[1.0, 1.0, 2.0],
                                        renderer=pybullet.ER_TINY_RENDERER)
    return np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3].copy()


def save_png(path: str | Path, frame: Frame) -> Path:
    """Write an RGB frame to a PNG file; return its path."""
    path = Path(path)
    Image.fromarray(np.asarray(frame, dtype=np.uint8)).save(path, format="PNG")
    return path


def write_gif(path: str | Path, frames: Sequence[Frame], fps: float = 20.0) -> Path:
    """Write frames (each (height, width, 3), all the same size) as a looping animated GIF."""
    if not frames:
        raise ValueError("write_gif needs at least one frame")
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    path = Path(path)
    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:], duration=round(1000.0 / fps), loop=0)
    return path
