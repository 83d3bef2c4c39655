# SPDX-License-Identifier: Apache-2.0
"""Geometry of support polygons: convex hulls of contact points in the ground plane (x, y, m)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def convex_hull(points: Array) -> Array:
    """Vertices (k, 2) of the convex hull of ``points`` (n, 2), counter-clockwise (monotone chain).

    Degenerate inputs give 1 vertex (all points equal) or 2 (collinear points: the segment's ends).
    """
    pts = np.unique(np.asarray(points, float).reshape(-1, 2), axis=0)
    if len(pts) <= 2:
        return pts

    def cross(o: Array, a: Array, b: Array) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    def half(seq: Array) -> list[Array]:
        out: list[Array] = []
        for p in seq:
            while len(out) >= 2 and cross(out[-2], out[-1], p) <= 1e-15:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    hull = np.array(lower[:-1] + upper[:-1])
    return hull


def _closest_on_segment(p: Array, a: Array, b: Array) -> Array:
    ab = b - a
    denom = float(ab @ ab)
    s = 0.0 if denom == 0.0 else float(np.clip((p - a) @ ab / denom, 0.0, 1.0))
    return a + s * ab


def closest_point(point: Array, vertices: Array) -> Array:
    """The point of the convex hull of ``vertices`` (k, 2) nearest to ``point`` (2,): the point itself if inside."""
    return closest_point_on_hull(point, convex_hull(vertices))


def closest_point_on_hull(point: Array, hull: Array) -> Array:
    """:func:`closest_point` for a hull already computed by :func:`convex_hull` (counter-clockwise)."""
    p = np.asarray(point, float)
    if len(hull) == 1:
        return hull[0].copy()
    if len(hull) == 2:
        return _closest_on_segment(p, hull[0], hull[1])
    edges = np.roll(hull, -1, axis=0) - hull
    rel = p - hull
    if np.all(edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0] >= -1e-12):
        return p.copy()
    candidates = [_closest_on_segment(p, hull[i], hull[(i + 1) % len(hull)]) for i in range(len(hull))]
    return min(candidates, key=lambda c: float(np.sum((c - p) ** 2)))


def distance_outside(point: Array, vertices: Array) -> float:
    """Distance (m) from ``point`` (2,) to the convex hull of ``vertices`` (k, 2); 0 inside."""
    p = np.asarray(point, float)
    return float(np.linalg.norm(closest_point(p, vertices) - p))
