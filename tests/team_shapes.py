# SPDX-License-Identifier: Apache-2.0
"""Team shapes for the graph and distributed-planning tests: the shipped reduced scenarios' starts,
steps, phases and domains (read from their YAML files, the gait built as deploy/scenario.py's
``Scenario.team`` builds it, without importing deploy), and a triangle, a star and a ring."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from coloco.models.gait import AgentGait, FootLayout, GaitSchedule, TeamGait
from coloco.models.lip import Edge, InterconnectedLIP, path_graph

SCENARIOS = Path(__file__).resolve().parents[1] / "deploy" / "scenarios"
#: The shipped reduced-order scenarios (world: lip).
SHIPPED = ["paper-n2", "paper-n3", "coupled-phase-n2", "coupled-steps-n3", "coupled-n4", "chain-n16"]
#: The new graph shapes (N = 3 cycle, N = 5 star, N = 6 ring).
GRAPHS = ["triangle-n3", "star-n5", "ring-n6"]


@dataclass(frozen=True)
class Shape:
    name: str
    starts: np.ndarray  # (N, 2) m
    steps: tuple[tuple[float, float], ...]
    phases: tuple[int, ...]
    domains: int
    graph: tuple[Edge, ...]

    @property
    def n(self) -> int:
        return len(self.starts)

    def team(self) -> TeamGait:
        layout = FootLayout(0.30, 0.15)
        return TeamGait(tuple(
            AgentGait(tuple(s), st, GaitSchedule(self.domains, 4, 0.08, p), layout)
            for s, st, p in zip(self.starts, self.steps, self.phases, strict=True)
        ))  # fmt: skip

    def model(self) -> InterconnectedLIP:
        return InterconnectedLIP(self.n, graph=self.graph)

    def x0(self) -> np.ndarray:
        return np.concatenate([self.starts.ravel(), np.zeros(2 * self.n)])


def shipped(name: str) -> Shape:
    data = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    agents = data["agents"]
    default = tuple(data["step"])
    starts = np.array([a["start"] for a in agents], float)
    steps = tuple(tuple(a.get("step", default)) for a in agents)
    return Shape(name, starts, steps, tuple(a.get("phase", 0) for a in agents), data["domains"],
                 path_graph(len(agents)))  # fmt: skip


def graph_shape(name: str, step: tuple[float, float] = (0.04, 0.0), domains: int = 20) -> Shape:
    if name == "triangle-n3":  # equilateral, 1 m sides
        starts = np.array([[0.0, 0.0], [0.0, 1.0], [math.sqrt(3) / 2, 0.5]])
        graph, phases = ((0, 1), (1, 2), (2, 0)), (0, 1, 0)
    elif name == "star-n5":  # hub and four spokes of 1 m
        starts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
        graph, phases = ((0, 1), (0, 2), (0, 3), (0, 4)), (1, 0, 0, 0, 0)
    elif name == "ring-n6":  # regular hexagon, 1 m sides
        ang = np.arange(6) * np.pi / 3
        starts = np.column_stack([np.cos(ang), np.sin(ang)])
        graph, phases = tuple((i, (i + 1) % 6) for i in range(6)), (0, 1, 0, 1, 0, 1)
    else:
        raise KeyError(name)
    return Shape(name, starts, (step,) * len(starts), phases, domains, graph)


def shape(name: str) -> Shape:
    return graph_shape(name) if name in GRAPHS else shipped(name)
