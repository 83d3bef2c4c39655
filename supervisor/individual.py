# SPDX-License-Identifier: Apache-2.0
"""The individual-MPC baseline (paper Ref. [33]): every agent plans its own LIP alone.

Each agent solves the same event-based MPC as the supervisor, but over the uncoupled LIP
``r̈_i = (g/ℓ)(r_i − u_i)`` of itself only, ignoring the interaction forces of the bars. The
team's plan is the concatenation of the N individual plans, so it can stand wherever a
:class:`~coloco.supervisor.mpc.SupervisoryMPC` does.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray

from coloco.models.gait import TeamGait
from coloco.models.lip import PAPER_LIP, IndependentLIP
from coloco.supervisor.mpc import Plan, SupervisoryMPC
from coloco.supervisor.planner_settings import MPCSettings

Array = NDArray[np.float64]


class IndividualMPC:
    """N single-agent MPCs, one per agent, with no knowledge of the coupling."""

    def __init__(self, team: TeamGait, settings: MPCSettings | None = None, mass: float = PAPER_LIP.mass,
                 height: float = PAPER_LIP.height, g: float = PAPER_LIP.g):  # fmt: skip
        self.team = team
        self.settings = settings or MPCSettings()
        self._agents = [
            SupervisoryMPC(IndependentLIP(1, mass, height, g), TeamGait((agent,)), self.settings)
            for agent in team.agents
        ]
        self.sample_time = self._agents[0].sample_time
        self.horizon = self._agents[0].horizon

    @property
    def n_variables(self) -> int:
        """Decision variables summed over the agents' QPs."""
        return sum(a.n_variables for a in self._agents)

    def solve(self, sample: int, x: Array, u_prev: Array) -> Plan:
        """Every agent plans from its own state; returns the team plan in network layout."""
        t0 = time.perf_counter()
        n = self.team.n_agents
        x = np.asarray(x, float)
        u_prev = np.asarray(u_prev, float).ravel()
        plans = [
            mpc.solve(sample, np.concatenate([x[2 * i : 2 * i + 2], x[2 * n + 2 * i : 2 * n + 2 * i + 2]]),
                      u_prev[2 * i : 2 * i + 2])
            for i, mpc in enumerate(self._agents)
        ]
        states = np.empty((self.horizon + 1, 4 * n))
        for i, p in enumerate(plans):
            states[:, 2 * i : 2 * i + 2] = p.states[:, :2]
            states[:, 2 * n + 2 * i : 2 * n + 2 * i + 2] = p.states[:, 2:]
        return Plan(
            sample=sample,
            sample_time=self.sample_time,
            states=states,
            cops=np.concatenate([p.cops for p in plans], axis=1),
            cost=sum(p.cost for p in plans),
            iterations=max(p.iterations for p in plans),
            solve_ms=sum(p.solve_ms for p in plans),
            event_ms=(time.perf_counter() - t0) * 1e3,
        )
