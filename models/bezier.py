# SPDX-License-Identifier: Apache-2.0
"""Bézier polynomials in time: evaluation, derivatives, degree elevation, constrained least squares.

A Bézier curve of order n over ``[0, T]`` (seconds) with coefficients ``c₀ … cₙ`` (each a point of
dimension ``dim``, in whatever frame and unit the caller uses) is

    b(t) = Σₖ cₖ Bₖⁿ(s),   s = t / T,   Bₖⁿ(s) = C(n, k) sᵏ (1 − s)ⁿ⁻ᵏ.

Its derivative is a Bézier curve of order n − 1 with coefficients n (cₖ₊₁ − cₖ) / T. The curve
starts at c₀ with velocity n (c₁ − c₀)/T and acceleration n(n − 1)(c₂ − 2c₁ + c₀)/T², and ends
symmetrically at cₙ. Times outside ``[0, T]`` are clamped (the curve holds its end points, and its
derivatives are those at the ends).

:func:`fit_bezier` finds the coefficients that best fit sampled positions (and optionally
velocities) in the least-squares sense, subject to exact end-point position, velocity and
acceleration conditions; the paper (Sec. 4) fits the desired COM to the supervisor's discrete
optimal trajectory this way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def bernstein(order: int, s: ArrayLike) -> Array:
    """Bernstein basis values (len(s), order + 1) at normalised times ``s`` (clamped to [0, 1]).

    A scalar ``s`` gives shape (order + 1,).
    """
    if order < 0:
        raise ValueError(f"Bézier order must be ≥ 0, got {order}")
    s_arr = np.clip(np.asarray(s, float), 0.0, 1.0)
    k = np.arange(order + 1)
    binom = np.array([math.comb(order, int(i)) for i in k], float)
    s_col = s_arr[..., None]
    return binom * s_col**k * (1.0 - s_col) ** (order - k)


def _difference(coefficients: Array, duration: float) -> Array:
    """Coefficients of the derivative curve (order − 1) of a curve with ``coefficients`` (n + 1, dim)."""
    n = coefficients.shape[0] - 1
    if n == 0:
        return np.zeros_like(coefficients)
    return n * np.diff(coefficients, axis=0) / duration


@dataclass(frozen=True)
class Bezier:
    """A Bézier curve b : [0, T] → R^dim; ``coefficients`` (order + 1, dim), ``duration`` T (s)."""

    coefficients: Array
    duration: float

    def __post_init__(self) -> None:
        c = np.asarray(self.coefficients, float)
        if c.ndim == 1:
            c = c[:, None]
        if c.ndim != 2 or c.shape[0] < 1:
            raise ValueError(f"Bézier coefficients must be (order + 1, dim), got shape {c.shape}")
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ValueError(f"Bézier duration must be positive, got {self.duration}")
        if not np.all(np.isfinite(c)):
            raise ValueError("Bézier coefficients must be finite")
        object.__setattr__(self, "coefficients", c)

    @property
    def order(self) -> int:
        return self.coefficients.shape[0] - 1

    @property
    def dim(self) -> int:
        return self.coefficients.shape[1]

    def __call__(self, t: ArrayLike) -> Array:
        """Position at time(s) ``t`` (s): (dim,) for a scalar, (len(t), dim) for an array."""
        return bernstein(self.order, np.asarray(t, float) / self.duration) @ self.coefficients

    def derivative(self, times: int = 1) -> Bezier:
        """The ``times``-th time derivative as a Bézier curve of order max(n − times, 0)."""
        c = self.coefficients
        for _ in range(times):
            c = _difference(c, self.duration)
        return Bezier(c, self.duration)

    def elevate(self, order: int) -> Bezier:
        """The same curve written with order ``order`` ≥ :attr:`order` (degree elevation, exact)."""
        if order < self.order:
            raise ValueError(f"cannot elevate a Bézier of order {self.order} to {order}")
        c = self.coefficients
        for n in range(self.order, order):
            k = np.arange(1, n + 1)[:, None] / (n + 1)
            c = np.vstack([c[:1], k * c[:-1] + (1.0 - k) * c[1:], c[-1:]])
        return Bezier(c, self.duration)


@dataclass(frozen=True)
class EndCondition:
    """Exact conditions at one end of a fitted curve; None leaves that quantity free.

    Units are those of the samples: position, position/s, position/s².
    """

    position: ArrayLike | None = None
    velocity: ArrayLike | None = None
    acceleration: ArrayLike | None = None


def _end_rows(order: int, duration: float, at_end: bool) -> list[Array]:
    """Rows (order + 1,) mapping coefficients to position, velocity and acceleration at one end."""
    n, T = order, duration
    pos = np.zeros(n + 1)
    vel = np.zeros(n + 1)
    acc = np.zeros(n + 1)
    if at_end:
        pos[n] = 1.0
        if n >= 1:
            vel[n - 1 :] = np.array([-1.0, 1.0]) * n / T
        if n >= 2:
            acc[n - 2 :] = np.array([1.0, -2.0, 1.0]) * n * (n - 1) / T**2
    else:
        pos[0] = 1.0
        if n >= 1:
            vel[:2] = np.array([-1.0, 1.0]) * n / T
        if n >= 2:
            acc[:3] = np.array([1.0, -2.0, 1.0]) * n * (n - 1) / T**2
    return [pos, vel, acc]


def fit_bezier(
    times: ArrayLike,
    positions: ArrayLike,
    order: int,
    duration: float,
    velocities: ArrayLike | None = None,
    velocity_weight: float = 1.0,
    start: EndCondition | None = None,
    end: EndCondition | None = None,
) -> Bezier:
    """Least-squares Bézier fit with exact end conditions.

    Minimises ``Σᵢ ‖b(tᵢ) − pᵢ‖² + velocity_weight · Σᵢ ‖ḃ(tᵢ) − vᵢ‖²`` over the coefficients,
    subject to the ``start`` (t = 0) and ``end`` (t = T) conditions, each dimension
    independently. ``times`` (m,) in seconds within [0, T]; ``positions`` (m, dim) or (m,);
    ``velocities`` like ``positions`` (per second). ``velocity_weight`` has units s² (it
    trades position against velocity residuals).

    Raises ValueError if the data and conditions do not determine the coefficients
    (too few samples for the order) or are inconsistent in shape.
    """
    t = np.asarray(times, float).ravel()
    p = np.asarray(positions, float)
    squeeze = p.ndim == 1
    p = p.reshape(len(t), -1) if p.size else p
    if p.shape[0] != len(t):
        raise ValueError(f"fit_bezier: {len(t)} times but positions of shape {np.shape(positions)}")
    if order < 0 or not (math.isfinite(duration) and duration > 0.0):
        raise ValueError(f"fit_bezier: need order ≥ 0 and duration > 0, got {order}, {duration}")
    if np.any(t < -1e-12) or np.any(t > duration + 1e-12):
        raise ValueError(f"fit_bezier: sample times must lie within [0, {duration}] s")
    dim = p.shape[1]
    rows = [bernstein(order, t / duration)]
    rhs = [p]
    if velocities is not None:
        v = np.asarray(velocities, float).reshape(len(t), dim)
        w = math.sqrt(velocity_weight)
        rows.append(w * bernstein(order - 1, t / duration) @ _difference(np.eye(order + 1), duration))
        rhs.append(w * v)
    M, Y = np.vstack(rows), np.vstack(rhs)
    con_rows: list[Array] = []
    con_rhs: list[Array] = []
    for cond, at_end in ((start, False), (end, True)):
        if cond is None:
            continue
        basis = _end_rows(order, duration, at_end)
        for row, value, derivative in zip(basis, (cond.position, cond.velocity, cond.acceleration), range(3),
                                          strict=True):
            if value is None:
                continue
            if derivative > order:
                raise ValueError(f"fit_bezier: order {order} cannot impose an end derivative of order {derivative}")
            con_rows.append(row)
            con_rhs.append(np.broadcast_to(np.asarray(value, float), (dim,)))
    n_c = len(con_rows)
    n = order + 1
    if n_c > n:
        raise ValueError(f"fit_bezier: {n_c} end conditions over-determine an order-{order} curve")
    K = np.zeros((n + n_c, n + n_c))
    K[:n, :n] = M.T @ M
    b = np.zeros((n + n_c, dim))
    b[:n] = M.T @ Y
    if n_c:
        C = np.array(con_rows)
        K[:n, n:] = C.T
        K[n:, :n] = C
        b[n:] = np.array(con_rhs)
    # The KKT matrix is regular iff the constraints are independent and M is injective on their null space.
    if np.linalg.matrix_rank(K) < n + n_c:
        raise ValueError(f"fit_bezier: {len(t)} samples and {n_c} conditions do not determine an order-{order} curve")
    coefficients = np.linalg.solve(K, b)[:n]
    return Bezier(coefficients[:, 0] if squeeze else coefficients, duration)


def rest_to_rest(start: ArrayLike, stop: ArrayLike, duration: float, order: int = 6,
                 apex: ArrayLike | None = None) -> Bezier:  # fmt: skip
    """A curve from ``start`` to ``stop`` (dim,) with zero velocity and acceleration at both ends.

    Order n ≥ 5: the first and last three coefficients repeat the end points. The middle
    coefficients interpolate linearly between them; ``apex`` (dim,) adds a bump to the middle
    coefficients so that the curve passes ``apex`` above the straight-line midpoint at t = T/2
    (used for the swing-foot height). Positions in the caller's units, ``duration`` in s.
    """
    if order < 5:
        raise ValueError(f"rest_to_rest needs order ≥ 5 for zero velocity and acceleration at both ends, got {order}")
    if apex is not None and order < 6:
        raise ValueError(f"rest_to_rest needs order ≥ 6 for an apex (a free middle coefficient), got {order}")
    a, b = np.atleast_1d(np.asarray(start, float)), np.atleast_1d(np.asarray(stop, float))
    n = order
    frac = np.zeros(n + 1)
    frac[3 : n - 2] = (np.arange(3, n - 2) - 2) / (n - 4)
    frac[n - 2 :] = 1.0
    c = a + frac[:, None] * (b - a)
    if apex is not None:
        bump = np.zeros(n + 1)
        bump[3 : n - 2] = 1.0
        basis_mid = bernstein(n, 0.5)
        # Adding h·bump lifts the midpoint by h·(basis_mid @ bump); the straight-line midpoint is the reference.
        mid_line = basis_mid @ c
        need = a + 0.5 * (b - a) + np.asarray(apex, float) - mid_line
        c = c + np.outer(bump, need / float(basis_mid @ bump))
    return Bezier(c, duration)
