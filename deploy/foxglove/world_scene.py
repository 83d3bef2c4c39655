# SPDX-License-Identifier: Apache-2.0
"""The walk in Foxglove: terrain boxes, footholds, targets, support polygons, COM paths, plans and COPs.

Everything here is a ``SceneEntity`` in the ``world`` frame (metres); ``ground(x)`` gives the
terrain height (m) under world x so that ground markers sit on the steps.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from foxglove import messages as fm

from coloco.deploy.foxglove.primitives import (
    RGBA,
    Array,
    agent_color,
    color,
    force_color,
    point3,
    pose,
    timestamp,
    vector3,
)
from coloco.models.gait import AgentGait
from coloco.models.support import convex_hull

WORLD = "world"
Ground = Callable[[float], float]
#: Depth of a drawn terrain box below its top face (m), as the PyBullet world builds them.
BOX_DEPTH = 0.5
_LINE = fm.LinePrimitiveLineType


def _entity(id_: str, tick: int, **primitives) -> fm.SceneEntity:
    return fm.SceneEntity(frame_id=WORLD, id=id_, timestamp=timestamp(tick), **primitives)


def _line(points: Sequence[Array], rgba: RGBA, thickness: float, kind: fm.LinePrimitiveLineType = _LINE.LineStrip,
          ) -> fm.LinePrimitive:
    return fm.LinePrimitive(type=kind, pose=pose(), thickness=thickness, scale_invariant=False,
                            points=[point3(p) for p in points], color=color(rgba))


def _sphere(p: Array, diameter: float, rgba: RGBA) -> fm.SpherePrimitive:
    return fm.SpherePrimitive(pose=pose(p), size=vector3((diameter, diameter, diameter)), color=color(rgba))


def terrain_entity(levels: Sequence[tuple[float, float, float]], y_range: tuple[float, float]) -> fm.SceneEntity:
    """Boxes ``(x_start, x_end, top height)`` spanning ``y_range`` (m); higher levels are lighter."""
    cubes = []
    y0, y1 = y_range
    for x0, x1, h in levels:
        depth = h + 2.0 * BOX_DEPTH
        shade = min(max(0.55 + 4.0 * h, 0.0), 1.0)
        cubes.append(fm.CubePrimitive(pose=pose((0.5 * (x0 + x1), 0.5 * (y0 + y1), h - 0.5 * depth)),
                                      size=vector3((x1 - x0, y1 - y0, depth)),
                                      color=color((shade, min(shade + 0.05, 1.0), shade, 1.0))))
    return _entity("terrain", 0, cubes=cubes)


def footholds_entity(agent: int, gait: AgentGait, ground: Ground) -> fm.SceneEntity:
    """Every foothold of agent ``agent``'s walk (flat discs on the ground, in the agent's colour)."""
    n_index = gait.schedule.n_domains - 2  # foothold indices 0 … m_d − 3
    discs = []
    for index in range(n_index):
        for foot in range(4):
            x, y = gait.foothold(foot, index)
            discs.append(fm.CylinderPrimitive(pose=pose((x, y, ground(x) + 0.002)), size=vector3((0.05, 0.05, 0.004)),
                                              bottom_scale=1.0, top_scale=1.0, color=color(agent_color(agent, 0.5))))
    return _entity(f"footholds/agent{agent}", 0, cylinders=discs)


def target_entity(agent: int, target: Array, ground: Ground) -> fm.SceneEntity:
    """A cross on the ground at agent ``agent``'s target (x, y) with a label."""
    x, y = (float(c) for c in target)
    z = ground(x) + 0.004
    a = 0.08
    cross = [(x - a, y - a, z), (x + a, y + a, z), (x - a, y + a, z), (x + a, y - a, z)]
    text = fm.TextPrimitive(pose=pose((x, y, z + 0.1)), billboard=True, font_size=14.0, scale_invariant=True,
                            color=color((1.0, 1.0, 1.0, 1.0)), text=f"target {agent}")
    return _entity(f"target/agent{agent}", 0, lines=[_line([np.array(p) for p in cross], (0, 0, 0, 1), 0.015,
                                                           _LINE.LineList)], texts=[text])


