# SPDX-License-Identifier: Apache-2.0
"""The interconnected linear inverted pendulum (LIP) network of paper Sec. 2.

Agents ``1 … N`` sit on a connected team graph: the paper's open path 1–2–…–N by default, or any
edge list (trees, stars, cycles such as a rigid triangle or a ring). Agent ``i`` has its centre of mass (COM)
``r_i ∈ R²`` in the horizontal plane of the world frame (x, y, metres) at constant height ℓ
and its centre of pressure (COP) ``u_i ∈ R²`` (world frame, metres). The holonomic constraints
``‖r_a − r_b‖² = c_k`` for every edge k = (a, b) (Eq. 2) are held by interaction forces ``(r_i − r_j) λ_ij`` (N)
whose multipliers solve ``Λ_N(r) λ = b(r, ṙ, u)`` (Eq. 5). The equations of motion are
Eq. (6): ``r̈ = (g/ℓ)(r − u) + (1/m) L(λ) r``.

Layouts used everywhere in coloco:

- per-agent arrays have shape ``(N, 2)`` with columns (x, y);
- the network state is ``x = [r_1x, r_1y, …, r_Nx, r_Ny, ṙ_1x, ṙ_1y, …, ṙ_Ny]`` (4N,), metres
  and metres per second;
- the network input is ``u = [u_1x, u_1y, …, u_Ny]`` (2N,), metres.

With ``e_k = r_a − r_b`` for edge k = (a, b) (0-based agents; on the path edge k is (k, k+1)) and
the constraint Jacobian ``J`` (row k: ``e_kᵀ`` at agent a, ``−e_kᵀ`` at agent b), one has
``Λ = J Jᵀ = (D Dᵀ) ∘ (e eᵀ)`` (D the signed incidence, ∘ the entrywise product), interaction forces
``Jᵀ λ = L(λ) r`` and ``b = −m ‖ė‖² − (m g/ℓ) J (r − u)``: on the path this is the printed Eq. (5)
(no sign change was needed, see docs/EQUATIONS.md). Jacobians are analytic; the tests compare them with finite
differences, with Example 1's closed form for N = 2 and with the constraint identity (4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class LIPParams:
    """One agent's linear inverted pendulum (paper Sec. 3): mass m (kg), COM height ℓ (m), gravity g (m/s²)."""

    mass: float = 35.0
    height: float = 0.5
    g: float = 9.81


#: The paper's agents: 35 kg, ℓ = 0.5 m (the only place these defaults live).
PAPER_LIP = LIPParams()
Method = Literal["euler", "rk4"]
Linearization = Literal["euler", "rk4", "zoh"]

#: Discretisations offered by :meth:`LIPNetwork.step` (and linearised by :meth:`LIPNetwork.linearize`).
METHODS: tuple[str, ...] = ("euler", "rk4")
#: Affine models offered by :meth:`LIPNetwork.linearize`: those of :data:`METHODS`, plus ``zoh``.
LINEARIZATIONS: tuple[str, ...] = ("euler", "rk4", "zoh")


class CoincidentNeighboursError(ValueError):
    """Two adjacent agents share a COM, so Λ_N is singular (Theorem 1's condition fails)."""


@dataclass(frozen=True)
class Derivatives:
    """Continuous-time vector field ``f`` (4N,) and its Jacobians ``f_x`` (4N, 4N), ``f_u`` (4N, 2N)."""

    f: Array
    f_x: Array
    f_u: Array


@dataclass(frozen=True)
class ConstraintLinearization:
    """The bar constraints ``Λ(r) λ = b(r, ṙ, u)`` linearised at ``(r̄, ṙ̄, ū)`` with λ free:
    ``Λ̄ λ − C_x (x − x̄) − C_u (u − ū) = b̄`` and interaction forces ``Jᵀ(r) λ ≈ J̄ᵀ λ + L(λ̄)(r − r̄)``.

    Attributes:
        lam: λ̄ (n_edges,) N/m, the multipliers at the point.
        Lam: Λ(r̄) (n_edges, n_edges) m².
        J: J(r̄) (n_edges, 2N) m.
        laplacian: L(λ̄) (2N, 2N) N/m.
        C: ``∂(b − Λ(r) λ̄)/∂(r, ṙ, u)`` at fixed λ̄ (n_edges, 6N): columns r (N·m/m), ṙ, u.
    """

    lam: Array
    Lam: Array
    J: Array
    laplacian: Array
    C: Array


_TAYLOR_COEFFS = tuple(1.0 / math.factorial(k) for k in range(13))


