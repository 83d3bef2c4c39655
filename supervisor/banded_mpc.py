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
        # np.nonzero below and np.flatnonzero list a block's entries in the same (row-major) order
        self._flat_next, self._flat_prev, self._flat_w = (
            np.flatnonzero(k) for k in (self._mask_next, self._mask_prev, self._mask_w))
        self._rows = StageRows(self.model, self.sample_time)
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
        self._idx_prev = None
        if self._slot_prev is not None:
            self._idx_prev = self._eq.data_index(self._slot_prev).reshape(Nh - 1, -1)

    # -- one event ----------------------------------------------------------------------------
    def _linearize(self, x: Array, u_prev: Array) -> tuple[ConstraintLinearization, Array, Array]:
        u = np.asarray(u_prev, float).ravel()
        return self.model.linearize_constraints(x, u), x, u

    def _fill_dynamics(self, x0: Array, lin: tuple, centers: Array, axes: Array) -> None:
        Nh, nw, n, nr = self.horizon, self._nw, self._n, self._nr
        nxt, prev, u_rows, const = self._rows.fill(*lin)
        eq = self._Aeq.data
        eq[self._idx_next] = nxt.take(self._flat_next)
        if self._idx_prev is not None:
            eq[self._idx_prev] = prev.take(self._flat_prev)
        # u_rows T per stage and agent: (N, nr, 2) @ (Nh, N, 2, 2) → (Nh, N, nr, 2) → (Nh, nr, N·2)
        UT = np.matmul(u_rows.reshape(nr, n, 2).transpose(1, 0, 2), axes).transpose(0, 2, 1, 3).reshape(Nh, nr, nw)
        eq[self._idx_w] = UT.reshape(Nh, -1)[:, self._flat_w]
        beq = const - centers.reshape(Nh, nw) @ u_rows.T
        beq[0] -= prev @ x0
        self._beq[:] = beq.ravel()


class StageRows:
    """One stage's rows (4N dynamics, then n_edges bar constraints) as dense blocks for a network and a sample
    time, ``next · [λ̃_j, x_{j+1}] + prev · x_j + u_rows · u_j = const`` (the same rows for every stage of an
    event), λ = m ω² λ̃. The agent flow's entries are written once; :meth:`fill` rewrites the event's parts in
    place and returns the blocks (valid until the next call)."""

    def __init__(self, model: InterconnectedLIP, Ts: float):
        self.n2, self.m = n2, m = model.n_input, model.n_edges
        self.nx = nx = 2 * n2
        omega = math.sqrt(model.omega2)
        ch, sh = math.cosh(omega * Ts), math.sinh(omega * Ts)
        self._ch_sh = (ch, omega * sh)
        beta_r, beta_v = (ch - 1.0) / model.omega2, sh / omega  # state per unit acceleration held: r, ṙ
        self._scale = s = model.mass * model.omega2
        # factors of the event's terms: λ̃ → acceleration ω² J̄ᵀ; midpoint position → acceleration L̄ / (2m)
        self._lam_r, self._lam_v = -beta_r * model.omega2, -beta_v * model.omega2
        self._half_r, self._half_v = -beta_r / (2.0 * model.mass), -beta_v / (2.0 * model.mass)
        self._beta = (beta_r, beta_v)
        self._mass = model.mass
        self._con = -0.5 / s
        eye = np.eye(n2)
        self.next = np.zeros((nx + m, m + nx))
        self.next[n2:nx, m + n2 :] = eye
        self.prev = np.zeros((nx + m, nx))
        self.prev[:n2, n2:] = -(sh / omega) * eye
        self.prev[n2:nx, n2:] = -ch * eye
        self.u_rows = np.zeros((nx + m, n2))
        self.u_rows[:n2] = (ch - 1.0) * eye
        self.u_rows[n2:nx] = omega * sh * eye
        self.const = np.empty(nx + m)
        width = m + nx
        self._diag_next = np.arange(n2) * (width + 1) + m  # flat positions of next[i, m + i], i < 2N
        self._diag_prev_r = np.arange(n2) * (nx + 1)  # prev[i, i]
        self._diag_prev_v = (n2 + np.arange(n2)) * nx + np.arange(n2)  # prev[2N + i, i]
        self._point = np.empty(nx + n2)

    def fill(self, lin: ConstraintLinearization, x_bar: Array, u_bar: Array) -> tuple[Array, Array, Array, Array]:
        """The blocks ``(next, prev, u_rows, const)`` for the linearisation ``lin`` at ``(x̄, ū)``."""
        n2, m, nx = self.n2, self.m, self.nx
        nxt, prev, u_rows, const = self.next, self.prev, self.u_rows, self.const
        JT, L, C = lin.J.T, lin.laplacian, lin.C
        np.multiply(JT, self._lam_r, out=nxt[:n2, :m])
        np.multiply(JT, self._lam_v, out=nxt[n2:nx, :m])
        np.multiply(L, self._half_r, out=nxt[:n2, m : m + n2])
        np.multiply(L, self._half_v, out=nxt[n2:nx, m : m + n2])
        nxt[nx:, :m] = lin.Lam
        np.multiply(C[:, :nx], self._con, out=nxt[nx:, m:])
        prev[:n2, :n2] = nxt[:n2, m : m + n2]
        prev[n2:nx, :n2] = nxt[n2:nx, m : m + n2]
        prev[nx:] = nxt[nx:, m:]
        nxt.flat[self._diag_next] += 1.0
        ch, w_sh = self._ch_sh
        prev.flat[self._diag_prev_r] -= ch
        prev.flat[self._diag_prev_v] -= w_sh
        np.multiply(C[:, nx:], -1.0 / self._scale, out=u_rows[nx:])
        accel_bar = L @ x_bar[:n2]
        accel_bar /= self._mass  # L̄ r̄ / m
        beta_r, beta_v = self._beta
        np.multiply(accel_bar, -beta_r, out=const[:n2])
        np.multiply(accel_bar, -beta_v, out=const[n2:nx])
        point = self._point
        point[:nx] = x_bar
        point[nx:] = u_bar
        np.subtract(lin.Lam @ lin.lam, C @ point, out=const[nx:])
        const[nx:] /= self._scale
        return nxt, prev, u_rows, const


def stage_rows(model: InterconnectedLIP, Ts: float, lin: ConstraintLinearization, x_bar: Array,
               u_bar: Array) -> tuple[Array, Array, Array, Array]:  # fmt: skip
    """:meth:`StageRows.fill` of a fresh :class:`StageRows` (new arrays)."""
    return StageRows(model, Ts).fill(lin, x_bar, u_bar)


def predict_sample(model: InterconnectedLIP, Ts: float, x: Array, u: Array) -> tuple[Array, Array]:
    """The banded model's state after one sample of ``Ts`` s from ``x`` (4N,) with the COPs ``u`` (2N,) held,
    linearised at ``(x, u)``, and the sample's midpoint multipliers λ (n_edges,) N/m."""
    x = np.asarray(x, float)
    u = np.asarray(u, float).ravel()
    nxt, prev, u_rows, const = stage_rows(model, Ts, model.linearize_constraints(x, u), x, u)
    sol = np.linalg.solve(nxt, const - prev @ x - u_rows @ u)
    m = model.n_edges
    return sol[m:], sol[:m] * model.mass * model.omega2
