# SPDX-License-Identifier: Apache-2.0
"""The supervisory MPC with the bar multipliers λ as decision variables: banded stages (``formulation: banded``).

The default formulation (:class:`~coloco.supervisor.mpc.SupervisoryMPC`) discretises the linearised network
``ṙ̈ = ω²(r − u) + Jᵀλ/m`` with λ = Λ⁻¹b eliminated; Λ⁻¹ of a connected graph is dense, so every stage's
dynamics block is a dense 4N × 4N matrix and the solve grows like N³. Here λ stays in the QP and every row
touches only neighbours (for a path graph every block is banded). Per stage j = 0 … N_h − 1 the variables
are ``w_j`` (2N), ``λ̃_j`` (n_edges) and ``x_{j+1}`` (4N); with the linearisation point ``(x̄, ū)`` = the
event's ``(x[k], u[k−1])``, ``λ̄`` its multipliers, ``L̄ = L(λ̄)``, ``J̄ = J(r̄)``, ``Λ̄ = Λ(r̄)`` and
``C = ∂(b − Λλ̄)/∂(r, ṙ, u)`` (:class:`~coloco.models.lip.ConstraintLinearization`):

- **interaction forces** (linearised bilinear term ``Jᵀ(r)λ = L(λ)r``), held over the sample at its
  midpoint ``x_{j+½} = (x_j + x_{j+1})/2``: ``φ_j = J̄ᵀ λ_j + L̄ (r_{j+½} − r̄)``;
- **dynamics** (4N rows): each agent's LIP ``r̈ = ω²(r − u) + φ/m`` discretised exactly with u and φ held:
  ``r⁺ = ch r + (sh/ω) ṙ − (ch − 1) u + ((ch − 1)/ω²) φ/m``, ``ṙ⁺ = ω sh r + ch ṙ − ω sh u + (sh/ω) φ/m``,
  ``ch = cosh ωT_s``, ``sh = sinh ωT_s`` (the same 2 × 2 map for every agent and axis);
- **bar constraints** (n_edges rows), linearised at the midpoint: ``Λ̄ λ_j − C (x_{j+½}, u_j) = b̄ − C (x̄, ū)``.

λ is scaled, ``λ = m ω² λ̃``, and the constraint rows divided by m ω², so that every coefficient is O(1).
Eliminating λ from these rows gives back the default's continuous-time linearisation; only the
discretisation differs (exact ZOH there, per-agent exact flow with a midpoint force here: one-step
error O(T_s³), docs/SUPERVISOR.md). Friction rows, bounds and cost are the default's.
"""

from __future__ import annotations

import math

import numpy as np

from coloco.models.gait import TeamGait
from coloco.models.lip import ConstraintLinearization, InterconnectedLIP
from coloco.supervisor.mpc import Array, KKTSolverName, SupervisoryMPC
from coloco.supervisor.planner_settings import MPCSettings
from coloco.supervisor.sparse_pattern import FixedPattern


