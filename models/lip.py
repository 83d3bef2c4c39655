# SPDX-License-Identifier: Apache-2.0
"""The interconnected linear inverted pendulum (LIP) network of paper Sec. 2.

Agents ``1 … N`` sit on an open path graph 1–2–…–N. Agent ``i`` has its centre of mass (COM)
``r_i ∈ R²`` in the horizontal plane of the world frame (x, y, metres) at constant height ℓ
and its centre of pressure (COP) ``u_i ∈ R²`` (world frame, metres). The holonomic constraints
``‖r_i − r_{i+1}‖² = c_i`` (Eq. 2) are held by interaction forces ``(r_i − r_j) λ_ij`` (N)
whose multipliers solve ``Λ_N(r) λ = b(r, ṙ, u)`` (Eq. 5). The equations of motion are
Eq. (6): ``r̈ = (g/ℓ)(r − u) + (1/m) L(λ) r``.

Layouts used everywhere in coloco:

- per-agent arrays have shape ``(N, 2)`` with columns (x, y);
- the network state is ``x = [r_1x, r_1y, …, r_Nx, r_Ny, ṙ_1x, ṙ_1y, …, ṙ_Ny]`` (4N,), metres
  and metres per second;
- the network input is ``u = [u_1x, u_1y, …, u_Ny]`` (2N,), metres.

With ``e_k = r_k − r_{k+1}`` and the constraint Jacobian ``J`` (row k: ``e_kᵀ`` at agent k,
``−e_kᵀ`` at agent k+1), one has ``Λ_N = J Jᵀ``, interaction forces ``Jᵀ λ = L(λ) r`` and
``b = −m ‖ė‖² − (m g/ℓ) J (r − u)``: this is the printed Eq. (5) (no sign change was needed,
see docs/EQUATIONS.md). Jacobians are analytic; the tests compare them with finite
differences, with Example 1's closed form for N = 2 and with the constraint identity (4).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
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


def expm_taylor(M: Array) -> Array:
    """Matrix exponential by scaling and squaring of a degree-12 Taylor polynomial (Horner form).

    ``M`` is scaled by 2⁻ˢ until its 1-norm is ≤ 1/4; the truncation error of the degree-12
    polynomial is then below (1/4)¹³/13! ≈ 2e-18 relative, before squaring. For the small,
    well-scaled matrices of a LIP network (‖M T_s‖₁ ≈ 1.5) this is as accurate as a general
    Padé implementation and several times cheaper (tests compare it with scipy.linalg.expm).
    """
    norm = float(np.abs(M).sum(axis=0).max())
    s = max(0, int(np.ceil(np.log2(norm / 0.25)))) if norm > 0.25 else 0
    A = M * (0.5**s)
    eye = np.eye(M.shape[0])
    E = eye + A / 12.0
    for k in range(11, 0, -1):
        E = eye + (A @ E) / k
    for _ in range(s):
        E = E @ E
    return E


class LIPNetwork:
    """Common machinery of LIP networks: the vector field, discretisations and their Jacobians.

    Subclasses provide :meth:`_accel_jac`, the COM accelerations and their Jacobians.
    """

    def __init__(self, n_agents: int, mass: float = 35.0, height: float = 0.5, g: float = 9.81):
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
            if method == "euler":
                x = x + h * self.f(x, u)
            else:
                k1 = self.f(x, u)
                k2 = self.f(x + 0.5 * h * k1, u)
                k3 = self.f(x + 0.5 * h * k2, u)
                k4 = self.f(x + h * k3, u)
                x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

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
        nx, nu = self.n_state, self.n_input
        der = self.derivatives(x, u)
        M = np.zeros((nx + nu + 1, nx + nu + 1))
        M[:nx, :nx] = der.f_x
        M[:nx, nx : nx + nu] = der.f_u
        M[:nx, -1] = der.f - der.f_x @ x - der.f_u @ u
        E = expm_taylor(M * Ts)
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


class InterconnectedLIP(LIPNetwork):
    """The interconnected LIP network on the open path graph 1–2–…–N (paper Eqs. 3–6)."""

    #: Edges shorter than this (m) count as coincident neighbours.
    min_edge_length = 1e-9

    def __init__(self, n_agents: int, mass: float = 35.0, height: float = 0.5, g: float = 9.81,
                 link_lengths: Array | None = None, link_hold: float = 0.0):  # fmt: skip
        """``link_lengths`` (N−1,) m and ``link_hold`` ω_h (rad/s): a planner's variant whose links are
        pulled back to those lengths (critically damped, ``φ̈ + 2ω_h φ̇ + ω_h² φ = 0`` with
        ``φ_k = ½(‖e_k‖² − c_k)``, docs/EQUATIONS.md); ω_h = 0 (default) is the paper's network."""
        super().__init__(n_agents, mass, height, g)
        if self.n_agents < 2:
            raise ValueError(f"an interconnected network needs at least 2 agents, got {n_agents}")
        n = self.n_agents
        if not (np.isfinite(link_hold) and link_hold >= 0.0):
            raise ValueError(f"link_hold must be a finite rate ≥ 0 (rad/s), got {link_hold!r}")
        if link_hold > 0.0 and link_lengths is None:
            raise ValueError("link_hold > 0 needs the link_lengths to hold")
        self.link_hold = float(link_hold)
        #: Squared link lengths c_k (N−1,) m² that ``link_hold`` restores (zeros when off).
        self.link_c = (np.zeros(n - 1) if link_lengths is None
                       else np.asarray(link_lengths, float).reshape(n - 1) ** 2)  # fmt: skip
        # Edge incidence E = D ⊗ I₂, D[k, k] = 1, D[k, k+1] = −1 (2(N−1), 2N).
        D = np.zeros((n - 1, n))
        D[np.arange(n - 1), np.arange(n - 1)] = 1.0
        D[np.arange(n - 1), np.arange(1, n)] = -1.0
        self._E = np.kron(D, np.eye(2))
        # Placement tensor: _placement[k, c, 2k + c] = 1, _placement[k, c, 2k + 2 + c] = −1.
        self._placement = self._E.reshape(n - 1, 2, 2 * n)
        m = n - 1
        self._diag = np.arange(m) * (m + 1)
        self._upper = np.arange(m - 1) * (m + 1) + 1
        self._lower = np.arange(1, m) * (m + 1) - 1

    # -- the paper's objects ------------------------------------------------------------------
    def edges(self, r: Array) -> Array:
        """Edge vectors ``e_k = r_k − r_{k+1}`` (N−1, 2), metres."""
        R = np.asarray(r, float).reshape(self.n_agents, 2)
        return R[:-1] - R[1:]

    def constraint_jacobian(self, r: Array) -> Array:
        """J (N−1, 2N): row k holds ``e_kᵀ`` at agent k and ``−e_kᵀ`` at agent k+1 (½ ∂‖e_k‖²/∂r)."""
        return self._edge_rows(self.edges(r))

    def Lambda(self, r: Array) -> Array:
        """Λ_N(r) (N−1, N−1) of Eq. (5): ``2‖e_k‖²`` on the diagonal, ``−e_kᵀ e_{k+1}`` beside it."""
        e = self.edges(r)
        n1 = self.n_agents - 1
        L = np.zeros((n1, n1))
        L[np.arange(n1), np.arange(n1)] = 2.0 * np.einsum("ij,ij->i", e, e)
        off = -np.einsum("ij,ij->i", e[:-1], e[1:])
        L[np.arange(n1 - 1), np.arange(1, n1)] = off
        L[np.arange(1, n1), np.arange(n1 - 1)] = off
        return L

    def b(self, r: Array, rdot: Array, u: Array) -> Array:
        """b(r, ṙ, u) (N−1,) of Eq. (5), in N·m: ``(mg/ℓ)e_kᵀ(u_k − u_{k+1}) − (mg/ℓ)‖e_k‖² − m‖ė_k‖²``,
        minus ``m(2ω_h e_kᵀė_k + ω_h² φ_k)`` with the link hold."""
        e, ed = self.edges(r), self.edges(rdot)
        du = self.edges(u)
        mg_l = self.mass * self.omega2
        return (
            mg_l * np.einsum("ij,ij->i", e, du)
            - mg_l * np.einsum("ij,ij->i", e, e)
            - self.mass * np.einsum("ij,ij->i", ed, ed)
            - self._hold_term(e, ed)
        )

    def _hold_term(self, e: Array, ed: Array) -> Array | float:
        """``m(2ω_h e_kᵀė_k + ω_h² φ_k)`` (N−1,) N·m, the link hold's part of −b (0.0 when off)."""
        w = self.link_hold
        if w == 0.0:
            return 0.0
        phi = 0.5 * (np.einsum("ij,ij->i", e, e) - self.link_c)
        return self.mass * (2.0 * w * np.einsum("ij,ij->i", e, ed) + w * w * phi)

    def multipliers(self, r: Array, rdot: Array, u: Array) -> Array:
        """Lagrange multipliers λ (N−1,) in N/m, ``λ_k = λ_{k,k+1}`` (Eq. 5, Theorem 1)."""
        rf, rdf, uf = self._flat(r, rdot, u)
        self._check_edges(np.einsum("ij,ij->i", self.edges(rf), self.edges(rf)))
        return np.linalg.solve(self.Lambda(rf), self.b(rf, rdf, uf))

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
    def _edge_rows(self, v: Array) -> Array:
        """Rows ``v_kᵀ`` at agent k and ``−v_kᵀ`` at agent k+1: (N−1, 2) → (N−1, 2N), batched."""
        return np.einsum("...kc,kcj->...kj", v, self._placement)

    def _check_edges(self, ee: Array) -> None:
        bad = ~(ee >= self.min_edge_length**2)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise CoincidentNeighboursError(
                f"agents {k + 1} and {k + 2} are coincident (|r_{k + 1} - r_{k + 2}| = "
                f"{np.sqrt(ee[k]) if ee[k] >= 0 else ee[k]:.3g} m): Λ_N is singular and λ is undefined (Theorem 1)"
            )

    def _accel_jac(self, r, rdot, u, jac):
        n = self.n_agents
        R, Rd, U = r.reshape(n, 2), rdot.reshape(n, 2), u.reshape(n, 2)
        e, ed, du = R[:-1] - R[1:], Rd[:-1] - Rd[1:], U[:-1] - U[1:]
        ee = np.einsum("ij,ij->i", e, e)
        self._check_edges(ee)
        mg_l = self.mass * self.omega2
        b = mg_l * (np.einsum("ij,ij->i", e, du) - ee) - self.mass * np.einsum("ij,ij->i", ed, ed)
        b -= self._hold_term(e, ed)
        Lam = np.zeros((n - 1, n - 1))
        Lam.flat[self._diag] = 2.0 * ee
        off = -np.einsum("ij,ij->i", e[:-1], e[1:])
        Lam.flat[self._upper] = off
        Lam.flat[self._lower] = off
        if not jac:
            lam = np.linalg.solve(Lam, b)
            J = self._edge_rows(e)
            return self.omega2 * (r - u) + (J.T @ lam) / self.mass, None, None, None
        J = self._edge_rows(e)
        Lam_inv = np.linalg.inv(Lam)
        lam = Lam_inv @ b
        phi = J.T @ lam  # interaction forces (2N,), N
        a = self.omega2 * (r - u) + phi / self.mass
        Lap = (self._E.T * np.repeat(lam, 2)) @ self._E  # L(λ)
        dphi = phi.reshape(n, 2)
        # ∂(Λλ)/∂r at fixed λ = Φ + J L(λ) with Φ row k = (φ_k − φ_{k+1})ᵀ at agent k, minus at k+1;
        # ∂b/∂r = (mg/ℓ) rows(Δu − 2e), ∂b/∂ṙ = −2m rows(ė), ∂b/∂u = (mg/ℓ) J.
        # The link hold adds −m(2ω_h ė + ω_h² e) to ∂b/∂r and −2mω_h e to ∂b/∂ṙ (per edge, as rows).
        w, m = self.link_hold, self.mass
        d_r = mg_l * (du - 2.0 * e) - (dphi[:-1] - dphi[1:]) - m * (2.0 * w * ed + w * w * e)
        rows = self._edge_rows(np.stack([d_r, -2.0 * m * ed - 2.0 * m * w * e]))
        rhs = np.concatenate([rows[0] - J @ Lap, rows[1], mg_l * J], axis=1)
        dlam = Lam_inv @ rhs
        n2 = 2 * n
        JT_m = J.T / self.mass
        jac_all = JT_m @ dlam  # (2N, 6N)
        jac_all[:, :n2] += Lap / self.mass
        jac_all[:, :n2].flat[:: n2 + 1] += self.omega2
        jac_all[:, 2 * n2 :].flat[:: n2 + 1] -= self.omega2
        return a, jac_all[:, :n2], jac_all[:, n2 : 2 * n2], jac_all[:, 2 * n2 :]
