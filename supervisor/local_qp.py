# SPDX-License-Identifier: Apache-2.0
"""One agent's event-based MPC over its own LIP: the node QP of the distributed planners.

Agent i's model is its own LIP with the interaction force of its bars as an input,
``r̈_i = (g/ℓ)(r_i − u_i) + a_i``, ``a_i = f_i / m`` (m/s², world frame), discretised exactly with
the COP and the force held over each sample (zero-order hold: the model is linear, so this is
its exact flow). The force per sample is ``a_i = â_j + N_j τ_j``: a known part ``â_j`` (2,) and,
optionally, ``n_force`` decision variables ``τ_j`` (m/s², one per incident bar) along given
directions ``N_j`` (2, n_force). Decision variables per stage j = 0 … N_h − 1, in this order:
``w_j`` (2, the COP parameters of :mod:`coloco.models.cop`), ``τ_j`` (n_force), ``x_{j+1}`` (4).

Constraints as in :class:`~coloco.supervisor.mpc.SupervisoryMPC` for one agent: the dynamics,
the support polygon (box on w) and the friction pyramid ``|r − u|_{x,y} ≤ μℓ/√2``.
Cost: the MPC's ``Σ_j ‖x_{j+1} − x^des‖²_W + R‖u_j‖²`` (W = Q I, P I at the last stage) plus
caller-given terms on the predicted positions, ``½ r_tᵀ H_t r_t + g_tᵀ r_t`` (t = 1 … N_h, H_t
(2, 2) symmetric, passed as its upper triangle), and on the forces, ``½ ρ_τ ‖τ_j‖² + h_jᵀ τ_j``:
the agreement term of the one-step-delay planner and the augmented-Lagrangian terms of ADMM both
take this form. The sparsity pattern never changes (H_t and N_j are full 2 × 2 and 2 × n_force
blocks), so PIQP is set up once and updated in place, an event writing its values straight into
the CSC data; the QP's size, (6 + n_force) N_h variables, does not grow with the team.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import piqp
from numpy.typing import NDArray

from coloco.models.cop import parametrize_support
from coloco.models.gait import AgentGait
from coloco.models.lip import PAPER_LIP, expm_taylor
from coloco.supervisor.mpc import PlanningError
from coloco.supervisor.planner_settings import MPCSettings
from coloco.supervisor.sparse_pattern import FixedPattern

Array = NDArray[np.float64]


@dataclass(frozen=True)
class LocalPlan:
    """One agent's optimal trajectory from event sample ``sample``.

    Attributes:
        sample: event sample index k.
        states: own predicted states (r, ṙ) x_{k+j|k}, j = 0 … N_h, shape (N_h + 1, 4), m and m/s.
        cops: own optimal COPs, shape (N_h, 2), world frame, m.
        forces: the force decision variables τ (N_h, n_force), m/s² (empty columns when n_force = 0).
        iterations: PIQP iterations.
        solve_ms: time of the solver call (ms).
    """

    sample: int
    states: Array
    cops: Array
    forces: Array
    iterations: int
    solve_ms: float


def _blocks(count: int, nr: int, nc: int, corner) -> tuple[Array, Array, Array]:
    """Rows, columns and zero values of ``count`` dense nr × nc blocks at ``corner(j) = (row0, col0)``."""
    rows, cols = [], []
    for j in range(count):
        r0, c0 = corner(j)
        r, c = np.meshgrid(np.arange(nr) + r0, np.arange(nc) + c0, indexing="ij")
        rows.append(r.ravel())
        cols.append(c.ravel())
    return np.concatenate(rows), np.concatenate(cols), np.zeros(count * nr * nc)


class LocalLIPQP:
    """The node QP of one agent (fixed pattern, PIQP updated in place)."""

    def __init__(self, gait: AgentGait, settings: MPCSettings | None = None, n_force: int = 0,
                 mass: float = PAPER_LIP.mass, height: float = PAPER_LIP.height, g: float = PAPER_LIP.g):  # fmt: skip
        self.settings = settings = settings or MPCSettings()
        self.gait = gait
        sched = gait.schedule
        self.sample_time = Ts = sched.sample_time
        self.samples_per_domain = sched.samples_per_domain
        self.horizon = Nh = settings.horizon_domains * sched.samples_per_domain
        self.n_force = nf = int(n_force)
        self.mass, self.height = float(mass), float(height)
        self.omega2 = w2 = g / height
        self._ns = ns = 2 + nf + 4
        self._friction_bound = settings.friction * height / math.sqrt(2.0)
        # Exact discretisation of ṙ = v, v̇ = ω² r − ω² u + a with u and a held over T_s.
        M = np.zeros((8, 8))
        M[0:2, 2:4] = np.eye(2)
        M[2:4, 0:2] = w2 * np.eye(2)
        M[2:4, 4:6] = -w2 * np.eye(2)
        M[2:4, 6:8] = np.eye(2)
        E = expm_taylor(M * Ts)
        self.A, self.Bu, self.Ba = E[:4, :4].copy(), E[:4, 4:6].copy(), E[:4, 6:8].copy()
        # Per-domain support parametrisation, tabulated once.
        m = sched.n_domains
        self._centers = np.empty((m + 1, 2))
        self._axes = np.empty((m + 1, 2, 2))
        self._lower = np.empty((m + 1, 2))
        self._upper = np.empty((m + 1, 2))
        for d in range(1, m + 1):
            par = parametrize_support(*gait.support(d))
            self._centers[d], self._axes[d] = par.center, par.axes
            self._lower[d], self._upper[d] = par.lower, par.upper
        self._tabulate(sched.n_domains * sched.samples_per_domain + Nh + 1)
        # -- the fixed pattern --
        nz = Nh * ns
        self._wc = np.array([j * ns + c for j in range(Nh) for c in range(2)])
        self._tc = np.array([j * ns + 2 + c for j in range(Nh) for c in range(nf)], dtype=np.int64)
        self._xc = np.array([j * ns + 2 + nf + c for j in range(Nh) for c in range(4)])
        eq = FixedPattern(Nh * 4, nz)
        for j in range(Nh):
            eq.add_block(4 * j, j * ns + 2 + nf, np.eye(4))
            if j > 0:
                eq.add_block(4 * j, (j - 1) * ns + 2 + nf, -self.A)
        self._slot_BT = eq.add_entries(*_blocks(Nh, 4, 2, lambda j: (4 * j, j * ns)))
        self._slot_BN = eq.add_entries(*_blocks(Nh, 4, nf, lambda j: (4 * j, j * ns + 2))) if nf else None
        self._eq, self._Aeq = eq, eq.freeze()
        ineq = FixedPattern(Nh * 2, nz)
        for j in range(1, Nh):
            ineq.add_block(2 * j, (j - 1) * ns + 2 + nf, np.eye(2))
        self._slot_T = ineq.add_entries(*_blocks(Nh, 2, 2, lambda j: (2 * j, j * ns)))
        self._ineq, self._G = ineq, ineq.freeze()
        cost = FixedPattern(nz, nz)
        up = (np.array([0, 0, 1]), np.array([0, 1, 1]))
        w0c = np.arange(Nh)[:, None] * ns
        self._slot_Pw = cost.add_entries((w0c + up[0]).ravel(), (w0c + up[1]).ravel(), np.zeros(3 * Nh))
        x0c = np.arange(Nh) * ns + 2 + nf
        self._slot_Pr = cost.add_entries((x0c[:, None] + up[0]).ravel(), (x0c[:, None] + up[1]).ravel(),
                                         np.zeros(3 * Nh))  # fmt: skip
        wx = np.array([settings.terminal_weight if j == Nh - 1 else settings.state_weight for j in range(Nh)])
        self._wx = wx
        cost.add_entries(np.repeat(x0c, 2) + np.tile([2, 3], Nh), np.repeat(x0c, 2) + np.tile([2, 3], Nh),
                         np.repeat(2.0 * wx, 2))  # fmt: skip
        self._slot_Pt = cost.add_entries(self._tc, self._tc, np.ones(len(self._tc))) if nf else None
        self._cost, self._P = cost, cost.freeze()
        # Where each refilled block's values sit in the CSC data (an event writes them there directly).
        self._idx_BT = eq.data_index(self._slot_BT).reshape(Nh, 4, 2)
        self._idx_BN = eq.data_index(self._slot_BN).reshape(Nh, 4, nf) if nf else None
        self._idx_T = ineq.data_index(self._slot_T).reshape(Nh, 2, 2)
        self._idx_Pw = cost.data_index(self._slot_Pw).reshape(Nh, 3)
        self._idx_Pr = cost.data_index(self._slot_Pr).reshape(Nh, 3)
        self._idx_Pt = cost.data_index(self._slot_Pt) if nf else None
        #: The position block's constant part 2W I as upper triangles [xx, xy, yy] per stage.
        self._Pr0 = np.stack([2.0 * wx, np.zeros(Nh), 2.0 * wx], axis=1)
        self._zero_H = np.zeros((Nh, 3))
        # The vectors, and per-stage views of them (stage j's variables are one row of ``ns``).
        self._beq = np.zeros(Nh * 4)
        self._c = np.zeros(nz)
        self._h_l = np.zeros(Nh * 2)
        self._h_u = np.zeros(Nh * 2)
        self._beq_st = self._beq.reshape(Nh, 4)
        self._c_st = self._c.reshape(Nh, ns)
        self._h_l_st, self._h_u_st = self._h_l.reshape(Nh, 2), self._h_u.reshape(Nh, 2)
        self._no_forces = np.empty((Nh, 0))  # LocalPlan.forces without force variables (read-only, shared)
        self._no_forces.flags.writeable = False
        self._tabulate_vectors()
        self._solver: piqp.SparseSolver | None = None
        self._last_doms: bytes | None = None
        self._last_dirs: Array | None = None
        self._last_rho: float | None = None
        self._last_H: bytes | None = None  # the last position Hessian's bytes
        self._sample: int | None = None

    @property
    def n_variables(self) -> int:
        return self.horizon * self._ns

    def reference(self, times: Array) -> tuple[Array, Array]:
        """Own desired COM positions and velocities (len(times), 2): the gait's (``AgentGait.com_references``)."""
        return self.gait.com_references(times)

    def domains(self, sample: int) -> Array:
        """The domain (1-based) of each stage j = 0 … N_h − 1 from event sample ``sample``."""
        sched = self.gait.schedule
        return np.minimum(np.arange(sample, sample + self.horizon) // sched.samples_per_domain + 1, sched.n_domains)

    def _tabulate(self, n_samples: int) -> None:
        """Per-sample tables of everything the fill takes from the walk (support, bounds, reference, the
        support-dependent matrix blocks), for samples 0 … n_samples − 1: an event at sample k reads the
        rows k … k + N_h − 1, so planning every sample costs slices, not a rebuild."""
        sched, R = self.gait.schedule, self.settings.input_weight
        doms = np.minimum(np.arange(n_samples) // sched.samples_per_domain + 1, sched.n_domains)
        self._dom_s = doms
        self._centers_s, self._axes_s = centers, axes = self._centers[doms], self._axes[doms]
        self._lower_s, self._upper_s = self._lower[doms], self._upper[doms]
        self._beqc_s = centers @ self.Bu.T
        self._BT_s = -np.einsum("rb,jbc->jrc", self.Bu, axes)
        self._negT_s = -axes
        bound = self._friction_bound
        self._hl_s, self._hu_s = centers - bound, centers + bound
        self._TtT_s = (np.einsum("jab,jac->jbc", axes, axes) * (2.0 * R)).reshape(n_samples, 4)[:, [0, 1, 3]]
        self._cw_s = (2.0 * R * np.einsum("jab,ja->jb", axes, centers)).reshape(n_samples, 2)
        pos, vel = self.reference(np.arange(n_samples + 1) * self.sample_time)
        self._ref_s = np.concatenate([pos, vel], axis=1)  # at the start of each sample, (n_samples + 1, 4)

    def _tabulate_vectors(self) -> None:
        """Per event sample k (0 … len(tables) − N_h − 1) the whole vectors that depend on k only: the variable
        bounds (the support box on w, free elsewhere) and the linear cost without the caller's terms
        (2R Tᵀc on w, −2 W x_des on the states; zero on the forces), (samples, n_variables) each: an event
        passes its rows to PIQP as they are, or copies one and adds the caller's terms."""
        Nh, ns, nf = self.horizon, self._ns, self.n_force
        k = len(self._dom_s) - Nh  # event samples 0 … k − 1 (their stages and the reference after them)

        def windows(per_sample: Array) -> Array:  # (k, Nh, …): row s holds samples s … s + N_h − 1
            return np.lib.stride_tricks.sliding_window_view(per_sample, Nh, axis=0)[:k].transpose(0, -1, 1)

        x_l, x_u = np.full((k, Nh, ns), -np.inf), np.full((k, Nh, ns), np.inf)
        x_l[:, :, :2], x_u[:, :, :2] = windows(self._lower_s), windows(self._upper_s)
        c = np.zeros((k, Nh, ns))
        c[:, :, :2] = windows(self._cw_s)
        c[:, :, 2 + nf :] = -2.0 * self._wx[:, None] * windows(self._ref_s[1:])
        self._xl_s, self._xu_s, self._c_s = (v.reshape(k, Nh * ns) for v in (x_l, x_u, c))
        for table in (self._xl_s, self._xu_s, self._c_s):
            table.flags.writeable = False

    def _per_sample(self, sample: int) -> None:
        """Everything of the fill that depends on the event sample only (reused by repeated solves, ADMM)."""
        Nh = self.horizon
        if sample + Nh + 1 > len(self._dom_s):
            self._tabulate(sample + Nh + 1)
            self._tabulate_vectors()
        self._sample = sample
        rows = slice(sample, sample + Nh)
        self._rows = rows
        self._doms_key = self._dom_s[rows].tobytes()
        self._centers_h, self._axes_h = self._centers_s[rows], self._axes_s[rows]
        self._beq_c = self._beqc_s[rows]
        self._x_l, self._x_u = self._xl_s[sample], self._xu_s[sample]
        self._c0 = self._c_s[sample]
        # Friction rows r_j − c_j − T_j w_j ∈ [−b, b]; only row 0 (r_0 = x0 known) changes with the state.
        self._h_l_st[:] = self._hl_s[rows]
        self._h_u_st[:] = self._hu_s[rows]

    def solve(self, sample: int, x0: Array, known_acc: Array | None = None, force_dirs: Array | None = None,
              pos_hess: Array | None = None, pos_lin: Array | None = None, force_weight: float = 0.0,
              force_lin: Array | None = None) -> LocalPlan:  # fmt: skip
        """Plan from own state ``x0`` (4,) at event sample ``sample``.

        ``known_acc`` (N_h, 2) m/s²: the known interaction acceleration per stage; ``force_dirs`` (N_h, 2,
        n_force): directions of the force variables; ``pos_hess`` (N_h, 3), the upper triangles
        ``[H_xx, H_xy, H_yy]`` of the symmetric H_t, and ``pos_lin`` (N_h, 2): the extra position cost on
        r_1 … r_{N_h}; ``force_weight`` ρ_τ and ``force_lin`` (N_h, n_force): the force cost. The fill writes
        only what changed since the last call into the fixed-pattern data, and P, A, G reach PIQP only when
        they changed. Raises :class:`PlanningError` if PIQP does not solve the QP.
        """
        Nh, nf = self.horizon, self.n_force
        x0 = np.asarray(x0, float)
        if sample != self._sample:
            self._per_sample(sample)
        rows, centers, axes = self._rows, self._centers_h, self._axes_h
        A_data, G_data, P_data = self._Aeq.data, self._G.data, self._P.data
        shapes_changed = self._doms_key != self._last_doms
        P_changed = eq_changed = shapes_changed
        if shapes_changed:
            A_data[self._idx_BT] = self._BT_s[rows]
            G_data[self._idx_T] = self._negT_s[rows]
            P_data[self._idx_Pw] = self._TtT_s[rows]
            self._last_doms = self._doms_key
        if nf:
            dirs = np.asarray(force_dirs, float).reshape(Nh, 2, nf)
            if self._last_dirs is None or not np.array_equal(dirs, self._last_dirs):
                A_data[self._idx_BN] = -np.einsum("rb,jbc->jrc", self.Ba, dirs)
                self._last_dirs = dirs.copy()
                eq_changed = True
            if force_weight != self._last_rho:
                P_data[self._idx_Pt] = max(force_weight, 1e-9)
                self._last_rho = force_weight
                P_changed = True
        # Position block of the cost: 2W I plus the caller's H_t (rewritten only when it changes).
        H = self._zero_H if pos_hess is None else np.asarray(pos_hess, float).reshape(Nh, 3)
        H_key = H.tobytes()
        if H_key != self._last_H:
            P_data[self._idx_Pr] = H + self._Pr0
            self._last_H = H_key
            P_changed = True
        # Equality right-hand side: B_u c_j + B_a â_j (+ A x0 at j = 0).
        beq = self._beq_st
        if known_acc is None:
            beq[:] = self._beq_c
        else:
            np.add(self._beq_c, np.asarray(known_acc, float).reshape(Nh, 2) @ self.Ba.T, out=beq)
        beq[0] += self.A @ x0
        # Friction row 0: (c_0 − r_0) ∓ b.
        shift0 = centers[0] - x0[:2]
        bound = self._friction_bound
        self._h_l_st[0] = shift0 - bound
        self._h_u_st[0] = shift0 + bound
        # Linear cost: −2 W x_des on the states and 2R Tᵀc on w (the sample's table row), the caller's terms.
        c = self._c_st
        np.copyto(self._c, self._c0)
        if pos_lin is not None:
            c[:, 2 + nf : 4 + nf] += np.asarray(pos_lin, float).reshape(Nh, 2)
        if nf and force_lin is not None:
            c[:, 2 : 2 + nf] = np.asarray(force_lin, float).reshape(Nh, nf)
        t1 = time.perf_counter()
        solver = self._solver
        if solver is None:
            solver = piqp.SparseSolver()
            solver.settings.verbose = False
            # Keep the setup's Ruiz scaling on every update: recomputing it is most of an update's cost
            # (≈ 15 of 20 µs with P); each solve stays within PIQP's tolerance (1e-8; whole walks moved
            # ≤ 2e-9 m, docs/BENCHMARKS.md "Distributed planners").
            solver.settings.preconditioner_reuse_on_update = True
            solver.setup(self._P, self._c, self._Aeq, self._beq, self._G, self._h_l, self._h_u, self._x_l, self._x_u)
            self._solver = solver
        else:
            changed: dict = {}
            if P_changed:
                changed["P"] = self._P
            if shapes_changed:
                changed["G"] = self._G
            if eq_changed:
                changed["A"] = self._Aeq
            solver.update(c=self._c, b=self._beq, h_l=self._h_l, h_u=self._h_u, x_l=self._x_l, x_u=self._x_u,
                          **changed)  # fmt: skip
        status = solver.solve()
        t2 = time.perf_counter()
        if status != piqp.PIQP_SOLVED:
            raise PlanningError(getattr(status, "name", str(status)), sample)
        result = solver.result  # (each attribute access of the solver builds a new wrapper: once)
        z = np.asarray(result.x).reshape(Nh, self._ns)
        states = np.empty((Nh + 1, 4))
        states[0] = x0
        states[1:] = z[:, 2 + nf :]
        cops = centers + (axes * z[:, None, :2]).sum(axis=2)  # c_j + T_j w_j
        forces = z[:, 2 : 2 + nf].copy() if nf else self._no_forces
        return LocalPlan(sample, states, cops, forces, int(result.info.iter), (t2 - t1) * 1e3)
