# SPDX-License-Identifier: Apache-2.0
"""The interconnected LIP network on any team graph: cycles, stars, rings against independent derivations."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from team_shapes import GRAPHS, graph_shape

from coloco.models.lip import InterconnectedLIP, path_graph, validate_graph
from coloco.simhost.lip_world import LIPWorld
from coloco.supervisor.direct_loop import run_closed_loop
from coloco.supervisor.mpc import SupervisoryMPC

GOLDEN = Path(__file__).resolve().parent / "fixtures" / "lip_path_golden.npz"
G, ELL, M = 9.81, 0.5, 35.0


def numeric_jacobian(f, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    return np.column_stack([(f(x + eps * e) - f(x - eps * e)) / (2 * eps) for e in np.eye(x.size)])


def state_on(lip: InterconnectedLIP, starts: np.ndarray, rng: np.random.Generator, tangent: bool) -> tuple:
    """Positions near ``starts``, random velocities (projected onto the tangent space if asked), COPs near."""
    r = starts + rng.normal(scale=0.05, size=starts.shape)
    rd = rng.normal(scale=0.3, size=starts.shape)
    x = lip.pack(r, rd)
    if tangent:
        x = lip.project_velocities(x)
    u = (r + rng.normal(scale=0.1, size=r.shape)).ravel()
    return x, u


def edge_vectors(graph, v: np.ndarray) -> np.ndarray:
    """v_a − v_b per edge, written out independently of the model."""
    return np.array([v[a] - v[b] for a, b in graph])


def check_linearisation(lip: InterconnectedLIP, x: np.ndarray, u: np.ndarray) -> None:
    der = lip.derivatives(x, u)
    np.testing.assert_allclose(der.f, lip.f(x, u), atol=1e-12)
    scale = 1.0 + np.abs(der.f_x).max()
    np.testing.assert_allclose(der.f_x, numeric_jacobian(lambda z: lip.f(z, u), x), atol=1e-6 * scale)
    np.testing.assert_allclose(der.f_u, numeric_jacobian(lambda v: lip.f(x, v), u), atol=1e-6 * scale)
    for method in ("euler", "rk4"):
        A, B, d = lip.linearize(x, u, 0.08, method, substeps=2)

        def step(z: np.ndarray, v: np.ndarray, method: str = method) -> np.ndarray:
            return lip.step(z, v, 0.08, method, substeps=2)

        np.testing.assert_allclose(A, numeric_jacobian(lambda z: step(z, u), x), atol=2e-6 * scale)
        np.testing.assert_allclose(B, numeric_jacobian(lambda v: step(x, v), u), atol=2e-6 * scale)
        np.testing.assert_allclose(A @ x + B @ u + d, step(x, u), atol=1e-12)
    # zoh: the exact discretisation of the continuous linearisation, against that ODE's RK4 flow (80 steps).
    A, B, d = lip.linearize(x, u, 0.08, "zoh")

    def linear_flow(v: np.ndarray) -> np.ndarray:
        lin = lambda z: der.f + der.f_x @ (z - x) + der.f_u @ (v - u)  # noqa: E731
        z, h = x.copy(), 1e-3
        for _ in range(80):
            k1 = lin(z)
            k2 = lin(z + 0.5 * h * k1)
            k3 = lin(z + 0.5 * h * k2)
            z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + lin(z + h * k3))
        return z

    np.testing.assert_allclose(A @ x + B @ u + d, linear_flow(u), atol=1e-10)
    np.testing.assert_allclose(B, numeric_jacobian(linear_flow, u), atol=1e-8 * scale)


@pytest.mark.parametrize("name", GRAPHS)
def test_linearisation_matches_finite_differences(name: str) -> None:
    s = graph_shape(name)
    rng = np.random.default_rng(1)
    for hold in (0.0, 3.0):
        lengths = np.linalg.norm(edge_vectors(s.graph, s.starts), axis=1) * 1.02 if hold else None
        lip = InterconnectedLIP(s.n, link_lengths=lengths, link_hold=hold, graph=s.graph)
        x, u = state_on(lip, s.starts, rng, tangent=False)
        check_linearisation(lip, x, u)


@pytest.mark.parametrize("name", GRAPHS)
def test_multipliers_keep_every_bar_length_to_second_order(name: str) -> None:
    """Eq. (4) on every edge: d²/dt² ½‖e_k‖² = e_kᵀ ë_k + ‖ė_k‖² = 0 with the model's accelerations."""
    s = graph_shape(name)
    lip = s.model()
    rng = np.random.default_rng(2)
    for _ in range(10):
        x, u = state_on(lip, s.starts, rng, tangent=True)
        r, rd = lip.unpack(x)
        a = lip.accel(r, rd, u.reshape(s.n, 2))
        e, ed, edd = edge_vectors(s.graph, r), edge_vectors(s.graph, rd), edge_vectors(s.graph, a)
        second = np.einsum("ij,ij->i", e, edd) + np.einsum("ij,ij->i", ed, ed)
        assert np.max(np.abs(second)) < 1e-9 * (1 + np.abs(a).max())
        # Λ = J Jᵀ, written out from the edge list; L(λ) r = Jᵀ λ with zero net force.
        J = np.zeros((len(s.graph), 2 * s.n))
        for k, (i, j) in enumerate(s.graph):
            J[k, 2 * i : 2 * i + 2], J[k, 2 * j : 2 * j + 2] = e[k], -e[k]
        np.testing.assert_allclose(lip.Lambda(r.ravel()), J @ J.T, atol=1e-12)
        lam = lip.multipliers(r, rd, u.reshape(s.n, 2))
        force = lip.laplacian(lam) @ r.ravel()
        np.testing.assert_allclose(force, J.T @ lam, atol=1e-10)
        np.testing.assert_allclose(force.reshape(s.n, 2).sum(axis=0), 0.0, atol=1e-9)
        # The tangent-space projection zeroes every bar's length rate.
        assert np.abs(lip.constraint_residuals(x)[1]).max() < 1e-12