class BandedSupervisoryMPC(SupervisoryMPC):
    """The event-based MPC over the interconnected network with λ as stage variables (banded stages)."""

    def __init__(self, model: InterconnectedLIP, team: TeamGait, settings: MPCSettings | None = None,
                 kkt_solver: KKTSolverName = "sparse_multistage"):  # fmt: skip
        if not isinstance(model, InterconnectedLIP):
            raise TypeError("the banded formulation needs an InterconnectedLIP (bars with multipliers)")
        super().__init__(model, team, settings, kkt_solver)

    def _n_multipliers(self) -> int:
        return self.model.n_edges

    # -- structure, once ----------------------------------------------------------------------
    def _stage_masks(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Structural non-zeros of one stage's rows (4N dynamics, then n_edges constraints) in the columns
        ``[λ_j, x_{j+1}]`` ("next"), ``x_j`` ("prev") and ``w_j``, from the team graph alone."""
        n, m = self._n, self._nl
        inc = np.zeros((m, n), bool)  # edge k touches agent i
        for k, (a, b) in enumerate(self.model.graph):
            inc[k, a] = inc[k, b] = True
        adj = (inc.T.astype(int) @ inc.astype(int) > 0) | np.eye(n, dtype=bool)  # agents sharing a bar, or equal
        eye2 = np.eye(2, dtype=bool)
        coupled = np.kron(adj, eye2)  # L(λ) per axis (2N, 2N)
        eye = np.eye(2 * n, dtype=bool)
        zero = np.zeros((2 * n, 2 * n), bool)
        inc_c = np.kron(inc, np.ones((1, 2), bool))  # (m, 2N): agents of edge k, both axes
        near_c = np.kron(inc.astype(int) @ adj.astype(int) > 0, np.ones((1, 2), bool))  # agents next to edge k
        lam_rows = inc_c.T  # J̄ᵀ (2N, m)
        con_lam = inc.astype(int) @ inc.T.astype(int) > 0  # Λ̄: edges sharing an agent
        nxt = np.block([
            [lam_rows, eye | coupled, zero],
            [lam_rows, coupled, eye],
            [con_lam, near_c, inc_c],
        ])  # fmt: skip
        prev = np.block([[eye | coupled, eye], [eye | coupled, eye], [near_c, inc_c]])
        w = np.vstack([np.kron(np.eye(n, dtype=bool), np.ones((2, 2), bool))] * 2 + [inc_c])
        return nxt, prev, w

    def _build_dynamics(self) -> None:
        nx, nw, m, Nh = self._nx, self._nw, self._nl, self.horizon
        nr = nx + m
        self._nr = nr
        self._mask_next, self._mask_prev, self._mask_w = self._stage_masks()
        eq = FixedPattern(Nh * nr, Nh * self._ns)

        def entries(mask: np.ndarray, r0: int, c0: int) -> tuple[Array, Array, Array]:
            rows, cols = np.nonzero(mask)
            return rows + r0, cols + c0, np.zeros(len(rows))

        def stacked(mask: np.ndarray, c0s: list[int], stages: range) -> tuple[Array, Array, Array]:
            parts = [entries(mask, j * nr, c0) for j, c0 in zip(stages, c0s, strict=True)]
            return tuple(np.concatenate([p[i] for p in parts]) for i in range(3))  # type: ignore[return-value]

        stages = range(Nh)
        self._slot_next = eq.add_entries(*stacked(self._mask_next, [self._w(j) + nw for j in stages], stages))
        self._slot_w = eq.add_entries(*stacked(self._mask_w, [self._w(j) for j in stages], stages))
        self._slot_prev = None
        if Nh > 1:
            later = range(1, Nh)
            self._slot_prev = eq.add_entries(*stacked(self._mask_prev, [self._x(j) for j in later], later))
        self._eq = eq
        self._Aeq = eq.freeze()
        self._beq = np.zeros(Nh * nr)

    def _tabulate_dynamics(self) -> None:
        Nh = self.horizon
        self._idx_next = self._eq.data_index(self._slot_next).reshape(Nh, -1)
        self._idx_w = self._eq.data_index(self._slot_w).reshape(Nh, -1)
        self._idx_prev = self._eq.data_index(self._slot_prev).reshape(Nh - 1, -1) if self._slot_prev else None

    # -- one event ----------------------------------------------------------------------------
    def _linearize(self, x: Array, u_prev: Array) -> tuple[ConstraintLinearization, Array, Array]:
        u = np.asarray(u_prev, float).ravel()
        return self.model.linearize_constraints(x, u), x, u

    def _fill_dynamics(self, x0: Array, lin: tuple, centers: Array, axes: Array) -> None:
        Nh, nw, n, nr = self.horizon, self._nw, self._n, self._nr
        nxt, prev, u_rows, const = stage_rows(self.model, self.sample_time, *lin)
        eq = self._Aeq.data
        eq[self._idx_next] = nxt[self._mask_next]
        if self._idx_prev is not None:
            eq[self._idx_prev] = prev[self._mask_prev]
        # u_rows T per stage and agent: (N, nr, 2) @ (Nh, N, 2, 2) → (Nh, N, nr, 2) → (Nh, nr, N·2)
        UT = np.matmul(u_rows.reshape(nr, n, 2).transpose(1, 0, 2), axes).transpose(0, 2, 1, 3).reshape(Nh, nr, nw)
        eq[self._idx_w] = UT[:, self._mask_w]
        beq = const - centers.reshape(Nh, nw) @ u_rows.T
        beq[0] -= prev @ x0
        self._beq[:] = beq.ravel()


def stage_rows(model: InterconnectedLIP, Ts: float, lin: ConstraintLinearization, x_bar: Array,
               u_bar: Array) -> tuple[Array, Array, Array, Array]:  # fmt: skip
    """One stage's rows (4N dynamics, then n_edges bar constraints) as dense blocks ``(next, prev, u_rows, const)``:
    ``next · [λ̃_j, x_{j+1}] + prev · x_j + u_rows · u_j = const`` for the linearisation ``lin`` at ``(x̄, ū)``
    over a sample of ``Ts`` s, λ = m ω² λ̃ (the same rows for every stage of an event)."""
    n2, m = model.n_input, model.n_edges
    nx = 2 * n2
    omega = math.sqrt(model.omega2)
    ch, sh = math.cosh(omega * Ts), math.sinh(omega * Ts)
    beta_r, beta_v = (ch - 1.0) / model.omega2, sh / omega  # state per unit acceleration held: r, ṙ
    s = model.mass * model.omega2
    half_L = lin.laplacian / (2.0 * model.mass)  # L̄ / (2m): the midpoint's acceleration per m of position
    Cr, Cv, Cu = lin.C[:, :n2] / s, lin.C[:, n2:nx] / s, lin.C[:, nx:] / s
    eye = np.eye(n2)
    JT = lin.J.T * model.omega2  # acceleration per unit λ̃
    nxt = np.zeros((nx + m, m + nx))
    nxt[:n2, :m] = -beta_r * JT
    nxt[n2:nx, :m] = -beta_v * JT
    nxt[:n2, m : m + n2] = eye - beta_r * half_L
    nxt[n2:nx, m : m + n2] = -beta_v * half_L
    nxt[n2:nx, m + n2 :] = eye
    nxt[nx:, :m] = lin.Lam
    nxt[nx:, m : m + n2] = -0.5 * Cr
    nxt[nx:, m + n2 :] = -0.5 * Cv
    prev = np.zeros((nx + m, nx))
    prev[:n2, :n2] = -ch * eye - beta_r * half_L
    prev[:n2, n2:] = -(sh / omega) * eye
    prev[n2:nx, :n2] = -omega * sh * eye - beta_v * half_L
    prev[n2:nx, n2:] = -ch * eye
    prev[nx:, :n2] = -0.5 * Cr
    prev[nx:, n2:] = -0.5 * Cv
    u_rows = np.zeros((nx + m, n2))
    u_rows[:n2] = (ch - 1.0) * eye
    u_rows[n2:nx] = omega * sh * eye
    u_rows[nx:] = -Cu
    r_bar, rd_bar = x_bar[:n2], x_bar[n2:]
    accel_bar = 2.0 * (half_L @ r_bar)  # L̄ r̄ / m
    const = np.empty(nx + m)
    const[:n2] = -beta_r * accel_bar
    const[n2:nx] = -beta_v * accel_bar
    const[nx:] = lin.Lam @ lin.lam / s - Cr @ r_bar - Cv @ rd_bar - Cu @ u_bar
    return nxt, prev, u_rows, const


def predict_sample(model: InterconnectedLIP, Ts: float, x: Array, u: Array) -> tuple[Array, Array]:
    """The banded model's state after one sample of ``Ts`` s from ``x`` (4N,) with the COPs ``u`` (2N,) held,
    linearised at ``(x, u)``, and the sample's midpoint multipliers λ (n_edges,) N/m."""
    x = np.asarray(x, float)
    u = np.asarray(u, float).ravel()
    nxt, prev, u_rows, const = stage_rows(model, Ts, model.linearize_constraints(x, u), x, u)
    sol = np.linalg.solve(nxt, const - prev @ x - u_rows @ u)
    m = model.n_edges
    return sol[m:], sol[:m] * model.mass * model.omega2
