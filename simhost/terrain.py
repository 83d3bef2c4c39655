# SPDX-License-Identifier: Apache-2.0
"""Ground for the PyBullet world: flat, or a seeded random step profile along x.

A step profile (paper Sec. 5–6: heights in {±1, ±2} cm) is a row of cells of equal length
along the world x axis, each a flat level whose height is drawn from :attr:`TerrainConfig.heights`
(uniformly, independently, with ``numpy.random.default_rng(seed)``). Heights are absolute,
relative to the nominal ground z = 0; the ground is flat at z = 0 before ``start_x`` (where
the robots start) and after the last cell. Each level is a static box (cheap to collide with;
a heightfield costs ≈ 0.3 ms per robot per step), consecutive cells of equal height share one
box. A large plane 1 m below catches anything that leaves the terrain strip.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet
from numpy.typing import NDArray
from pybullet_utils.bullet_client import BulletClient

from coloco.simhost.world_config import BOX_DEPTH, TerrainConfig

Array = NDArray[np.float64]


@dataclass(frozen=True)
class StepProfile:
    """Cell edges (n + 1,) along x (m) and cell heights (n,) (m); z = 0 outside the cells."""

    edges: Array
    heights: Array

    @classmethod
    def from_config(cls, config: TerrainConfig) -> StepProfile:
        """The profile of ``config`` (no cells for flat ground)."""
        if config.kind == "flat":
            return cls(np.array([config.start_x]), np.zeros(0))
        n = round(config.length / config.cell_length)
        rng = np.random.default_rng(config.seed)
        heights = rng.choice(np.asarray(config.heights, float), size=n)
        return cls(config.start_x + config.cell_length * np.arange(n + 1), heights)

    def height_at(self, x: float | Array) -> float | Array:
        """Ground height (m) at world ``x`` (scalar or array). At an edge the next cell counts."""
        x = np.asarray(x, float)
        k = np.searchsorted(self.edges, x, side="right") - 1  # cell index, −1 before the first
        padded = np.concatenate([[0.0], self.heights, [0.0]])
        h = padded[np.clip(k + 1, 0, len(padded) - 1)]
        return float(h) if h.ndim == 0 else h

    def levels(self) -> list[tuple[float, float, float]]:
        """Flat pieces ``(x_start, x_end, height)`` covering the cells, equal neighbours merged."""
        out: list[tuple[float, float, float]] = []
        for k, h in enumerate(self.heights):
            x0, x1 = float(self.edges[k]), float(self.edges[k + 1])
            if out and out[-1][2] == h:
                out[-1] = (out[-1][0], x1, float(h))
            else:
                out.append((x0, x1, float(h)))
        return out


def build_terrain(client: BulletClient, profile: StepProfile, y_range: tuple[float, float],
                  x_range: tuple[float, float], lateral_friction: float) -> list[int]:
    """Create the static ground bodies; return their ids.

    Flat ground is one plane at z = 0. A step profile is boxes spanning ``y_range`` (m): one flat
    box from ``x_range[0]`` to the first cell, one per level, one from the last cell to
    ``x_range[1]``, and a catch plane 1 m below.
    """
    if len(profile.heights) == 0:
        plane = client.createMultiBody(0.0, client.createCollisionShape(pybullet.GEOM_PLANE))
        client.changeDynamics(plane, -1, lateralFriction=lateral_friction)
        return [plane]
    first, last = float(profile.edges[0]), float(profile.edges[-1])
    pieces = [(min(x_range[0], first - 1.0), first, 0.0), *profile.levels(), (last, max(x_range[1], last + 1.0), 0.0)]
    y0, y1 = y_range
    ids = []
    for x0, x1, h in pieces:
        # Top face at h, bottom at −2·depth: every box reaches below the lowest level.
        half = [0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.5 * (h + 2.0 * BOX_DEPTH)]
        centre = [0.5 * (x0 + x1), 0.5 * (y0 + y1), h - half[2]]
        shape = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
        shade = 0.55 + 4.0 * h  # higher cells are lighter in snapshots
        rgba = [shade, shade + 0.05, shade, 1.0]
        visual = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=rgba)
        ids.append(client.createMultiBody(0.0, shape, visual, basePosition=centre))
    ids.append(client.createMultiBody(0.0, client.createCollisionShape(pybullet.GEOM_PLANE),
                                      basePosition=[0.0, 0.0, -1.0]))
    for body in ids:
        client.changeDynamics(body, -1, lateralFriction=lateral_friction)
    return ids