def support_entity(agent: int, tick: int, vertices: Array, active: Array, ground: Ground) -> fm.SceneEntity:
    """The support polygon of the current domain: the convex hull of the stance feet (a segment in trot)."""
    hull = convex_hull(np.asarray(vertices, float)[np.asarray(active, bool)])
    points = [np.array([x, y, ground(x) + 0.006]) for x, y in hull]
    kind = _LINE.LineLoop if len(points) > 2 else _LINE.LineStrip
    feet = [_sphere(p, 0.04, agent_color(agent)) for p in points]
    return _entity(f"support/agent{agent}", tick, lines=[_line(points, agent_color(agent), 0.02, kind)], spheres=feet)


def com_entity(agent: int, tick: int, com: Array) -> fm.SceneEntity:
    """Agent ``agent``'s COM now (a sphere), world m."""
    return _entity(f"com/agent{agent}", tick, spheres=[_sphere(com, 0.06, agent_color(agent))])


def path_entity(agent: int, tick: int, path: Sequence[Array]) -> fm.SceneEntity:
    """Agent ``agent``'s COM path so far (a line through the points (3,), world m)."""
    return _entity(f"com_path/agent{agent}", tick, lines=[_line(path, agent_color(agent, 0.9), 0.01)])


def plan_entity(agent: int, tick: int, coms: Array, cops: Array, com_height: float, ground: Ground) -> fm.SceneEntity:
    """A plan for agent ``agent``: predicted COM positions (N_h + 1, 2) as a line at ``com_height``
    above the ground, optimal COPs (N_h, 2) as small spheres on the ground, joined to their COMs."""
    com_pts = [np.array([x, y, ground(x) + com_height]) for x, y in coms]
    cop_pts = [np.array([x, y, ground(x) + 0.01]) for x, y in cops]
    legs = [p for pair in zip(com_pts, cop_pts, strict=False) for p in pair]
    rgba = agent_color(agent, 0.6)
    lines = [_line(com_pts, rgba, 0.012)]
    if legs:
        lines.append(_line(legs, (0.3, 0.3, 0.3, 0.5), 0.004, _LINE.LineList))
    return _entity(f"plan/agent{agent}", tick, lines=lines,
                   spheres=[_sphere(p, 0.035, (0.85, 0.1, 0.1, 0.8)) for p in cop_pts])


def cop_entity(agent: int, tick: int, cop: Array) -> fm.SceneEntity:
    """The COP applied now (x, y, z), a red disc."""
    return _entity(f"cop/agent{agent}", tick, cylinders=[fm.CylinderPrimitive(
        pose=pose(cop), size=vector3((0.05, 0.05, 0.01)), bottom_scale=1.0, top_scale=1.0,
        color=color((0.9, 0.05, 0.05, 1.0)))])


def bar_entity(index: int, tick: int, ends: Array, force: float, full_scale: float, radius: float = 0.015,
               ) -> fm.SceneEntity:
    """Bar ``index`` (0-based) between its two ends (2, 3), coloured by the force it carries (N)."""
    ends = np.asarray(ends, float)
    mid = 0.5 * (ends[0] + ends[1]) + np.array([0.0, 0.0, 0.08])
    text = fm.TextPrimitive(pose=pose(mid), billboard=True, font_size=12.0, scale_invariant=True,
                            color=color((1.0, 1.0, 1.0, 1.0)), text=f"{force:.1f} N")
    return _entity(f"bar/{index + 1}", tick, lines=[_line(list(ends), force_color(force, full_scale), 2 * radius)],
                   texts=[text], metadata=[fm.KeyValuePair(key="force_N", value=f"{force:.3f}")])
