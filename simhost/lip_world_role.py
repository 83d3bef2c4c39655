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

from coloco.bus.protocol import TRUTH_WORLD, AgentState, CopCommand, WorldTruth, sent_by_agent, state_key
from coloco.bus.role import Delivery, Publish
from coloco.models.lip import CoincidentNeighboursError
from coloco.simhost.lip_record import ReducedRecord
from coloco.simhost.lip_team import LIPTeamWorld
from coloco.simhost.world_role import WorldRole


class LIPWorldRole(WorldRole):
    """The reduced-order world behind the bus: owns the clock, steps ``world`` until ``total_ticks``."""

    def __init__(self, world: LIPTeamWorld, total_ticks: int, subscriptions: Sequence[str],
                 keep_record: bool = True, name: str = "simhost"):  # fmt: skip
        super().__init__(subscriptions, world.n_robots, TRUTH_WORLD, name)
        self.world = world
        self.n = world.n_robots
        self.total_ticks = total_ticks
        self.record = ReducedRecord(dt=world.lip.dt, states=[world.x.copy()]) if keep_record else None

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        w = self.world
        for d in inbox:
            m = d.message
            if isinstance(m, CopCommand) and sent_by_agent(d.envelope.sender, m.agent, self.n):
                w.apply(m.agent - 1, m.cop)
            else:
                self.rejected_commands += 1
        try:
            w.step()
        except CoincidentNeighboursError as exc:
            return self._finish(f"coincident neighbours at t = {w.time:.3f} s: {exc}")
        x, u, lam = w.x, w.applied, w.multipliers
        if self.record is not None:
            self.record.cops.append(u)
            self.record.multipliers.append(lam)
            self.record.states.append(x.copy())
        t, now = w.time, w.lip.tick
        out = [Publish(state_key(i + 1), AgentState(agent=i + 1, tick=now, t=t, com=com, com_vel=vel))
               for i, (com, vel) in enumerate(w.state(i) for i in range(self.n))]  # fmt: skip
        out.append(Publish(TRUTH_WORLD, WorldTruth(tick=now, t=t, x=x, cops=u, multipliers=lam)))
        if any(w.fall_reason(i) for i in range(self.n)):
            out.extend(self._finish(f"diverged at t = {t:.3f} s"))
        elif now >= self.total_ticks:
            out.extend(self._finish("completed"))
        return out

    def _finish(self, outcome: str) -> list[Publish]:
        if self.record is not None:
            self.record.outcome = outcome
        return [self.finish(self.world.lip.tick, outcome)]

    def summary(self) -> dict[str, Any]:
        w = self.world
        return {"outcome": self.outcome, "ticks": w.lip.tick, "rejected_commands": self.rejected_commands,
                "cop_clipped_ticks": w.clipped_ticks, "max_commanded_cop_violation_m": w.max_commanded_violation,
                "max_constraint_drift": w.lip.constraint_drift()}  # fmt: skip
