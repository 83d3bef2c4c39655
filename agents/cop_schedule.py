# SPDX-License-Identifier: Apache-2.0
"""Which COP a reduced-order agent commands: its pair of the newest plan covering the sample in which
the command takes effect (one tick after it is sent, over the onboard link).

A sample no plan covers holds the last COP (the world clips it to the current support) and is
counted once. Positions are COP x-y in m, world frame.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from coloco.agents.plan_book import HeldPlan

Array = NDArray[np.float64]


class CopSchedule:
    """The COP commands of one agent: ``own`` its columns of a plan's COPs (its pair of the 2N),
    ``start`` the COP (x, y) m it holds until a plan covers a sample."""

    def __init__(self, start: tuple[float, float], own: slice, ticks_per_sample: int):
        self.own = own
        self.ticks_per_sample = ticks_per_sample
        self.cop: Array = np.asarray(start, float).copy()
        self.sent: Array | None = None
        #: Samples that began with no plan covering them.
        self.uncovered_samples = 0
        self._last_uncovered = -1
        self._last: tuple[int, HeldPlan | None] | None = None  # (sample, plan) of the last command asked for

    def next_sample_tick(self, tick: int) -> int:
        """The first tick after ``tick`` whose command takes effect in a new sample (the only ticks, besides
        those at which the plans held change, at which :meth:`command` can return a new COP)."""
        return ((tick + 1) // self.ticks_per_sample + 1) * self.ticks_per_sample - 1

    def command(self, tick: int, covering: Callable[[int], HeldPlan | None]) -> tuple[int, Array] | None:
        """The (sample, COP) to send at ``tick`` if it differs from the last one sent, else None;
        ``covering(sample)`` is the newest plan held that covers a sample."""
        sample = (tick + 1) // self.ticks_per_sample  # the command takes effect next tick
        plan = covering(sample)
        if self._last is not None and self._last[0] == sample and self._last[1] is plan:
            return None  # the same sample of the same plan: the COP sent last (every call leaves it sent)
        self._last = (sample, plan)
        if plan is not None:
            self.cop = plan.cops[sample - plan.sample][self.own].copy()
        elif sample != self._last_uncovered:
            self.uncovered_samples += 1
            self._last_uncovered = sample
        if self.sent is not None and np.array_equal(self.cop, self.sent):
            return None
        self.sent = self.cop.copy()
        return sample, self.cop