def expm_taylor(M: Array) -> Array:
    """Matrix exponential by scaling and squaring of a degree-12 Taylor polynomial.

    ``M`` is scaled by 2⁻ˢ until its 1-norm is ≤ 1/4; the truncation error of the degree-12
    polynomial is then below (1/4)¹³/13! ≈ 2e-18 relative, before squaring. The polynomial is
    evaluated by Paterson–Stockmeyer in powers of A⁴ (5 matrix products instead of Horner's 12).
    For the small, well-scaled matrices of a LIP network (‖M T_s‖₁ ≈ 1.5) this is as accurate as
    a general Padé implementation and several times cheaper (tests compare it with scipy.linalg.expm).
    """
    norm = float(np.abs(M).sum(axis=0).max())
    s = max(0, int(np.ceil(np.log2(norm / 0.25)))) if norm > 0.25 else 0
    A = M * (0.5**s)
    c = _TAYLOR_COEFFS
    A2 = A @ A
    A3 = A2 @ A
    A4 = A2 @ A2
    # p(A) = B0 + A4 (B1 + A4 (B2 + c12 A4)), B_i = c_{4i} I + c_{4i+1} A + c_{4i+2} A² + c_{4i+3} A³
    E = c[9] * A + c[10] * A2 + c[11] * A3 + c[12] * A4
    E.flat[:: E.shape[0] + 1] += c[8]
    E = A4 @ E
    E += c[5] * A + c[6] * A2 + c[7] * A3
    E.flat[:: E.shape[0] + 1] += c[4]
    E = A4 @ E
    E += c[1] * A + c[2] * A2 + c[3] * A3
    E.flat[:: E.shape[0] + 1] += c[0]
    for _ in range(s):
        E = E @ E
    return E


