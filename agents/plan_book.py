# SPDX-License-Identifier: Apache-2.0
"""The plans an agent holds and what it reads from them, whatever its world or loop.

- :class:`PlanBook` keeps the two newest plans (by event sample; an older plan than the newest
  held — reordered or duplicated — is ignored and counted; a late plan is used late) and answers
  "which plan covers sample s" with the newest one that does;
- :func:`plan_samples` reads one agent's planned COM samples of a domain from a plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class HeldPlan:
    """A plan as an agent holds it: event sample, predicted states (N_h + 1, 4N), COPs (N_h, 2N)."""

    sample: int
    states: Array
    cops: Array

    def covers(self, sample: int) -> bool:
        return 0 <= sample - self.sample < len(self.cops)


class PlanBook:
    """The two newest plans received, with counts of all and of stale ones."""

    def __init__(self) -> None:
        self.plans: list[HeldPlan] = []
        self.received = 0
        self.stale = 0

    def hold(self, sample: int, states: ArrayLike, cops: ArrayLike) -> bool:
        """Take a plan made at event ``sample``; False (counted) if it is not newer than the newest held."""
        self.received += 1
        if self.plans and sample <= self.plans[-1].sample:
            self.stale += 1
            return False
        self.plans = [*self.plans[-1:], HeldPlan(sample, np.asarray(states, float), np.asarray(cops, float))]
        return True

    def covering(self, sample: int) -> HeldPlan | None:
        """The newest plan held that covers ``sample``, if any."""
        for p in reversed(self.plans):
            if p.covers(sample):
                return p
        return None


def plan_samples(plan: HeldPlan | None, i: int, n: int, k: int, n_g: int, T_s: float, com: Array,
                 com_vel: Array) -> tuple[Array, Array, Array]:  # fmt: skip
    """Agent i's (0-based, of ``n``) planned COM samples k … k + n_g: times from sample k (s), x-y (m),
    velocities (m/s), world frame.

    The first sample is the measured COM ``com``, ``com_vel`` (continuity at the domain start);
    samples the plan does not cover hold its last state at rest; without a plan the agent holds its
    measured COM.
    """
    times = np.arange(n_g + 1) * T_s
    if plan is None:
        return times, np.tile(com[:2], (n_g + 1, 1)), np.zeros((n_g + 1, 2))
    rel = np.arange(k, k + n_g + 1) - plan.sample
    j = np.clip(rel, 0, len(plan.states) - 1)
    pos = plan.states[j, 2 * i : 2 * i + 2].copy()
    vel = plan.states[j, 2 * n + 2 * i : 2 * n + 2 * i + 2].copy()
    vel[rel > len(plan.states) - 1] = 0.0
    pos[0], vel[0] = com[:2], com_vel[:2]
    return times, pos, vel
