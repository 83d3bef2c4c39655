# SPDX-License-Identifier: Apache-2.0
"""What the scene builder needs to know about a run, in plain values, built once from its scenario."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from coloco.deploy import assemble
from coloco.deploy.config.scenario import Scenario
from coloco.deploy.foxglove.robot_scene import RobotBody
from coloco.models.gait import TeamGait

Level = tuple[float, float, float]


@dataclass(frozen=True)
class SceneSetup:
    """Geometry and timing of a run's scene. Metres, world frame; times in 1 ms ticks.

    ``robot`` is None for reduced-order (LIP) runs, which have no bodies; ``levels`` are the
    terrain boxes ``(x_start, x_end, top height)`` across ``terrain_y`` (empty: no terrain drawn);
    ``ground(x)`` is the ground height under world x. The builder publishes the 3-D scene every
    ``scene_period`` ticks and a numeric series sample every ``series_period`` ticks.
    """

    team: TeamGait
    com_height: float
    sample_ticks: int
    robot: RobotBody | None
    levels: tuple[Level, ...]
    terrain_y: tuple[float, float]
    ground: Callable[[float], float]
    #: The team graph's bars as 0-based agent pairs (a, b), in the world's bar order.
    edges: tuple[tuple[int, int], ...] = ()
    bars: bool = True
    #: Bar force (N) drawn fully red.
    bar_full_scale: float = 20.0
    scene_period: int = 20
    series_period: int = 1

    @property
    def n_agents(self) -> int:
        return self.team.n_agents


def setup_from_scenario(scenario: Scenario, scene_hz: float = 50.0, series_hz: float = 1000.0) -> SceneSetup:
    """The scene of a run of ``scenario``: full order (``world: pybullet``) draws the robots, the
    terrain and payloads with the world's own geometry; reduced order draws COMs, plans and bars."""
    if not (0 < scene_hz <= 1000 and 0 < series_hz <= 1000):
        raise ValueError(f"rates must be in (0, 1000] Hz, got scene {scene_hz}, series {series_hz}")
    timing = {"sample_ticks": assemble.timing(scenario).ticks_per_sample,
              "scene_period": max(1, round(1000 / scene_hz)), "series_period": max(1, round(1000 / series_hz))}
    if scenario.world != "pybullet":
        return SceneSetup(assemble.team(scenario), scenario.lip.height, robot=None, levels=(), terrain_y=(0.0, 0.0),
                          ground=lambda x: 0.0, edges=scenario.edges(), bars=True, **timing)
    from coloco.deploy.assemble import full_order, world_config  # PyBullet, on demand
    from coloco.simhost.terrain import StepProfile

    full, description = full_order(scenario)
    config = world_config(full, description)
    profile = StepProfile.from_config(config.terrain)
    xs = [x for x, _ in config.starts] + [float(t[0]) for t in assemble.team(full).targets()]
    ys = [y for _, y in config.starts]
    x0, x1 = min(xs) - 1.0, max(xs) + 1.0
    if len(profile.heights):  # as simhost.terrain.build_terrain lays them: flat before, the cells, flat after
        first, last = float(profile.edges[0]), float(profile.edges[-1])
        levels = ((min(x0, first - 1.0), first, 0.0), *profile.levels(), (last, max(x1, last + 1.0), 0.0))
    else:
        levels = ((x0, x1, 0.0),)
    robot = RobotBody(description, config.payloads, config.payload_size, config.payload_offset)
    return SceneSetup(assemble.team(full), scenario.lip.height, robot=robot, levels=tuple(levels),
                      terrain_y=(min(ys) - 1.0, max(ys) + 1.0), ground=lambda x: float(profile.height_at(x)),
                      edges=scenario.edges(), bars=config.bars and config.n_agents > 1, **timing)