class LIPNetwork:
    """Common machinery of LIP networks: the vector field, discretisations and their Jacobians.

    Subclasses provide :meth:`_accel_jac`, the COM accelerations and their Jacobians.
    """

    def __init__(self, n_agents: int, mass: float = PAPER_LIP.mass, height: float = PAPER_LIP.height,
                 g: float = PAPER_LIP.g):  # fmt: skip
        if int(n_agents) != n_agents or n_agents < 1:
            raise ValueError(f"n_agents must be a positive integer, got {n_agents!r}")
        for name, value in (("mass", mass), ("height", height), ("g", g)):
            if not np.isfinite(value) or value <= 0.0:
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        self.n_agents = int(n_agents)
        self.mass = float(mass)
        self.height = float(height)
        self.g = float(g)
        #: ω² = g/ℓ (1/s²), the LIP's squared natural frequency.
        self.omega2 = self.g / self.height

    # -- state layout -------------------------------------------------------------------------
    @property
    def n_state(self) -> int:
        """Dimension of the network state x (4N)."""
        return 4 * self.n_agents

    @property
    def n_input(self) -> int:
        """Dimension of the network input u (2N)."""
        return 2 * self.n_agents

    def pack(self, r: Array, rdot: Array) -> Array:
        """Network state x (4N,) from COM positions and velocities (N, 2)."""
        return np.concatenate([np.asarray(r, float).ravel(), np.asarray(rdot, float).ravel()])

    def unpack(self, x: Array) -> tuple[Array, Array]:
        """COM positions and velocities (N, 2) from the network state x (4N,)."""
        n = self.n_agents
        x = np.asarray(x, float)
        return x[: 2 * n].reshape(n, 2), x[2 * n :].reshape(n, 2)

    # -- dynamics -----------------------------------------------------------------------------
    def _accel_jac(
        self, r: Array, rdot: Array, u: Array, jac: bool
    ) -> tuple[Array, Array | None, Array | None, Array | None]:
        """Accelerations (2N,) and, if ``jac``, their Jacobians wrt r, ṙ, u (each (2N, 2N))."""
        raise NotImplementedError

    def _accel_jacobian(self, z: Array) -> tuple[Array, Array]:
        """Accelerations (2N,) and their Jacobian wrt (r, ṙ, u) as one block (2N, 6N), at ``z = [r, ṙ, u]``
        (6N,); subclasses may compute it directly (:class:`InterconnectedLIP` does)."""
        n2 = 2 * self.n_agents
        a, a_r, a_rd, a_u = self._accel_jac(z[:n2], z[n2 : 2 * n2], z[2 * n2 :], jac=True)
        assert a_r is not None and a_rd is not None and a_u is not None
        return a, np.concatenate([a_r, a_rd, a_u], axis=1)

    def accel(self, r: Array, rdot: Array, u: Array) -> Array:
        """COM accelerations (N, 2) in m/s², world frame, for positions/velocities/COPs (N, 2)."""
        a, *_ = self._accel_jac(*self._flat(r, rdot, u), jac=False)
        return a.reshape(self.n_agents, 2)

    def f(self, x: Array, u: Array) -> Array:
        """Continuous vector field ẋ = f(x, u), (4N,)."""
        n2 = 2 * self.n_agents
        x = np.asarray(x, float)
        a, *_ = self._accel_jac(x[:n2], x[n2:], np.asarray(u, float).ravel(), jac=False)
        return np.concatenate([x[n2:], a])

    def derivatives(self, x: Array, u: Array) -> Derivatives:
        """f(x, u) with its analytic Jacobians."""
        n2 = 2 * self.n_agents
        x = np.asarray(x, float)
        a, a_r, a_rd, a_u = self._accel_jac(x[:n2], x[n2:], np.asarray(u, float).ravel(), jac=True)
        f_x = np.zeros((2 * n2, 2 * n2))
        f_x[:n2, n2:] = np.eye(n2)
        f_x[n2:, :n2] = a_r
        f_x[n2:, n2:] = a_rd
        f_u = np.zeros((2 * n2, n2))
        f_u[n2:] = a_u
        return Derivatives(np.concatenate([x[n2:], a]), f_x, f_u)

    def step(self, x: Array, u: Array, Ts: float, method: Method = "euler", substeps: int = 1) -> Array:
        """State after ``Ts`` seconds with the COPs ``u`` held constant (zero-order hold).

        ``method="euler"`` is the paper's Eq. (7), ``x + Ts f(x, u)``; ``method="rk4"`` is the
        classical fourth-order Runge–Kutta map. ``substeps`` splits ``Ts`` into equal steps.
        """
        self._check_method(method, substeps)
        h = Ts / substeps
        x = np.asarray(x, float).copy()
        u = np.asarray(u, float).ravel()
        for _ in range(substeps):
            x = x + h * self.f(x, u) if method == "euler" else self._rk4(x, u, h, self.f(x, u))
        return x

    def _rk4(self, x: Array, u: Array, h: float, k1: Array) -> Array:
        """One classical Runge–Kutta step of ``h`` s from ``x`` (4N,) with COPs ``u`` (2N,) held, given its first
        stage ``k1 = f(x, u)``."""
        k2 = self.f(x + 0.5 * h * k1, u)
        k3 = self.f(x + 0.5 * h * k2, u)
        k4 = self.f(x + h * k3, u)
        return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def linearize(
        self, x: Array, u: Array, Ts: float, method: Linearization = "euler", substeps: int = 1
    ) -> tuple[Array, Array, Array]:
        """Affine model ``x⁺ ≈ A x + B u + d`` at ``(x, u)`` over ``Ts`` seconds (paper Eq. 10).

        For ``euler`` and ``rk4``: ``A = ∂F/∂x`` (4N, 4N), ``B = ∂F/∂u`` (4N, 2N) and
        ``d = F(x, u) − A x − B u``, the exact Jacobians of the discrete map ``F`` of
        :meth:`step` with that method. For ``zoh``: the exact zero-order-hold discretisation of
        the continuous-time linearisation ``ẋ ≈ f + f_x (x − x₀) + f_u (u − u₀)``, one matrix
        exponential; it matches the Jacobian of the exact flow to O(Ts²) and costs one Jacobian
        evaluation instead of RK4's four (docs/EQUATIONS.md compares their prediction errors).
        """
        if method == "zoh":
            return self._linearize_zoh(np.asarray(x, float), np.asarray(u, float).ravel(), Ts)
        self._check_method(method, substeps)
        h = Ts / substeps
        x0 = np.asarray(x, float)
        u = np.asarray(u, float).ravel()
        nx, nu = self.n_state, self.n_input
        eye = np.eye(nx)
        A = eye.copy()
        B = np.zeros((nx, nu))
        xk = x0.copy()
        for _ in range(substeps):
            if method == "euler":
                d1 = self.derivatives(xk, u)
                As, Bs = eye + h * d1.f_x, h * d1.f_u
                xk = xk + h * d1.f
            else:
                d1 = self.derivatives(xk, u)
                d2 = self.derivatives(xk + 0.5 * h * d1.f, u)
                K2x = d2.f_x + 0.5 * h * d2.f_x @ d1.f_x
                K2u = 0.5 * h * d2.f_x @ d1.f_u + d2.f_u
                d3 = self.derivatives(xk + 0.5 * h * d2.f, u)
                K3x = d3.f_x + 0.5 * h * d3.f_x @ K2x
                K3u = 0.5 * h * d3.f_x @ K2u + d3.f_u
                d4 = self.derivatives(xk + h * d3.f, u)
                K4x = d4.f_x + h * d4.f_x @ K3x
                K4u = h * d4.f_x @ K3u + d4.f_u
                As = eye + (h / 6.0) * (d1.f_x + 2.0 * K2x + 2.0 * K3x + K4x)
                Bs = (h / 6.0) * (d1.f_u + 2.0 * K2u + 2.0 * K3u + K4u)
                xk = xk + (h / 6.0) * (d1.f + 2.0 * d2.f + 2.0 * d3.f + d4.f)
            A, B = As @ A, As @ B + Bs
        return A, B, xk - A @ x0 - B @ u

    def _linearize_zoh(self, x: Array, u: Array, Ts: float) -> tuple[Array, Array, Array]:
        """ZOH of the continuous linearisation as one exponential of ``Ts [[f_x, f_u, c], [0, 0, 0]]``,
        ``c = f − f_x x − f_u u``, the Jacobian block written straight into the augmented matrix."""
        n2 = 2 * self.n_agents
        nx, nu = 2 * n2, n2
        z = np.concatenate((x, u))
        a, jac = self._accel_jacobian(z)
        M = np.zeros((nx + nu + 1, nx + nu + 1))
        M[:n2, n2:nx].flat[:: n2 + 1] = Ts
        np.multiply(jac, Ts, out=M[n2:nx, : nx + nu])
        # c = f − f_x x − f_u u: zero in the position rows (ṙ − I ṙ), a − a_r r − a_ṙ ṙ − a_u u below
        M[n2:nx, -1] = Ts * (a - jac[:, :n2] @ z[:n2] - jac[:, n2:nx] @ z[n2:nx] - jac[:, nx:] @ z[nx:])
        E = expm_taylor(M)
        return E[:nx, :nx], E[:nx, nx : nx + nu], E[:nx, -1].copy()

    # -- helpers ------------------------------------------------------------------------------
    def _flat(self, r: Array, rdot: Array, u: Array) -> tuple[Array, Array, Array]:
        n2 = 2 * self.n_agents
        out = []
        for name, v in (("r", r), ("rdot", rdot), ("u", u)):
            a = np.asarray(v, float).ravel()
            if a.shape != (n2,):
                raise ValueError(f"{name} must hold {self.n_agents} (x, y) pairs, got shape {np.shape(v)}")
            out.append(a)
        return out[0], out[1], out[2]

    @staticmethod
    def _check_method(method: str, substeps: int) -> None:
        if method not in METHODS:
            raise ValueError(f"unknown discretisation {method!r}; choose one of {METHODS}")
        if int(substeps) != substeps or substeps < 1:
            raise ValueError(f"substeps must be a positive integer, got {substeps!r}")


