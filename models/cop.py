# SPDX-License-Identifier: Apache-2.0
"""Affine parametrisation of a support polygon: COP ``u = c + T w`` with box-bounded ``w``.

The supervisory MPC needs the COP constraint (8), ``u ∈ conv(active contacts)``, in a form
whose sparsity never changes between domains. Both supports of a trot walk are parallelograms
in two parameters ``w = (w₁, w₂)``:

- four contacts FL, FR, RL, RR forming a parallelogram (the start/stop rectangle):
  ``c`` = their mean, ``T = [t₁ t₂]`` with ``t₁ = (FL + FR − RL − RR)/4`` (front–rear half
  axis), ``t₂ = (FL + RL − FR − RR)/4`` (left–right half axis), ``w ∈ [−1, 1]²``;
- two contacts p, q (a trot diagonal): ``c = (p + q)/2``, ``t₁ = (q − p)/2``, ``t₂ = 0``,
  ``w₁ ∈ [−1, 1]``, ``w₂ = 0``.

This is the paper's convex-combination form with the weights eliminated: 2 variables per agent
per sample instead of 2 + 4 and no equality rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class CopParametrization:
    """``u = center + axes @ w`` with ``lower ≤ w ≤ upper`` (world frame, m)."""

    center: Array  # (2,)
    axes: Array  # (2, 2), columns t₁, t₂
    lower: Array  # (2,)
    upper: Array  # (2,)

    def cop(self, w: Array) -> Array:
        """COP (2,) for parameters ``w`` (2,)."""
        return self.center + self.axes @ np.asarray(w, float)


def parametrize_support(vertices: Array, active: Array, tol: float = 1e-9) -> CopParametrization:
    """Parametrisation of the support spanned by the active ``vertices`` (4, 2) in FL, FR, RL, RR order.

    Raises ValueError for supports other than a four-contact parallelogram or a two-contact segment.
    """
    V = np.asarray(vertices, float)
    act = np.asarray(active, bool)
    if act.all():
        fl, fr, rl, rr = V
        if np.linalg.norm((fl - fr) - (rl - rr)) > tol:
            raise ValueError("four-contact support must be a parallelogram (FL − FR = RL − RR)")
        axes = np.column_stack([(fl + fr - rl - rr) / 4.0, (fl + rl - fr - rr) / 4.0])
        return CopParametrization(V.mean(axis=0), axes, -np.ones(2), np.ones(2))
    if act.sum() == 2:
        p, q = V[act]
        axes = np.column_stack([(q - p) / 2.0, np.zeros(2)])
        return CopParametrization((p + q) / 2.0, axes, np.array([-1.0, 0.0]), np.array([1.0, 0.0]))
    raise ValueError(f"unsupported support with {int(act.sum())} contacts (need 4 or 2)")