@pytest.mark.parametrize("name", GRAPHS)
def test_rk4_flow_keeps_every_bar_of_a_cycle(name: str) -> None:
    s = graph_shape(name)
    lip = s.model()
    x, u = state_on(lip, s.starts, np.random.default_rng(3), tangent=True)
    sq0, _ = lip.constraint_residuals(x)
    for _ in range(300):
        x = lip.step(x, u, 1e-3, "rk4")
    sq, rate = lip.constraint_residuals(x)
    assert np.abs(sq - sq0).max() < 1e-10 and np.abs(rate).max() < 1e-9


def test_the_path_equals_the_implementation_before_graphs() -> None:
    """Fixture made with models/lip.py as it was before team graphs (path only): the default path
    reproduces it (to 1e-12; bit for bit on the machine that made it), and the general code path
    (the same path given as reversed, flipped edges) agrees to round-off."""
    g = np.load(GOLDEN)
    for key in sorted(k[:-2] for k in g.files if k.endswith("_x")):
        n, hold = int(key.split("_")[0][1:]), float(key.split("_")[1][1:])
        lengths = g[key + "_L"] if key + "_L" in g.files else None
        lip = InterconnectedLIP(n, link_lengths=lengths, link_hold=hold)
        x, u = g[key + "_x"], g[key + "_u"]
        r, rd = lip.unpack(x)
        np.testing.assert_allclose(lip.multipliers(r, rd, u), g[key + "_lam"], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(lip.project_velocities(x), g[key + "_proj"], rtol=1e-12, atol=1e-12)
        flipped = [(b, a) for a, b in path_graph(n)][::-1]
        general = InterconnectedLIP(n, link_lengths=None if lengths is None else lengths[::-1], link_hold=hold,
                                    graph=flipped)  # fmt: skip
        assert not general.is_path
        for method in ("zoh", "rk4", "euler"):
            want = [g[f"{key}_{method}_{m}"] for m in "ABd"]
            for got, ref in zip(lip.linearize(x, u, 0.08, method), want, strict=True):
                np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * (1 + np.abs(ref).max()))
            for got, ref in zip(general.linearize(x, u, 0.08, method), want, strict=True):
                np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-11 * (1 + np.abs(ref).max()))


def test_incident_edges_name_the_neighbour_and_the_force_sign() -> None:
    lip = InterconnectedLIP(5, graph=graph_shape("star-n5").graph)
    assert lip.incident_edges(0) == ((0, 1, 1), (1, 2, 1), (2, 3, 1), (3, 4, 1))
    assert lip.incident_edges(3) == ((2, 0, -1),)
    assert lip.n_edges == 4 and not lip.is_path