class IndependentLIP(LIPNetwork):
    """N uncoupled LIPs, ``r̈_i = (g/ℓ)(r_i − u_i)``: the model of the individual-MPC baseline."""

    def _accel_jac(self, r, rdot, u, jac):
        a = self.omega2 * (r - u)
        if not jac:
            return a, None, None, None
        eye = np.eye(r.size)
        return a, self.omega2 * eye, np.zeros_like(eye), -self.omega2 * eye


Edge = tuple[int, int]


def path_graph(n_agents: int) -> tuple[Edge, ...]:
    """The paper's open path 1–2–…–N as 0-based edges ((0, 1), (1, 2), …)."""
    return tuple((k, k + 1) for k in range(n_agents - 1))


def validate_graph(n_agents: int, edges, starts: Array | None = None, lengths: Array | None = None,
                   tol: float = 1e-6) -> tuple[Edge, ...]:  # fmt: skip
    """Check a team graph and return its edges as 0-based int pairs; raise a one-line ValueError otherwise.

    ``edges`` are 0-based pairs (a, b); messages name agents and edges 1-based, as scenario files do.
    Rejected: an edge that is not a pair, references an agent outside 1 … N, joins an agent to itself,
    or repeats an edge (in either direction); a disconnected graph; with ``starts`` (N, 2) m, constraints
    that are dependent there (rank J < number of edges, e.g. a triangle of collinear agents, or more
    edges than 2N − 3) or coincident neighbours; with ``lengths`` (one per edge, m), starts whose edge
    lengths differ from them by more than ``tol`` (m).
    """
    n = int(n_agents)
    out: list[Edge] = []
    seen: set[frozenset[int]] = set()
    for k, edge in enumerate(edges):
        pair = tuple(edge)
        if len(pair) != 2 or not all(isinstance(v, (int, np.integer)) for v in pair):
            raise ValueError(f"graph edge {k + 1} must be a pair of agent numbers, got {list(edge)!r}")
        a, b = int(pair[0]), int(pair[1])
        for v in (a, b):
            if not 0 <= v < n:
                raise ValueError(f"graph edge {k + 1} [{a + 1}, {b + 1}] names agent {v + 1}, but the team has "
                                 f"agents 1 … {n}")  # fmt: skip
        if a == b:
            raise ValueError(f"graph edge {k + 1} [{a + 1}, {b + 1}] joins agent {a + 1} to itself")
        key = frozenset((a, b))
        if key in seen:
            raise ValueError(f"graph edge {k + 1} [{a + 1}, {b + 1}] repeats an earlier edge")
        seen.add(key)
        out.append((a, b))
    if not out:
        raise ValueError(f"the graph has no edges; a team of {n} agents needs at least {n - 1}")
    parent = list(range(n))

    def root(v: int) -> int:
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for a, b in out:
        parent[root(a)] = root(b)
    groups = {root(v) for v in range(n)}
    if len(groups) > 1:
        alone = sorted(v + 1 for v in range(n) if root(v) != root(0))
        raise ValueError(f"the graph is disconnected: agents {alone} are not linked to agent 1")
    if starts is not None:
        R = np.asarray(starts, float).reshape(n, 2)
        heads, tails = np.array([e[0] for e in out]), np.array([e[1] for e in out])
        e = R[heads] - R[tails]
        dist = np.linalg.norm(e, axis=1)
        for k in np.flatnonzero(dist < InterconnectedLIP.min_edge_length):
            a, b = out[k]
            raise ValueError(f"graph edge {k + 1} [{a + 1}, {b + 1}]: the agents start at the same point")
        if lengths is not None:
            L = np.asarray(lengths, float).ravel()
            if L.shape != (len(out),):
                raise ValueError(f"{len(L)} bar lengths given for {len(out)} graph edges")
            bad = np.abs(dist - L) > tol
            if np.any(bad):
                k = int(np.argmax(bad))
                a, b = out[k]
                raise ValueError(f"graph edge {k + 1} [{a + 1}, {b + 1}]: the starts are {dist[k]:.6g} m apart, "
                                 f"the bar is {L[k]:.6g} m long")  # fmt: skip
        D = np.zeros((len(out), n))
        D[np.arange(len(out)), heads] = 1.0
        D[np.arange(len(out)), tails] = -1.0
        J = np.einsum("kc,kcj->kj", e, np.kron(D, np.eye(2)).reshape(len(out), 2, 2 * n))
        sv = np.linalg.svd(J / dist.max(), compute_uv=False)
        rank = int(np.sum(sv > 1e-9 * max(1.0, sv[0])))
        if rank < len(out):
            raise ValueError(f"the graph's {len(out)} bar constraints are dependent at the start positions "
                             f"(rank {rank}): e.g. a cycle of collinear agents, or more than 2N − 3 = {2 * n - 3} "
                             f"bars")  # fmt: skip
    return tuple(out)


