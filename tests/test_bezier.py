# SPDX-License-Identifier: Apache-2.0
"""Bézier polynomials against closed forms: power-basis identities, derivatives, fits, end conditions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coloco.models.bezier import Bezier, EndCondition, bernstein, fit_bezier, rest_to_rest

RNG = np.random.default_rng(7)


def test_bernstein_partition_of_unity_and_closed_form() -> None:
    s = np.linspace(0.0, 1.0, 11)
    B = bernstein(4, s)
    assert B.shape == (11, 5)
    np.testing.assert_allclose(B.sum(axis=1), 1.0, atol=1e-14)
    # B_1^3(s) = 3 s (1 − s)²
    np.testing.assert_allclose(B[:, 1], 4 * s * (1 - s) ** 3, atol=1e-14)
    np.testing.assert_allclose(bernstein(3, 0.3)[1], 3 * 0.3 * 0.7**2, atol=1e-15)
    # clamped outside [0, 1]
    np.testing.assert_allclose(bernstein(3, [-1.0, 2.0]), [[1, 0, 0, 0], [0, 0, 0, 1]])


def test_power_basis_curves_and_derivatives() -> None:
    # Over [0, T]: coefficients (0, 0, 1) give (t/T)², (0, 0, 0, 1) give (t/T)³.
    T = 2.0
    t = np.linspace(0.0, T, 9)
    sq = Bezier(np.array([0.0, 0.0, 1.0]), T)
    np.testing.assert_allclose(sq(t)[:, 0], (t / T) ** 2, atol=1e-14)
    np.testing.assert_allclose(sq.derivative()(t)[:, 0], 2 * t / T**2, atol=1e-14)
    np.testing.assert_allclose(sq.derivative(2)(t)[:, 0], 2 / T**2, atol=1e-14)
    cube = Bezier(np.array([0.0, 0.0, 0.0, 1.0]), T)
    np.testing.assert_allclose(cube.derivative()(t)[:, 0], 3 * t**2 / T**3, atol=1e-14)
    np.testing.assert_allclose(cube.derivative(2)(t)[:, 0], 6 * t / T**3, atol=1e-13)
    assert cube.derivative(4).order == 0 and np.all(cube.derivative(4).coefficients == 0.0)


def test_derivative_matches_finite_differences_and_end_formulas() -> None:
    T, n = 0.32, 6
    c = RNG.normal(size=(n + 1, 3))
    b = Bezier(c, T)
    t, h = 0.1, 1e-6
    np.testing.assert_allclose(b.derivative()(t), (b(t + h) - b(t - h)) / (2 * h), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(b.derivative(2)(t), (b(t + h) - 2 * b(t) + b(t - h)) / h**2, rtol=1e-3, atol=1e-2)
    np.testing.assert_allclose(b.derivative()(0.0), n * (c[1] - c[0]) / T, atol=1e-12)
    np.testing.assert_allclose(b.derivative(2)(T), n * (n - 1) * (c[-1] - 2 * c[-2] + c[-3]) / T**2, atol=1e-9)


def test_elevation_keeps_the_curve() -> None:
    b = Bezier(RNG.normal(size=(4, 2)), 1.5)
    e = b.elevate(7)
    assert e.order == 7
    t = np.linspace(0.0, 1.5, 13)
    np.testing.assert_allclose(e(t), b(t), atol=1e-13)
    np.testing.assert_allclose(e.derivative(2)(t), b.derivative(2)(t), atol=1e-11)
    with pytest.raises(ValueError, match="cannot elevate"):
        b.elevate(2)


def test_fit_recovers_an_exact_curve() -> None:
    T = 0.32
    truth = Bezier(RNG.normal(size=(6, 2)), T)
    t = np.linspace(0.0, T, 9)
    fit = fit_bezier(t, truth(t), 5, T)
    np.testing.assert_allclose(fit.coefficients, truth.coefficients, atol=1e-9)
    # From fewer positions plus velocities.
    t5 = np.linspace(0.0, T, 5)
    fit = fit_bezier(t5, truth(t5), 5, T, velocities=truth.derivative()(t5))
    np.testing.assert_allclose(fit.coefficients, truth.coefficients, atol=1e-9)


def test_unconstrained_order_one_fit_is_linear_regression() -> None:
    t = np.linspace(0.0, 1.0, 20)
    y = 0.3 + 2.0 * t + RNG.normal(scale=0.1, size=t.size)
    slope, intercept = np.polyfit(t, y, 1)
    fit = fit_bezier(t, y, 1, 1.0)
    np.testing.assert_allclose(fit.coefficients[:, 0], [intercept, intercept + slope], atol=1e-12)


def test_constrained_fit_meets_end_conditions_exactly() -> None:
    T = 0.32
    t = np.linspace(0.0, T, 5)
    p = np.column_stack([0.1 * t + 0.02 * np.sin(20 * t), -0.05 * t])
    v = np.gradient(p, t, axis=0)
    start = EndCondition(position=[0.001, 0.002], velocity=[0.1, -0.04])
    end = EndCondition(acceleration=[0.0, 0.0])
    fit = fit_bezier(t, p, 5, T, velocities=v, start=start, end=end)
    np.testing.assert_allclose(fit(0.0), [0.001, 0.002], atol=1e-12)
    np.testing.assert_allclose(fit.derivative()(0.0), [0.1, -0.04], atol=1e-10)
    np.testing.assert_allclose(fit.derivative(2)(T), [0.0, 0.0], atol=1e-8)
    # The constrained fit is the best among curves meeting the conditions: perturbing a free
    # direction (one that keeps the conditions) never lowers the cost.
    def cost(c: np.ndarray) -> float:
        b = Bezier(c, T)
        return float(np.sum((b(t) - p) ** 2) + np.sum((b.derivative()(t) - v) ** 2))

    base = cost(fit.coefficients)
    # c2 moves neither the start position/velocity (c0, c1) nor the end acceleration (c3 … c5).
    for sign in (-1, 1):
        c = fit.coefficients.copy()
        c[2] += sign * 1e-4
        assert cost(c) >= base


def test_fit_rejects_underdetermined_and_bad_input() -> None:
    with pytest.raises(ValueError, match="do not determine"):
        fit_bezier([0.0, 0.1], [0.0, 1.0], 4, 0.2)
    with pytest.raises(ValueError, match="within"):
        fit_bezier([0.0, 0.5], [0.0, 1.0], 1, 0.2)
    with pytest.raises(ValueError, match="over-determine"):
        fit_bezier([0.0, 0.2], [0.0, 1.0], 2, 0.2, start=EndCondition(0.0, 0.0, 0.0), end=EndCondition(1.0))
    with pytest.raises(ValueError, match="cannot impose"):
        fit_bezier([0.0, 0.2], [0.0, 1.0], 1, 0.2, start=EndCondition(acceleration=0.0))
    with pytest.raises(ValueError, match="duration"):
        Bezier(np.zeros(3), 0.0)


def test_rest_to_rest_swing_curve() -> None:
    T = 0.32
    a, b = np.array([0.0, 0.1, 0.03]), np.array([0.05, 0.1, 0.03])
    curve = rest_to_rest(a, b, T, order=6, apex=[0.0, 0.0, 0.08])
    vel, acc = curve.derivative(), curve.derivative(2)
    for t in (0.0, T):
        np.testing.assert_allclose(vel(t), 0.0, atol=1e-12)
        np.testing.assert_allclose(acc(t), 0.0, atol=1e-9)
    np.testing.assert_allclose(curve(0.0), a, atol=1e-15)
    np.testing.assert_allclose(curve(T), b, atol=1e-15)
    np.testing.assert_allclose(curve(T / 2), [0.025, 0.1, 0.11], atol=1e-12)
    # Symmetric z profile peaks at the midpoint.
    z = curve(np.linspace(0.0, T, 101))[:, 2]
    assert math.isclose(z.max(), 0.11, abs_tol=1e-12) and int(np.argmax(z)) == 50
    with pytest.raises(ValueError, match="order"):
        rest_to_rest(a, b, T, order=5, apex=[0, 0, 0.08])
