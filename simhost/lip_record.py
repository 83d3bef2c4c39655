# SPDX-License-Identifier: Apache-2.0
"""What a reduced-order run produced, tick by tick: the record every way of running it fills
(the one-process loop, the world role over either bus, the log reader)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass
class PlanEvent:
    """One supervisory MPC event: when, how long, how it ended."""

    sample: int
    tick: int
    status: str
    event_ms: float
    solve_ms: float
    cost: float = float("nan")
    iterations: int = 0


@dataclass
class ReducedRecord:
    """Per-tick trajectory of a reduced-order run (tick = ``dt`` seconds).

    Attributes:
        dt: tick length (s).
        states: network states at ticks 0 … T, (T + 1, 4N), m and m/s, world frame.
        cops: COPs applied over each tick, (T, 2N), m, world frame.
        multipliers: λ over each tick, (T, N − 1), N/m.
        events: the MPC events in order.
        outcome: ``completed`` or the reason the run stopped early.
    """

    dt: float
    states: list[Array] = field(default_factory=list)
    cops: list[Array] = field(default_factory=list)
    multipliers: list[Array] = field(default_factory=list)
    events: list[PlanEvent] = field(default_factory=list)
    outcome: str = "completed"

    def arrays(self) -> tuple[Array, Array, Array]:
        """States (T + 1, 4N), COPs (T, 2N), multipliers (T, N − 1) as arrays."""
        return np.array(self.states), np.array(self.cops), np.array(self.multipliers)