class InterconnectedLIP(LIPNetwork):
    """The interconnected LIP network (paper Eqs. 3–6) on a connected team graph (default: the open path)."""

    #: Edges shorter than this (m) count as coincident neighbours.
    min_edge_length = 1e-9

    def __init__(self, n_agents: int, mass: float = PAPER_LIP.mass, height: float = PAPER_LIP.height,
                 g: float = PAPER_LIP.g, link_lengths: Array | None = None, link_hold: float = 0.0,
                 graph=None):  # fmt: skip
        """``link_lengths`` (one per edge) m and ``link_hold`` ω_h (rad/s): a planner's variant whose links
        are pulled back to those lengths (critically damped, ``φ̈ + 2ω_h φ̇ + ω_h² φ = 0`` with
        ``φ_k = ½(‖e_k‖² − c_k)``, docs/EQUATIONS.md); ω_h = 0 (default) is the paper's network.
        ``graph``: 0-based edges (a, b), ``e_k = r_a − r_b``; None is the path (0, 1), (1, 2), …. Only the
        graph's structure is checked here (:func:`validate_graph` without positions)."""
        super().__init__(n_agents, mass, height, g)
        if self.n_agents < 2:
            raise ValueError(f"an interconnected network needs at least 2 agents, got {n_agents}")
        n = self.n_agents
        path = path_graph(n)
        self.graph: tuple[Edge, ...] = path if graph is None else validate_graph(n, graph)
        #: True on the paper's path 1–2–…–N (its tridiagonal Λ is filled directly, as before graphs existed).
        self.is_path = self.graph == path
        m = self.n_edges
        if not (np.isfinite(link_hold) and link_hold >= 0.0):
            raise ValueError(f"link_hold must be a finite rate ≥ 0 (rad/s), got {link_hold!r}")
        if link_hold > 0.0 and link_lengths is None:
            raise ValueError("link_hold > 0 needs the link_lengths to hold")
        self.link_hold = float(link_hold)
        #: Squared link lengths c_k (one per edge) m² that ``link_hold`` restores (zeros when off).
        self.link_c = (np.zeros(m) if link_lengths is None
                       else np.asarray(link_lengths, float).reshape(m) ** 2)  # fmt: skip
        self._heads = np.array([a for a, _ in self.graph], dtype=np.int64)
        self._tails = np.array([b for _, b in self.graph], dtype=np.int64)
        # Signed incidence D (m, N): +1 at the edge's first agent, −1 at its second; E = D ⊗ I₂ (2m, 2N).
        D = np.zeros((m, n))
        D[np.arange(m), self._heads] = 1.0
        D[np.arange(m), self._tails] = -1.0
        self._D = D
        self._DDt = D @ D.T  # 2 on the diagonal, ±1 where two edges share an agent
        self._E = np.kron(D, np.eye(2))
        # Placement tensor: _placement[k, c, 2a + c] = 1, _placement[k, c, 2b + c] = −1.
        self._placement = self._E.reshape(m, 2, 2 * n)
        self._diag = np.arange(m) * (m + 1)
        self._upper = np.arange(m - 1) * (m + 1) + 1
        self._lower = np.arange(1, m) * (m + 1) - 1
        self._D4 = D[:, :, None]  # (m, N, 1): the incidence broadcast over (x, y)
        #: E_kᵀE_k per edge, flattened (m, 4N²), so that L(λ) = Σ_k λ_k E_kᵀE_k (E_k: edge k's two rows of E) is one
        #: product — where no agent has more than two bars: every entry then sums at most two terms, so any
        #: summation order gives the bits of ``Eᵀ diag(λ) E`` (None otherwise: that product is used).
        E3 = self._E.reshape(m, 2, 2 * n)
        self._edge_laplacians = (np.einsum("kci,kcj->kij", E3, E3).reshape(m, 4 * n * n)
                                 if np.abs(D).sum(axis=0).max() <= 2 else None)  # fmt: skip
        #: ω² [I, 0, −I] (2N, 6N): the LIPs' own part of ∂a/∂(r, ṙ, u).
        self._omega2_block = np.concatenate([np.eye(2 * n), np.zeros((2 * n, 2 * n)), -np.eye(2 * n)], axis=1)
        self._omega2_block *= self.omega2

    # -- the graph ----------------------------------------------------------------------------
    @property
    def n_edges(self) -> int:
        """Number of bars (edges of the team graph)."""
        return len(self.graph)

    def incident_edges(self, agent: int) -> tuple[tuple[int, int, int], ...]:
        """Edges at ``agent`` (0-based) as (edge index, neighbour, sign): the force of edge k on the agent
        is ``sign · e_k λ_k`` (+1 if the agent is the edge's first end)."""
        return tuple((k, b if a == agent else a, 1 if a == agent else -1)
                     for k, (a, b) in enumerate(self.graph) if agent in (a, b))  # fmt: skip

    # -- the paper's objects ------------------------------------------------------------------
    def edges(self, r: Array) -> Array:
        """Edge vectors ``e_k = r_a − r_b`` (n_edges, 2), metres."""
        R = np.asarray(r, float).reshape(self.n_agents, 2)
        if self.is_path:
            return R[:-1] - R[1:]
        return R[self._heads] - R[self._tails]

    def constraint_jacobian(self, r: Array) -> Array:
        """J (n_edges, 2N): row k holds ``e_kᵀ`` at agent a and ``−e_kᵀ`` at agent b (½ ∂‖e_k‖²/∂r)."""
        return self._edge_rows(self.edges(r))

    def Lambda(self, r: Array) -> Array:
        """Λ(r) = J Jᵀ (n_edges, n_edges) of Eq. (5): ``2‖e_k‖²`` on the diagonal, ``±e_kᵀ e_l`` where
        edges k and l share an agent (on the path: ``−e_kᵀ e_{k+1}`` beside the diagonal)."""
        return self._lambda_matrix(self.edges(r))

    def b(self, r: Array, rdot: Array, u: Array) -> Array:
        """b(r, ṙ, u) (n_edges,) of Eq. (5), in N·m: ``(mg/ℓ)e_kᵀ(u_a − u_b) − (mg/ℓ)‖e_k‖² − m‖ė_k‖²``,
        minus ``m(2ω_h e_kᵀė_k + ω_h² φ_k)`` with the link hold."""
        return self._edge_b(self.edges(r), self.edges(rdot), self.edges(u))[1]

    def _hold_term(self, e: Array, ed: Array) -> Array | float:
        """``m(2ω_h e_kᵀė_k + ω_h² φ_k)`` (n_edges,) N·m, the link hold's part of −b (0.0 when off)."""
        w = self.link_hold
        if w == 0.0:
            return 0.0
        phi = 0.5 * (np.einsum("ij,ij->i", e, e) - self.link_c)
        return self.mass * (2.0 * w * np.einsum("ij,ij->i", e, ed) + w * w * phi)

    def rk4_step_with_multipliers(self, x: Array, u: Array, Ts: float) -> tuple[Array, Array]:
        """:meth:`step` with ``method="rk4"`` (one step of ``Ts`` s, COPs ``u`` (2N,) held) and the multipliers
        λ (n_edges,) N/m at ``(x, u)`` — those its first stage evaluates, so the world's per-tick λ costs no
        evaluation of its own (the same values as :meth:`multipliers`, to the last bit)."""
        x = np.asarray(x, float)
        u = np.asarray(u, float).ravel()
        n2 = 2 * self.n_agents
        a, lam = self._accel_and_multipliers(x[:n2], x[n2:], u)
        return self._rk4(x, u, Ts, np.concatenate([x[n2:], a])), lam  # first stage: f(x, u)

    def multipliers(self, r: Array, rdot: Array, u: Array) -> Array:
        """Lagrange multipliers λ (n_edges,) in N/m, one per edge (Eq. 5, Theorem 1)."""
        rf, rdf, uf = self._flat(r, rdot, u)
        return self._edge_multipliers(self.edges(rf), self.edges(rdf), self.edges(uf))

    def laplacian(self, lam: Array) -> Array:
        """Weighted Laplacian L(λ) (2N, 2N) of Eq. (6); ``L(λ) r`` are the interaction forces (N)."""
        lam = np.asarray(lam, float).ravel()
        return self._E.T @ (np.repeat(lam, 2)[:, None] * self._E)

    def constraint_residuals(self, x: Array) -> tuple[Array, Array]:
        """``(‖e_k‖², e_kᵀ ė_k)`` per edge: squared lengths (m²) and their half-rates (m²/s)."""
        r, rd = self.unpack(x)
        e, ed = self.edges(r), self.edges(rd)
        return np.einsum("ij,ij->i", e, e), np.einsum("ij,ij->i", e, ed)

    def project_velocities(self, x: Array) -> Array:
        """``x`` (4N,) with the COM velocities replaced by the nearest ones (least squares) that keep
        every link length constant: ``ṙ ← ṙ − Jᵀ(J Jᵀ)⁻¹ J ṙ`` (the tangent space of M).

        The network imposes its links at the acceleration level, so its predictions keep every
        link's length rate ``e_kᵀ ė_k`` constant. Full-order agents hold their bars with
        compliant arms: their COM distances breathe by millimetres and their relative velocities
        along the links are not zero; fed as measured, such a rate persists in every prediction
        and the MPC fights it with growing interaction forces (a full-order N = 4 walk diverged
        within 9 domains, docs/CONTROLLER.md). Positions are kept; the corrections are equal and
        opposite between neighbours, so the team's mean velocity is kept.
        """
        n = self.n_agents
        x = np.asarray(x, float)
        r, rd = x[: 2 * n], x[2 * n :]
        J = self.constraint_jacobian(r)
        return np.concatenate([r, rd - J.T @ np.linalg.solve(J @ J.T, J @ rd)])

    # -- internals ----------------------------------------------------------------------------
    def _lambda_matrix(self, e: Array) -> Array:
        """Λ = J Jᵀ from the edge vectors: the path's tridiagonal fill, else ``(D Dᵀ) ∘ (e eᵀ)``."""
        if not self.is_path:
            return self._DDt * (e @ e.T)
        m = self.n_edges
        L = np.zeros((m, m))
        L.flat[self._diag] = 2.0 * np.einsum("ij,ij->i", e, e)
        off = -np.einsum("ij,ij->i", e[:-1], e[1:])
        L.flat[self._upper] = off
        L.flat[self._lower] = off
        return L

    def _edge_rows(self, v: Array) -> Array:
        """Rows ``v_kᵀ`` at agent a and ``−v_kᵀ`` at agent b: (n_edges, 2) → (n_edges, 2N), batched."""
        return np.einsum("...kc,kcj->...kj", v, self._placement)

    def _edge_diff(self, V: Array) -> Array:
        """``V_a − V_b`` per edge for per-agent rows V (N, 2) → (n_edges, 2)."""
        if self.is_path:
            return V[:-1] - V[1:]
        return V[self._heads] - V[self._tails]

    def _check_edges(self, ee: Array) -> None:
        bad = ~(ee >= self.min_edge_length**2)
        if np.any(bad):
            k = int(np.argmax(bad))
            a, b = self.graph[k]
            raise CoincidentNeighboursError(
                f"agents {a + 1} and {b + 1} are coincident (|r_{a + 1} - r_{b + 1}| = "
                f"{np.sqrt(ee[k]) if ee[k] >= 0 else ee[k]:.3g} m): Λ_N is singular and λ is undefined (Theorem 1)"
            )

    def _edge_b(self, e: Array, ed: Array, du: Array) -> tuple[Array, Array]:
        """(‖e_k‖², b_k) per edge from the edge vectors of positions, velocities and COPs (each (n_edges, 2)):
        b of Eq. (5), N·m, written out per component (the world's RK4 evaluates it four times a tick); raises
        :class:`CoincidentNeighboursError` for a vanishing edge."""
        ex, ey = e[:, 0], e[:, 1]
        ee = ex * ex + ey * ey
        if not (ee >= self.min_edge_length**2).all():
            self._check_edges(ee)
        mg_l = self.mass * self.omega2
        b = mg_l * (ex * du[:, 0] + ey * du[:, 1] - ee) - self.mass * (ed[:, 0] * ed[:, 0] + ed[:, 1] * ed[:, 1])
        if self.link_hold != 0.0:
            b -= self._hold_term(e, ed)
        return ee, b

    def _edge_multipliers(self, e: Array, ed: Array, du: Array) -> Array:
        """λ (n_edges,) N/m solving Λ λ = b (Eq. 5) from the edge vectors (each (n_edges, 2))."""
        ee, b = self._edge_b(e, ed, du)
        if self.n_edges == 1:
            return b / (2.0 * ee)  # Λ = 2‖e‖²
        return np.linalg.solve(self._lambda_matrix(e), b)

    def _interaction(self, e: Array, lam: Array) -> Array:
        """Jᵀλ (2N,) N: ``+λ_k e_k`` at edge k's first agent, ``−λ_k e_k`` at its second."""
        f = e * lam[:, None]
        if self.is_path:
            phi = np.zeros((self.n_agents, 2))
            phi[:-1] += f
            phi[1:] -= f
            return phi.ravel()
        return (self._D.T @ f).ravel()

    def linearize_constraints(self, x: Array, u: Array) -> ConstraintLinearization:
        """The bar constraints Λ(r) λ = b(r, ṙ, u) (Eq. 5) linearised at ``(x, u)`` with λ kept free
        (:class:`ConstraintLinearization`): the banded planner's stage rows (docs/SUPERVISOR.md)."""
        n2 = 2 * self.n_agents
        x = np.asarray(x, float)
        u = np.asarray(u, float).ravel()
        r, rdot = x[:n2], x[n2:]
        n = self.n_agents
        e, ed, du = (self._edge_diff(v.reshape(n, 2)) for v in (r, rdot, u))
        J, Lam, _, lam, _, Lap, rhs = self._constraint_terms(e, ed, du)
        return ConstraintLinearization(lam, Lam, J, Lap, rhs)

    def _constraint_terms(self, e: Array, ed: Array, du: Array) -> tuple[Array, ...]:
        """J, Λ, Λ⁻¹, λ, the interaction forces Jᵀλ (2N,), L(λ) and ∂(b − Λλ)/∂(r, ṙ, u) at fixed λ
        (n_edges, 6N), from the edge vectors (each (n_edges, 2))."""
        n = self.n_agents
        _, b = self._edge_b(e, ed, du)
        mg_l = self.mass * self.omega2
        Lam = self._lambda_matrix(e)
        J = self._edge_rows(e)
        Lam_inv = np.linalg.inv(Lam)
        lam = Lam_inv @ b
        phi = J.T @ lam  # interaction forces (2N,), N
        Lap = (self._E.T * np.repeat(lam, 2)) @ self._E  # L(λ)
        dphi = phi.reshape(n, 2)
        # ∂(Λλ)/∂r at fixed λ = Φ + J L(λ) with Φ row k = (φ_a − φ_b)ᵀ at agent a, minus at b;
        # ∂b/∂r = (mg/ℓ) rows(Δu − 2e), ∂b/∂ṙ = −2m rows(ė), ∂b/∂u = (mg/ℓ) J.
        # The link hold adds −m(2ω_h ė + ω_h² e) to ∂b/∂r and −2mω_h e to ∂b/∂ṙ (per edge, as rows).
        w, m = self.link_hold, self.mass
        d_r = mg_l * (du - 2.0 * e) - self._edge_diff(dphi)
        d_rd = -2.0 * m * ed
        if w != 0.0:  # (without the hold these terms are exact zeros: skipping them changes no bit)
            d_r -= m * (2.0 * w * ed + w * w * e)
            d_rd -= 2.0 * m * w * e
        rows = self._edge_rows(np.stack([d_r, d_rd]))
        rhs = np.concatenate([rows[0] - J @ Lap, rows[1], mg_l * J], axis=1)
        return J, Lam, Lam_inv, lam, phi, Lap, rhs

    def _accel_and_multipliers(self, r: Array, rdot: Array, u: Array) -> tuple[Array, Array]:
        """Accelerations a = ω²(r − u) + Jᵀλ/m (2N,) m/s² and the multipliers λ (n_edges,) N/m they use."""
        n = self.n_agents
        e = self._edge_diff(r.reshape(n, 2))
        lam = self._edge_multipliers(e, self._edge_diff(rdot.reshape(n, 2)), self._edge_diff(u.reshape(n, 2)))
        return self.omega2 * (r - u) + self._interaction(e, lam) / self.mass, lam

    def _accel_jac(self, r, rdot, u, jac):
        if not jac:
            return self._accel_and_multipliers(r, rdot, u)[0], None, None, None
        n2 = 2 * self.n_agents
        a, jac_all = self._accel_jacobian(np.concatenate((r, rdot, u)))
        return a, jac_all[:, :n2], jac_all[:, n2 : 2 * n2], jac_all[:, 2 * n2 :]

    def _accel_jacobian(self, z: Array) -> tuple[Array, Array]:
        """Accelerations (2N,) and ∂a/∂(r, ṙ, u) (2N, 6N) at ``z = [r, ṙ, u]`` (6N,).

        ``a = ω²(r − u) + Jᵀλ/m`` with ``λ = Λ⁻¹ b``, so ``∂a/∂z = ω²[I, 0, −I] + [L(λ), 0, 0]/m +
        Jᵀ Λ⁻¹ C / m`` with C = ∂(b − Λ(r)λ)/∂z at fixed λ (the rows of :meth:`_constraint_terms`). The same
        products in the same order as there (so the same values to the last bit), with fewer numpy calls: the
        three edge differences in one, J and the rows of C by broadcasting the incidence, Λ⁻¹ = 1/(2‖e‖²) for
        one bar, and no concatenation.
        """
        n, m = self.n_agents, self.n_edges
        n2 = 2 * n
        Z = z.reshape(3, n, 2)
        V = Z[:, :-1] - Z[:, 1:] if self.is_path else Z[:, self._heads] - Z[:, self._tails]  # (3, m, 2)
        e, ed, du = V[0], V[1], V[2]
        mass, mg_l = self.mass, self.mass * self.omega2
        # b of Eq. (5) as _edge_b forms it (the same sums: the same bits), from two reductions
        ee, _, e_du = (V * e).sum(axis=2)  # ‖e‖², eᵀė, eᵀΔu per edge
        if not (float(ee[0]) >= self.min_edge_length**2 if m == 1 else (ee >= self.min_edge_length**2).all()):
            self._check_edges(ee)
        b = mg_l * (e_du - ee) - mass * (ed * ed).sum(axis=1)
        if self.link_hold != 0.0:
            b -= self._hold_term(e, ed)
        D = self._D
        J = (D[:, :, None] * e[:, None, :]).reshape(m, n2)  # row k: e_kᵀ at agent a, −e_kᵀ at b
        Lam_inv = (1.0 / (2.0 * ee)).reshape(1, 1) if m == 1 else np.linalg.inv(self._lambda_matrix(e))
        lam = Lam_inv @ b
        phi = J.T @ lam  # interaction forces (2N,), N
        if self._edge_laplacians is not None:  # L(λ) = Σ_k λ_k E_kᵀE_k in one product
            Lap = (lam @ self._edge_laplacians).reshape(n2, n2)
        else:
            Lap = (self._E.T * np.repeat(lam, 2)) @ self._E
        P = phi.reshape(n, 2)
        # Per edge the (r, ṙ, u) terms of C: (mg/ℓ)(Δu − 2e) − Δφ, −2m ė, (mg/ℓ) e (+ the link hold's)
        terms = np.empty((m, 3, 1, 2))
        d_r, d_rd = terms[:, 0, 0], terms[:, 1, 0]
        np.subtract(mg_l * (du - 2.0 * e), P[:-1] - P[1:] if self.is_path else P[self._heads] - P[self._tails],
                    out=d_r)  # fmt: skip
        np.multiply(-2.0 * mass, ed, out=d_rd)
        np.multiply(mg_l, e, out=terms[:, 2, 0])
        w = self.link_hold
        if w != 0.0:  # (without the hold these terms are exact zeros: skipping them changes no bit)
            d_r -= mass * (2.0 * w * ed + w * w * e)
            d_rd -= 2.0 * mass * w * e
        rows = self._D4[:, None] * terms  # (m, 3, N, 2): at agent a, minus at b
        C = rows.reshape(m, 3 * n2)
        C[:, :n2] -= J @ Lap
        jac_all = (J.T / mass) @ (Lam_inv @ C)  # (2N, 6N)
        jac_all[:, :n2] += Lap / mass
        jac_all += self._omega2_block
        return self.omega2 * (z[:n2] - z[2 * n2 :]) + phi / mass, jac_all
