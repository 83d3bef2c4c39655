# SPDX-License-Identifier: Apache-2.0
"""The ``simhost`` role of full-order runs: the PyBullet world and the clock, behind the bus.

Tick t: the torque commands delivered at t replace the held ones (the world clips them to the
joint limits and re-applies them every step); the world steps 1 ms; each agent is sent its full
state at t + 1 (``state/agent/<i>``, Pinocchio convention) and ``truth/full`` gets every robot's
COM, fall flag and the bars' pivot forces. Every ``fall_check_ticks`` the robots are checked for
falls (torso low or tilted, a non-foot link on the ground); the role finishes at the first fall
or after the walk, publishing ``status/world``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from coloco.bus.protocol import (
    TRUTH_FULL,
    FullState,
    FullTruth,
    TorqueCommand,
    sent_by_agent,
    state_key,
)
from coloco.bus.role import Delivery, Publish
from coloco.models.timing import Timing
from coloco.simhost.falls import FallWatch
from coloco.simhost.pybullet_world import PyBulletWorld
from coloco.simhost.world_role import WorldRole


class PyBulletWorldRole(WorldRole):
    """N 22-DOF robots, bars, payloads and terrain in PyBullet (``world``, owned from now on); owns the clock."""

    def __init__(self, world: PyBulletWorld, timing: Timing, subscriptions: Sequence[str],
                 fall_check_ticks: int = 10, name: str = "simhost"):  # fmt: skip
        super().__init__(subscriptions, world.n_robots, TRUTH_FULL, name)
        self.n = world.n_robots
        self.world = world
        self.tau = np.zeros((self.n, len(world.description.joint_names)))
        self.total_ticks = timing.total_ticks
        self.falls = FallWatch(world, fall_check_ticks)

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        for d in inbox:
            m = d.message
            if isinstance(m, TorqueCommand) and sent_by_agent(d.envelope.sender, m.agent, self.n) and \
                    m.tau.shape == self.tau[0].shape:  # fmt: skip
                self.tau[m.agent - 1] = m.tau
            else:
                self.rejected_commands += 1
        w = self.world
        for i in range(self.n):
            w.apply(i, self.tau[i])
        w.step()
        t = w.time
        out = []
        for i in range(self.n):
            q, v = w.state(i)
            out.append(Publish(state_key(i + 1), FullState(agent=i + 1, tick=tick + 1, t=t, q=q, v=v)))
        fallen_any = self.falls.after_tick(tick + 1)
        coms = np.array([w.com(i, with_payload=True) for i in range(self.n)])
        bars = w.bar_forces().ravel() if w.bars else np.zeros(0)
        fallen = np.array([1.0 if f else 0.0 for f in self.falls.fell])
        out.append(Publish(TRUTH_FULL, FullTruth(tick=tick + 1, t=t, com=coms.ravel(), fallen=fallen, bar_forces=bars)))
        if fallen_any:
            out.append(self.finish(tick + 1, self.falls.outcome(t)))
        elif tick + 1 >= self.total_ticks:
            out.append(self.finish(tick + 1, "completed"))
        return out

    def summary(self) -> dict[str, Any]:
        saturated = [int(self.world.saturation_counts(i).sum()) for i in range(self.n)]
        return {"outcome": self.outcome, "fell": [f or "" for f in self.falls.fell],
                "rejected_commands": self.rejected_commands, "saturated_joint_ticks": saturated}  # fmt: skip

    def close(self) -> None:
        self.world.close()
