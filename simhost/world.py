# SPDX-License-Identifier: Apache-2.0
"""The interface every world implements, whatever its physics: what a world role (or a one-process
loop) needs to drive it in lockstep. Implemented by :class:`~coloco.simhost.lip_team.LIPTeamWorld`
(reduced order: COMs, COP commands) and :class:`~coloco.simhost.pybullet_world.PyBulletWorld`
(full order: Pinocchio-convention states, torque commands)."""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


class World(Protocol):
    """N robots advanced one tick at a time; commands are held until replaced."""

    @property
    def n_robots(self) -> int: ...

    @property
    def time(self) -> float:
        """Simulated time (s)."""
        ...

    def apply(self, i: int, command: ArrayLike) -> None:
        """Hold robot ``i``'s (0-based) command from the next step on (COP x-y in m, or torques in N·m)."""
        ...

    def step(self) -> None:
        """Advance one tick with the held commands."""
        ...

    def state(self, i: int) -> tuple[Array, Array]:
        """Robot ``i``'s state: (COM x-y, its velocity) or (q, v)."""
        ...

    def fall_reason(self, i: int) -> str | None:
        """Why robot ``i`` has failed (fallen, diverged), or None."""
        ...
