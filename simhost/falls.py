# SPDX-License-Identifier: Apache-2.0
"""Fall checks of a full-order world, shared by its role and the one-process loop: every
``every`` ticks each robot's :meth:`~coloco.simhost.pybullet_world.PyBulletWorld.fall_reason` is
read, and the first reason found for a robot is kept. Agents are numbered from 1, as on the bus."""

from __future__ import annotations

from typing import Protocol


class FallingWorld(Protocol):
    """What a fall check needs of a world: its robots and why one has fallen (None: standing)."""

    @property
    def n_robots(self) -> int: ...

    def fall_reason(self, i: int) -> str | None: ...


class FallWatch:
    """The robots' fall reasons (None: standing), checked every ``every`` ticks."""

    def __init__(self, world: FallingWorld, every: int = 10):
        self.world = world
        self.every = every
        self.fell: list[str | None] = [None] * world.n_robots

    def after_tick(self, ticks_done: int) -> bool:
        """After the world's ``ticks_done``-th step: check if due; True if any robot has fallen."""
        if ticks_done % self.every == 0:
            for i in range(len(self.fell)):
                self.fell[i] = self.fell[i] or self.world.fall_reason(i)
        return any(self.fell)

    def outcome(self, t: float) -> str:
        """The run's outcome after a fall at time ``t`` (s): which agents (1-based) fell and why."""
        who = ", ".join(f"agent {i + 1}: {r}" for i, r in enumerate(self.fell) if r)
        return f"fell at t = {t:.3f} s ({who})"
