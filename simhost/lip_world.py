# SPDX-License-Identifier: Apache-2.0
"""The reduced-order world: the interconnected LIP network integrated accurately.

The state advances in ticks of ``dt`` seconds (1 ms by default) with classical RK4, the COPs
held constant over each tick; this is the *plant*, deliberately not the MPC's own 80 ms
prediction model. With dt = 1 ms the integration error is ~1e-13 m per tick and the drift of
the holonomic constraints stays at round-off (tests check it).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from coloco.models.lip import InterconnectedLIP

Array = NDArray[np.float64]


class LIPWorld:
    """Integrates the interconnected LIP network; the tick counter is the simulated clock."""

    def __init__(self, model: InterconnectedLIP, x0: Array, dt: float = 1e-3):
        self.model = model
        self.dt = float(dt)
        self.x = np.asarray(x0, float).copy()
        self.tick = 0
        self._c0 = model.constraint_residuals(self.x)[0]

    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return self.tick * self.dt

    def step(self, u: Array) -> Array:
        """Advance one tick with COPs ``u`` (2N,) held; returns the new state (4N,)."""
        self.x = self.model.step(self.x, u, self.dt, "rk4")
        self.tick += 1
        return self.x

    def step_with_multipliers(self, u: Array) -> Array:
        """:meth:`step` and the multipliers λ (N−1,) N/m of the state it started from (:meth:`multipliers`
        before the step), from the step's own first stage."""
        self.x, lam = self.model.rk4_step_with_multipliers(self.x, u, self.dt)
        self.tick += 1
        return lam

    def constraint_drift(self) -> float:
        """max_k | ‖e_k‖² − c_k | (m²) of the current state against the initial lengths."""
        return float(np.max(np.abs(self.model.constraint_residuals(self.x)[0] - self._c0)))

    def multipliers(self, u: Array) -> Array:
        """λ (N−1,) in N/m at the current state with COPs ``u``."""
        r, rd = self.model.unpack(self.x)
        return self.model.multipliers(r, rd, np.asarray(u, float).reshape(-1, 2))
