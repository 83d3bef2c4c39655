# SPDX-License-Identifier: Apache-2.0
"""The ``simhost`` role of reduced-order runs: the LIP world and the clock, behind the bus.

Tick t: the COP commands delivered at t replace the held ones (zero-order hold); a COP outside
the agent's scheduled support polygon is physically impossible, so the world applies its
nearest point of the polygon instead (counted, like a torque limit); the network is integrated
from t to t + 1 ms; each agent is sent its state at t + 1 (``state/agent/<i>``,
delivered at t + 1 on the ideal onboard link) and the full state goes to ``truth/world`` for
the log. The role finishes after the walk (domains + settle domains), or when the network
diverges or two neighbours coincide, publishing ``status/world``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from coloco.bus.protocol import (
    TRUTH_WORLD,
    AgentState,
    CopCommand,
    WorldTruth,
    sent_by_agent,
    state_key,
)
from coloco.bus.role import Delivery, Publish
from coloco.models.gait import TeamGait
from coloco.models.lip import CoincidentNeighboursError, InterconnectedLIP
from coloco.models.support import closest_point_on_hull, convex_hull
from coloco.models.timing import Timing
from coloco.simhost.lip_record import ReducedRecord
from coloco.simhost.lip_world import LIPWorld
from coloco.simhost.world_role import WorldRole

#: Any |r| beyond this (m) counts as divergence.
DIVERGENCE_M = 100.0


class LIPWorldRole(WorldRole):
    """The reduced-order world: owns the clock, integrates the interconnected LIP ``network`` from ``x0``
    (4N,) over ``timing``; ``team`` gives each agent's support polygons."""

    def __init__(self, network: InterconnectedLIP, x0: np.ndarray, team: TeamGait, timing: Timing,
                 subscriptions: Sequence[str], keep_record: bool = True, name: str = "simhost"):  # fmt: skip
        super().__init__(subscriptions, name)
        self.n = len(team.agents)
        self.world = LIPWorld(network, x0, timing.dt)
        self.cops = self.world.x[: 2 * self.n].reshape(self.n, 2).copy()  # COPs under the COMs: no force
        self.total_ticks = timing.total_ticks
        self.record = ReducedRecord(dt=timing.dt, states=[self.world.x.copy()]) if keep_record else None
        self.clipped_ticks = 0
        self.max_commanded_violation = 0.0
        self._team = team
        self._hulls: dict[int, list[np.ndarray]] = {}
        self._ticks_per_sample = timing.ticks_per_sample

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        for d in inbox:
            m = d.message
            if isinstance(m, CopCommand) and sent_by_agent(d.envelope.sender, m.agent, self.n):
                self.cops[m.agent - 1] = m.cop
            else:
                self.rejected_commands += 1
        u = self._feasible(tick).ravel()
        try:
            lam = self.world.multipliers(u)
            x = self.world.step(u)
        except CoincidentNeighboursError as exc:
            return self._finish(f"coincident neighbours at t = {self.world.time:.3f} s: {exc}")
        if self.record is not None:
            self.record.cops.append(u)
            self.record.multipliers.append(lam)
            self.record.states.append(x.copy())
        t = self.world.time
        r, rd = self.world.model.unpack(x)
        out = [Publish(state_key(i + 1), AgentState(agent=i + 1, tick=self.world.tick, t=t, com=r[i], com_vel=rd[i]))
               for i in range(self.n)]  # fmt: skip
        out.append(Publish(TRUTH_WORLD, WorldTruth(tick=self.world.tick, t=t, x=x, cops=u, multipliers=lam)))
        if not np.all(np.isfinite(x)) or np.max(np.abs(x[: 2 * self.n])) > DIVERGENCE_M:
            out.extend(self._finish(f"diverged at t = {t:.3f} s"))
        elif self.world.tick >= self.total_ticks:
            out.extend(self._finish("completed"))
        return out

    def _feasible(self, tick: int) -> np.ndarray:
        """The held COPs, each moved onto its agent's current support polygon if outside it."""
        domain = self._team.schedule.domain(tick // self._ticks_per_sample)
        hulls = self._hulls.get(domain)
        if hulls is None:
            hulls = self._hulls[domain] = [convex_hull(V[active]) for V, active in
                                           (a.support(domain) for a in self._team.agents)]  # fmt: skip
        u = self.cops.copy()
        clipped = False
        for i, hull in enumerate(hulls):
            c = closest_point_on_hull(u[i], hull)
            gap = float(np.linalg.norm(c - u[i]))
            if gap > 1e-9:
                clipped = True
                self.max_commanded_violation = max(self.max_commanded_violation, gap)
                u[i] = c
        self.clipped_ticks += clipped
        return u

    def _finish(self, outcome: str) -> list[Publish]:
        if self.record is not None:
            self.record.outcome = outcome
        return [self.finish(self.world.tick, outcome)]

    def summary(self) -> dict[str, Any]:
        return {"outcome": self.outcome, "ticks": self.world.tick, "rejected_commands": self.rejected_commands,
                "cop_clipped_ticks": self.clipped_ticks, "max_commanded_cop_violation_m": self.max_commanded_violation,
                "max_constraint_drift": self.world.constraint_drift()}  # fmt: skip
