# SPDX-License-Identifier: Apache-2.0
"""The interconnected LIP network against independent derivations (paper Sec. 2)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from coloco.models.lip import CoincidentNeighboursError, IndependentLIP, InterconnectedLIP, expm_taylor

G, ELL, M = 9.81, 0.5, 35.0


def random_state(rng: np.random.Generator, n: int, on_manifold: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Positions spaced ~1 m apart along a random chain, velocities and COPs nearby."""
    steps = rng.normal(size=(n - 1, 2))
    steps /= np.linalg.norm(steps, axis=1, keepdims=True)
    r = np.vstack([np.zeros(2), np.cumsum(steps * rng.uniform(0.5, 1.5, size=(n - 1, 1)), axis=0)])
    rd = rng.normal(scale=0.3, size=(n, 2))
    if on_manifold:  # project velocities onto e_kᵀ ė_k = 0 (the tangent space of M)
        lip = InterconnectedLIP(n)
        J = lip.constraint_jacobian(r.ravel())
        v = rd.ravel()
        rd = (v - J.T @ np.linalg.solve(J @ J.T, J @ v)).reshape(n, 2)
    return r, rd


def numeric_jacobian(f, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    return np.column_stack([(f(x + eps * e) - f(x - eps * e)) / (2 * eps) for e in np.eye(x.size)])


@given(n=st.integers(2, 7), seed=st.integers(0, 2**31))
@settings(max_examples=40, deadline=None)
def test_jacobians_match_finite_differences(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    lip = InterconnectedLIP(n)
    r, rd = random_state(rng, n)
    x = lip.pack(r, rd)
    u = (r + rng.normal(scale=0.1, size=r.shape)).ravel()
    der = lip.derivatives(x, u)
    np.testing.assert_allclose(der.f, lip.f(x, u), atol=1e-12)
    scale = 1.0 + np.abs(der.f_x).max()
    np.testing.assert_allclose(der.f_x, numeric_jacobian(lambda z: lip.f(z, u), x), atol=1e-6 * scale)
    np.testing.assert_allclose(der.f_u, numeric_jacobian(lambda v: lip.f(x, v), u), atol=1e-6 * scale)


def test_example_1_closed_form() -> None:
    """N = 2: Eq. (3) with λ from Eq. (5) equals the paper's Example 1."""
    rng = np.random.default_rng(3)
    lip = InterconnectedLIP(2, M, ELL, G)
    for _ in range(20):
        r1, r2 = rng.normal(size=2), rng.normal(size=2) + np.array([0.0, 1.0])
        v1, v2 = rng.normal(size=2), rng.normal(size=2)
        u1, u2 = r1 + rng.normal(scale=0.1, size=2), r2 + rng.normal(scale=0.1, size=2)
        e, ed, du = r1 - r2, v1 - v2, u1 - u2
        ee = e @ e
        common = -G / (2 * ELL) * e + G * e * (e @ du) / (2 * ELL * ee) - e * (ed @ ed) / (2 * ee)
        a1 = G / ELL * (r1 - u1) + common
        a2 = G / ELL * (r2 - u2) - common
        got = lip.accel(np.array([r1, r2]), np.array([v1, v2]), np.array([u1, u2]))
        np.testing.assert_allclose(got, [a1, a2], atol=1e-12)


@given(n=st.integers(2, 8), seed=st.integers(0, 2**31))
@settings(max_examples=40, deadline=None)
def test_constraint_identity_holds_on_the_manifold(n: int, seed: int) -> None:
    """Eq. (4): (r_i − r_j)ᵀ(r̈_i − r̈_j) + ‖ṙ_i − ṙ_j‖² = 0 for every edge, any COPs."""
    rng = np.random.default_rng(seed)
    lip = InterconnectedLIP(n)
    r, rd = random_state(rng, n, on_manifold=True)
    u = r + rng.normal(scale=0.2, size=r.shape)
    a = lip.accel(r, rd, u)
    e, ed, ea = r[:-1] - r[1:], rd[:-1] - rd[1:], a[:-1] - a[1:]
    residual = np.einsum("ij,ij->i", e, ea) + np.einsum("ij,ij->i", ed, ed)
    assert np.max(np.abs(residual)) < 1e-9 * (1 + np.abs(a).max())


@given(n=st.integers(2, 10), seed=st.integers(0, 2**31))
@settings(max_examples=60, deadline=None)
def test_lambda_is_symmetric_positive_definite_and_equals_JJt(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    lip = InterconnectedLIP(n)
    r, _ = random_state(rng, n)
    Lam = lip.Lambda(r.ravel())
    J = lip.constraint_jacobian(r.ravel())
    np.testing.assert_allclose(Lam, Lam.T)
    np.testing.assert_allclose(Lam, J @ J.T, atol=1e-12)
    assert np.linalg.eigvalsh(Lam).min() > 0


def test_laplacian_times_r_is_the_interaction_force() -> None:
    rng = np.random.default_rng(5)
    lip = InterconnectedLIP(4)
    r, rd = random_state(rng, 4)
    u = r + 0.05
    lam = lip.multipliers(r, rd, u)
    L = lip.laplacian(lam)
    force = L @ r.ravel()
    np.testing.assert_allclose(force, lip.constraint_jacobian(r.ravel()).T @ lam, atol=1e-10)
    # Interaction forces are internal: they sum to zero.
    np.testing.assert_allclose(force.reshape(4, 2).sum(axis=0), 0.0, atol=1e-10)
    np.testing.assert_allclose(lip.accel(r, rd, u), G / ELL * (r - u) + force.reshape(4, 2) / M, atol=1e-10)


SHAPES = [(2, None, 0.0), (5, None, 0.0), (5, None, 4.0), (3, [(0, 1), (1, 2), (2, 0)], 0.0),
          (5, [(0, k) for k in range(1, 5)], 2.0)]  # paths with and without the link hold, a triangle, a star


@pytest.mark.parametrize(("n", "graph", "hold"), SHAPES)
def test_the_world_s_acceleration_is_equation_6_with_lambda_from_equation_5(n: int, graph, hold: float) -> None:
    """The no-Jacobian path (the world's RK4) against Λ = J Jᵀ, b and r̈ = (g/ℓ)(r − u) + Jᵀλ/m assembled here."""
    rng = np.random.default_rng(n + int(hold))
    r = rng.normal(size=(n, 2)) * 1.5
    rd, u = rng.normal(scale=0.3, size=(n, 2)), r + rng.normal(scale=0.1, size=(n, 2))
    edges = graph or [(k, k + 1) for k in range(n - 1)]
    lengths = np.array([np.linalg.norm(r[a] - r[b]) for a, b in edges]) * 0.98
    lip = InterconnectedLIP(n, graph=graph, link_hold=hold, link_lengths=lengths if hold else None)
    J = lip.constraint_jacobian(r.ravel())
    b = []
    for (a, c), length in zip(edges, lengths, strict=True):  # Eq. (5) with the link hold's term, edge by edge
        e, ed, du = r[a] - r[c], rd[a] - rd[c], u[a] - u[c]
        phi = 0.5 * (e @ e - length**2)
        b.append(M * G / ELL * (e @ du - e @ e) - M * (ed @ ed) - M * (2 * hold * (e @ ed) + hold**2 * phi))
    lam = np.linalg.solve(J @ J.T, np.array(b))
    np.testing.assert_allclose(lip.b(r, rd, u), b, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(lip.multipliers(r, rd, u), lam, rtol=1e-12, atol=1e-12)
    expected = G / ELL * (r - u).ravel() + J.T @ lam / M
    np.testing.assert_allclose(lip.accel(r, rd, u).ravel(), expected, rtol=1e-12, atol=1e-12)


RINGS = [(6, [(k, (k + 1) % 6) for k in range(6)], 0.0), (4, None, 0.0)]


@pytest.mark.parametrize(("n", "graph", "hold"), SHAPES + RINGS)
def test_the_planner_s_jacobian_is_the_constraint_terms_formula_to_the_last_bit(n: int, graph, hold: float) -> None:
    """``_accel_jacobian`` (the linearisation's, fewer numpy calls) against the products of ``_constraint_terms``
    (which the banded planner shares) in their original order: equal bits, so the plans of the dense planner do
    not move (docs/SUPERVISOR.md, "Timing")."""
    rng = np.random.default_rng(7 * n + int(hold))
    r = rng.normal(size=(n, 2)) * 1.5
    rd, u = rng.normal(scale=0.3, size=(n, 2)), r + rng.normal(scale=0.1, size=(n, 2))
    edges = graph or [(k, k + 1) for k in range(n - 1)]
    lengths = np.array([np.linalg.norm(r[a] - r[b]) for a, b in edges]) * 0.98
    lip = InterconnectedLIP(n, graph=graph, link_hold=hold, link_lengths=lengths if hold else None)
    e, ed, du = (lip._edge_diff(v) for v in (r, rd, u))
    J, _, Lam_inv, _, phi, Lap, rhs = lip._constraint_terms(e, ed, du)
    n2 = 2 * n
    expected = (J.T / M) @ (Lam_inv @ rhs)
    expected[:, :n2] += Lap / M
    expected[:, :n2].flat[:: n2 + 1] += G / ELL
    expected[:, 2 * n2 :].flat[:: n2 + 1] -= G / ELL
    a, jac = lip._accel_jacobian(np.concatenate([r.ravel(), rd.ravel(), u.ravel()]))
    assert np.array_equal(jac, expected)
    assert np.array_equal(a, G / ELL * (r - u).ravel() + phi / M)


@pytest.mark.parametrize(("n", "graph", "hold"), SHAPES + RINGS)
def test_the_world_s_step_with_multipliers_is_step_and_multipliers_to_the_last_bit(n: int, graph, hold: float) -> None:
    """The world's tick takes λ from its RK4's first stage (``rk4_step_with_multipliers``): the same state and the
    same λ, bit for bit, as :meth:`multipliers` then :meth:`step` with ``rk4``."""
    rng = np.random.default_rng(11 * n + int(hold))
    r = rng.normal(size=(n, 2)) * 1.5
    edges = graph or [(k, k + 1) for k in range(n - 1)]
    lengths = np.array([np.linalg.norm(r[a] - r[b]) for a, b in edges])
    lip = InterconnectedLIP(n, graph=graph, link_hold=hold, link_lengths=lengths if hold else None)
    x = np.concatenate([r.ravel(), rng.normal(scale=0.3, size=2 * n)])
    for _ in range(20):
        u = (x[: 2 * n] + rng.normal(scale=0.05, size=2 * n)).reshape(n, 2)
        r_now, rd_now = lip.unpack(x)
        expected_lam = lip.multipliers(r_now, rd_now, u)
        expected_x = lip.step(x, u, 1e-3, "rk4")
        x_next, lam = lip.rk4_step_with_multipliers(x, u, 1e-3)
        assert np.array_equal(lam, expected_lam) and np.array_equal(x_next, expected_x)
        x = x_next


def test_coincident_neighbours_raise_a_clear_error() -> None:
    lip = InterconnectedLIP(3)
    r = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]])
    with pytest.raises(CoincidentNeighboursError, match="agents 2 and 3"):
        lip.accel(r, np.zeros((3, 2)), r)
    with pytest.raises(ValueError, match="at least 2"):
        InterconnectedLIP(1)
    with pytest.raises(ValueError, match="mass"):
        InterconnectedLIP(2, mass=-1.0)


@pytest.mark.parametrize("method", ["euler", "rk4"])
def test_linearize_is_the_jacobian_of_step(method: str) -> None:
    rng = np.random.default_rng(7)
    lip = InterconnectedLIP(3)
    r, rd = random_state(rng, 3)
    x, u = lip.pack(r, rd), (r + 0.03).ravel()
    A, B, d = lip.linearize(x, u, 0.08, method, substeps=2)
    step = lambda z, v: lip.step(z, v, 0.08, method, substeps=2)  # noqa: E731
    np.testing.assert_allclose(A, numeric_jacobian(lambda z: step(z, u), x), atol=2e-7)
    np.testing.assert_allclose(B, numeric_jacobian(lambda v: step(x, v), u), atol=2e-7)
    np.testing.assert_allclose(A @ x + B @ u + d, step(x, u), atol=1e-12)


def test_euler_is_equation_7() -> None:
    rng = np.random.default_rng(8)
    lip = InterconnectedLIP(2)
    r, rd = random_state(rng, 2)
    x, u = lip.pack(r, rd), r.ravel()
    np.testing.assert_allclose(lip.step(x, u, 0.08, "euler"), x + 0.08 * lip.f(x, u))
    A, B, _ = lip.linearize(x, u, 0.08, "euler")
    der = lip.derivatives(x, u)
    np.testing.assert_allclose(A, np.eye(8) + 0.08 * der.f_x)
    np.testing.assert_allclose(B, 0.08 * der.f_u)


def test_zoh_linearisation_is_exact_for_the_linear_lip_and_close_for_the_network() -> None:
    # Uncoupled LIP: linear, so the zoh model is the exact flow (cosh/sinh closed form).
    lip1 = IndependentLIP(1)
    w = np.sqrt(G / ELL)
    A, B, d = lip1.linearize(np.zeros(4), np.zeros(2), 0.08, "zoh")
    c, s = np.cosh(w * 0.08), np.sinh(w * 0.08)
    np.testing.assert_allclose(A[0, 0], c, rtol=1e-12)
    np.testing.assert_allclose(A[0, 2], s / w, rtol=1e-12)
    np.testing.assert_allclose(A[2, 0], w * s, rtol=1e-12)
    np.testing.assert_allclose(B[0, 0], 1 - c, rtol=1e-12)
    np.testing.assert_allclose(d, 0.0, atol=1e-15)
    # Network: the affine model reproduces the accurate flow far better than Euler does.
    rng = np.random.default_rng(9)
    lip = InterconnectedLIP(3)
    r, rd = random_state(rng, 3, on_manifold=True)
    x, u = lip.pack(r, rd), (r + 0.02).ravel()
    exact = lip.step(x, u, 0.08, "rk4", substeps=80)
    errs = {}
    for m in ("euler", "rk4", "zoh"):
        A, B, d = lip.linearize(x, u, 0.08, m)
        errs[m] = np.abs(A @ x + B @ u + d - exact).max()
    assert errs["zoh"] < errs["euler"] / 20 and errs["rk4"] < errs["euler"] / 20


def test_expm_taylor_matches_scipy() -> None:
    rng = np.random.default_rng(10)
    for scale in (0.01, 0.5, 3.0, 20.0):
        Mx = rng.normal(size=(13, 13)) * scale / 13
        np.testing.assert_allclose(expm_taylor(Mx), expm(Mx), rtol=1e-11, atol=1e-12)


def test_rk4_flow_keeps_the_constraint_manifold() -> None:
    rng = np.random.default_rng(11)
    lip = InterconnectedLIP(4)
    r, rd = random_state(rng, 4, on_manifold=True)
    x = lip.pack(r, rd)
    u = (r + rng.normal(scale=0.05, size=r.shape)).ravel()
    sq0, _ = lip.constraint_residuals(x)
    for _ in range(500):
        x = lip.step(x, u, 1e-3, "rk4")
    sq, half_rate = lip.constraint_residuals(x)
    assert np.abs(sq - sq0).max() < 1e-10
    assert np.abs(half_rate).max() < 1e-9


def held_network(rng: np.random.Generator, n: int, hold: float) -> tuple[InterconnectedLIP, np.ndarray, np.ndarray]:
    """A network with the link hold at rate ``hold``, nominal lengths perturbed from a random state's."""
    r, rd = random_state(rng, n)
    e = r[:-1] - r[1:]
    lengths = np.linalg.norm(e, axis=1) * rng.uniform(0.9, 1.1, size=n - 1)
    lip = InterconnectedLIP(n, link_lengths=lengths, link_hold=hold)
    u = (r + rng.normal(scale=0.1, size=r.shape)).ravel()
    return lip, lip.pack(r, rd), u


@given(n=st.integers(2, 6), seed=st.integers(0, 2**31))
@settings(max_examples=25, deadline=None)
def test_link_hold_jacobians_match_finite_differences(n: int, seed: int) -> None:
    lip, x, u = held_network(np.random.default_rng(seed), n, hold=4.0)
    der = lip.derivatives(x, u)
    scale = 1.0 + np.abs(der.f_x).max()
    np.testing.assert_allclose(der.f_x, numeric_jacobian(lambda z: lip.f(z, u), x), atol=1e-6 * scale)
    np.testing.assert_allclose(der.f_u, numeric_jacobian(lambda v: lip.f(x, v), u), atol=1e-6 * scale)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_link_hold_makes_each_link_error_a_critically_damped_oscillator(n: int) -> None:
    """With φ_k = ½(‖e_k‖² − c_k): φ̈ = ‖ė_k‖² + e_kᵀ ë_k from the model's accelerations equals
    −2ω_h φ̇ − ω_h² φ at any state (and 0 = the paper's constraint when ω_h = 0)."""
    rng = np.random.default_rng(n)
    for hold in (0.0, 3.0):
        lip, x, u = held_network(rng, n, hold)
        r, rd = lip.unpack(x)
        a = lip.accel(r, rd, u.reshape(n, 2))
        e, ed, edd = r[:-1] - r[1:], rd[:-1] - rd[1:], a[:-1] - a[1:]
        phi = 0.5 * (np.einsum("ij,ij->i", e, e) - lip.link_c)
        phi_d = np.einsum("ij,ij->i", e, ed)
        phi_dd = np.einsum("ij,ij->i", ed, ed) + np.einsum("ij,ij->i", e, edd)
        np.testing.assert_allclose(phi_dd, -2.0 * hold * phi_d - hold**2 * phi, atol=1e-9)


def test_link_hold_off_is_the_paper_network_and_bad_settings_are_refused() -> None:
    rng = np.random.default_rng(0)
    r, rd = random_state(rng, 3)
    x, u = InterconnectedLIP(3).pack(r, rd), r.ravel()
    lengths = np.linalg.norm(r[:-1] - r[1:], axis=1) * 1.05
    np.testing.assert_array_equal(InterconnectedLIP(3, link_lengths=lengths).f(x, u), InterconnectedLIP(3).f(x, u))
    with pytest.raises(ValueError, match="link_lengths"):
        InterconnectedLIP(3, link_hold=2.0)
    with pytest.raises(ValueError, match="link_hold"):
        InterconnectedLIP(3, link_lengths=lengths, link_hold=-1.0)