@pytest.mark.parametrize(("edges", "starts", "lengths", "message"), [
    ([(0, 1), (1, 1)], None, None, r"edge 2 \[2, 2\] joins agent 2 to itself"),
    ([(0, 1), (1, 0)], None, None, r"edge 2 \[2, 1\] repeats an earlier edge"),
    ([(0, 1), (1, 3)], None, None, r"names agent 4, but the team has agents 1 … 3"),
    ([(0, 1)], None, None, r"disconnected: agents \[3\] are not linked to agent 1"),
    ([(0, 1, 2)], None, None, r"must be a pair"),
    ([(0, 1), (1, 2), (2, 0)], [[0, 0], [1, 0], [2, 0]], None, r"dependent at the start positions \(rank 2\)"),
    ([(0, 1), (1, 2)], [[0, 0], [1, 0], [1, 0]], None, r"edge 2 \[2, 3\]: the agents start at the same point"),
    ([(0, 1), (1, 2)], [[0, 0], [1, 0], [1, 1]], [1.0, 1.2], r"edge 2 \[2, 3\]: the starts are 1 m apart, the bar"),
])  # fmt: skip
def test_bad_graphs_are_refused_in_one_line(edges, starts, lengths, message) -> None:
    with pytest.raises(ValueError, match=message) as info:
        validate_graph(3, edges, None if starts is None else np.array(starts, float), lengths)
    assert "\n" not in str(info.value)


def test_good_graphs_pass_and_a_complete_graph_of_four_is_over_constrained() -> None:
    for name in GRAPHS:
        s = graph_shape(name)
        lengths = np.linalg.norm(edge_vectors(s.graph, s.starts), axis=1)
        assert validate_graph(s.n, s.graph, s.starts, lengths) == s.graph
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    k4 = [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3)]  # 6 bars > 2N − 3 = 5
    with pytest.raises(ValueError, match="dependent"):
        validate_graph(4, k4, square)
    assert validate_graph(4, k4[:5], square) == tuple(k4[:5])  # a braced square is rigid and independent


@pytest.mark.parametrize("name", GRAPHS)
def test_centralised_mpc_walks_a_graph_team_to_its_target(name: str) -> None:
    """The SupervisoryMPC's fixed pattern (dense per-stage blocks of A and B T) holds on any graph."""
    s = graph_shape(name)
    mpc = SupervisoryMPC(s.model(), s.team())
    res = run_closed_loop(mpc, LIPWorld(s.model(), s.x0()), s.team())
    assert res.outcome == "completed" and not res.failures
    assert res.max_error_m < 0.01, res.final_error_m
    assert res.constraint_drift < 1e-9
    assert res.max_abs_multiplier > 10.0  # the bars carry load (alternating phases)


@pytest.mark.parametrize("name", GRAPHS)
def test_link_hold_makes_every_bar_error_a_critically_damped_oscillator(name: str) -> None:
    """φ_k = ½(‖e_k‖² − c_k): φ̈ = ‖ė_k‖² + e_kᵀ ë_k from the model's accelerations is −2ω_h φ̇ − ω_h² φ on every edge."""
    s = graph_shape(name)
    rng = np.random.default_rng(4)
    hold = 3.0
    lengths = np.linalg.norm(edge_vectors(s.graph, s.starts), axis=1) * rng.uniform(0.95, 1.05, len(s.graph))
    lip = InterconnectedLIP(s.n, link_lengths=lengths, link_hold=hold, graph=s.graph)
    x, u = state_on(lip, s.starts, rng, tangent=False)
    r, rd = lip.unpack(x)
    a = lip.accel(r, rd, u.reshape(s.n, 2))
    e, ed, edd = edge_vectors(s.graph, r), edge_vectors(s.graph, rd), edge_vectors(s.graph, a)
    phi = 0.5 * (np.einsum("ij,ij->i", e, e) - lengths**2)
    phi_d = np.einsum("ij,ij->i", e, ed)
    phi_dd = np.einsum("ij,ij->i", ed, ed) + np.einsum("ij,ij->i", e, edd)
    assert np.abs(phi).max() > 1e-3  # the starts are off the nominal lengths
    np.testing.assert_allclose(phi_dd, -2.0 * hold * phi_d - hold**2 * phi, atol=1e-9)
