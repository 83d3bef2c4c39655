# SPDX-License-Identifier: Apache-2.0
"""The reduced-order world of a team behind :class:`~coloco.simhost.world.World`: the interconnected
LIP network (:class:`~coloco.simhost.lip_world.LIPWorld`) with each agent's held COP.

A COP outside the agent's scheduled support polygon is physically impossible, so each step applies
its nearest point of the polygon instead (counted, like a torque limit).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from coloco.models.gait import TeamGait
from coloco.models.lip import InterconnectedLIP
from coloco.models.support import closest_point_on_hull, convex_hull
from coloco.simhost.lip_world import LIPWorld

Array = NDArray[np.float64]

#: Any |r| beyond this (m) counts as divergence.
DIVERGENCE_M = 100.0


class LIPTeamWorld:
    """The team's LIP network from ``x0`` (4N,), ticks of ``dt`` s, supports from ``team``'s schedule
    (``ticks_per_sample`` ticks per MPC sample)."""

    def __init__(self, network: InterconnectedLIP, x0: Array, team: TeamGait, ticks_per_sample: int, dt: float):
        self.lip = LIPWorld(network, x0, dt)
        self.n = len(team.agents)
        self.cops = self.lip.x[: 2 * self.n].reshape(self.n, 2).copy()  # COPs under the COMs: no force
        #: The COPs (2N,) and multipliers λ (N − 1,) of the last step.
        self.applied = np.zeros(2 * self.n)
        self.multipliers = np.zeros(max(self.n - 1, 0))
        self.clipped_ticks = 0
        self.max_commanded_violation = 0.0
        self._team = team
        self._ticks_per_sample = ticks_per_sample
        self._hulls: dict[int, list[Array]] = {}
        # The COPs are held for a sample and the supports change per domain: the last projection is reused
        # while its (domain, held COPs) repeat — (key, feasible COPs, clipped, largest gap m).
        self._last_feasible: tuple[tuple[int, bytes], Array, bool, float] | None = None
        self._well_at = -1  # the last tick at which every robot's state was finite and bounded

    @property
    def n_robots(self) -> int:
        return self.n

    @property
    def time(self) -> float:
        return self.lip.time

    @property
    def x(self) -> Array:
        """The network state (4N,): positions then velocities, m and m/s."""
        return self.lip.x

    def apply(self, i: int, command: ArrayLike) -> None:
        self.cops[i] = command

    def step(self) -> None:
        """One tick with the held COPs moved onto the current supports; raises
        :class:`~coloco.models.lip.CoincidentNeighboursError` if two neighbours coincide."""
        u = self._feasible(self.lip.tick).ravel()
        self.multipliers = self.lip.step_with_multipliers(u)
        self.applied = u

    def state(self, i: int) -> tuple[Array, Array]:
        r, rd = self.lip.model.unpack(self.lip.x)
        return r[i], rd[i]

    def fall_reason(self, i: int) -> str | None:
        tick = self.lip.tick
        if self._well_at == tick:
            return None
        x = self.lip.x
        if np.isfinite(x).all() and np.abs(x[: 2 * self.n]).max() <= DIVERGENCE_M:
            self._well_at = tick  # every robot is well: asked for each robot in turn, checked once
            return None
        r, rd = self.state(i)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(rd))) or np.max(np.abs(r)) > DIVERGENCE_M:
            return "diverged"
        return None

    def _feasible(self, tick: int) -> Array:
        """The held COPs, each moved onto its agent's current support polygon if outside it."""
        domain = self._team.schedule.domain(tick // self._ticks_per_sample)
        key = (domain, self.cops.tobytes())
        last = self._last_feasible
        if last is None or last[0] != key:
            last = self._last_feasible = (key, *self._project(domain))
        _, u, clipped, gap = last
        if clipped:
            self.clipped_ticks += 1
            self.max_commanded_violation = max(self.max_commanded_violation, gap)
        return u.copy()

    def _project(self, domain: int) -> tuple[Array, bool, float]:
        """The held COPs on domain ``domain``'s supports: (COPs (N, 2) m, any moved, largest move m)."""
        hulls = self._hulls.get(domain)
        if hulls is None:
            hulls = self._hulls[domain] = [convex_hull(V[active]) for V, active in
                                           (a.support(domain) for a in self._team.agents)]  # fmt: skip
        u = self.cops.copy()
        largest = 0.0
        for i, hull in enumerate(hulls):
            c = closest_point_on_hull(u[i], hull)
            gap = float(np.linalg.norm(c - u[i]))
            if gap > 1e-9:
                largest = max(largest, gap)
                u[i] = c
        return u, largest > 0.0, largest
