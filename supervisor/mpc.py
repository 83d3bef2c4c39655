# SPDX-License-Identifier: Apache-2.0
"""The event-based supervisory MPC of paper Sec. 3, Eqs. (10)–(12), as a sparse QP for PIQP.

At an event sample k (the start of a domain) the LIP network is linearised once at
``(x[k], u[k−1])`` into ``x⁺ = A x + B u + d`` (Eq. 10) and the QP (12) is solved over
``N_h = n_h n_g`` samples. The COP of agent i at stage j is ``u = c + T w`` with box-bounded
parameters ``w`` (:mod:`coloco.models.cop`), which is exactly the support-polygon constraint
(8): the rectangle in start/stop domains, the stance diagonal's segment in trot domains.
Decision variables per stage j = 0 … N_h − 1, in this order:

- ``w_j`` (2N): COP parameters of every agent;
- ``x_{j+1}`` (4N): the predicted network state.

Constraints: the dynamics ``x_{j+1} − A x_j − B T_j w_j = d + B c_j`` (4N equality rows per
stage), the bounds on ``w`` and the friction condition (11) as the inscribed pyramid
``|r_i − u_i|_{x,y} ≤ μ ℓ / √2`` (2N rows per stage): for the LIP the horizontal ground force
is (m g/ℓ)(r_i − u_i) with vertical m g (FIELD-NOTES), so (11) is linear in (x, w). The paper's
formulation keeps u and convex weights as variables (8N–10N per stage); this one has 6N and
the same feasible set and optimum. Its sparsity pattern never changes, so PIQP is set up once
and updated in place.

Cost (12): ``Σ_{j=1}^{N_h−1} ‖x_j − x_j^des‖²_Q + ‖x_{N_h} − x^des‖²_P + Σ_j ‖u_j‖²_R`` with
scalar-times-identity weights (the j = 0 state term is constant and dropped).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Literal

import numpy as np
import piqp
from numpy.typing import NDArray

from coloco.models.cop import parametrize_support
from coloco.models.gait import TeamGait
from coloco.models.lip import LIPNetwork
from coloco.supervisor.planner_settings import MPCSettings
from coloco.supervisor.sparse_pattern import FixedPattern

Array = NDArray[np.float64]
KKTSolverName = Literal["sparse_multistage", "sparse_ldlt"]


class PlanningError(RuntimeError):
    """The QP was not solved; ``status`` is PIQP's status name. The plan must not be used."""

    def __init__(self, status: str, sample: int):
        super().__init__(f"supervisory MPC at sample {sample}: QP not solved ({status})")
        self.status = status
        self.sample = sample


def block_entries(r0: int, c0: int, nr: int, nc: int) -> tuple[Array, Array]:
    """Rows and columns of a dense nr × nc block with its top-left corner at (r0, c0)."""
    r, c = np.meshgrid(np.arange(nr) + r0, np.arange(nc) + c0, indexing="ij")
    return r.ravel(), c.ravel()


def agent_block_entries(n: int, r0: int, c0: int, entries: list[tuple[int, int]]) -> tuple[Array, Array]:
    """Rows and columns of N per-agent 2 × 2 blocks on a diagonal from (r0, c0), only ``entries`` of each."""
    rows = [r0 + 2 * i + a for i in range(n) for a, _ in entries]
    cols = [c0 + 2 * i + b for i in range(n) for _, b in entries]
    return np.array(rows), np.array(cols)


def stack(blocks: list[tuple[Array, Array]]) -> tuple[Array, Array, Array]:
    """Concatenated (rows, cols) of blocks with zero values, for :meth:`FixedPattern.add_entries`."""
    rows, cols = np.concatenate([b[0] for b in blocks]), np.concatenate([b[1] for b in blocks])
    return rows, cols, np.zeros(len(rows))


@dataclass(frozen=True)
class Plan:
    """Optimal network trajectory from event sample ``sample``.

    Attributes:
        sample: event sample index k (time k T_s).
        sample_time: T_s (s).
        states: predicted states x_{k+j|k}, j = 0 … N_h, shape (N_h + 1, 4N).
        cops: optimal COPs u_{k+j|k}, j = 0 … N_h − 1, shape (N_h, 2N), world frame, m.
        cost: optimal QP objective (without constant terms).
        iterations: PIQP iterations.
        solve_ms: time of the solver call (ms).
        event_ms: time of the whole event step: linearise + build + solve (ms).
    """

    sample: int
    sample_time: float
    states: Array
    cops: Array
    cost: float
    iterations: int
    solve_ms: float
    event_ms: float

    @property
    def horizon(self) -> int:
        return self.cops.shape[0]


class SupervisoryMPC:
    """The event-based MPC over a LIP network model (interconnected or independent)."""

    def __init__(self, model: LIPNetwork, team: TeamGait, settings: MPCSettings | None = None,
                 kkt_solver: KKTSolverName = "sparse_multistage"):  # fmt: skip
        """``kkt_solver``: PIQP's KKT backend (``sparse_multistage`` exploits the stage structure)."""
        settings = settings or MPCSettings()
        self.kkt_solver = kkt_solver
        if model.n_agents != team.n_agents:
            raise ValueError(f"model has {model.n_agents} agents, team has {team.n_agents}")
        self.model = model
        self.team = team
        self.settings = settings
        sched = team.schedule
        self.sample_time = sched.sample_time
        self.horizon = settings.horizon_domains * sched.samples_per_domain
        self._n = n = model.n_agents
        self._nx, self._nw = 4 * n, 2 * n
        self._nl = self._n_multipliers()
        self._ns = self._nw + self._nl + self._nx
        self._friction_bound = settings.friction * model.height / math.sqrt(2.0)
        self._tabulate_team()
        self._build_pattern()
        self._solver: piqp.SparseSolver | None = None
        self._last_axes: bytes | None = None  # the support axes of the last event's stages, as bytes
        self._shapes_changed = True

    @property
    def n_variables(self) -> int:
        """Decision variables of the QP (6 N N_h; the banded form adds n_edges per stage)."""
        return self.horizon * self._ns

    # -- per-domain data, tabulated once ---------------------------------------------------------
    def _tabulate_team(self) -> None:
        sched = self.team.schedule
        m = sched.n_domains
        n = self._n
        self._centers = np.empty((m + 1, n, 2))
        self._axes = np.empty((m + 1, n, 2, 2))
        self._lower = np.empty((m + 1, n, 2))
        self._upper = np.empty((m + 1, n, 2))
        for d in range(1, m + 1):
            for i, agent in enumerate(self.team.agents):
                par = parametrize_support(*agent.support(d))
                self._centers[d, i], self._axes[d, i] = par.center, par.axes
                self._lower[d, i], self._upper[d, i] = par.lower, par.upper
        lines = [a.reference_line() for a in self.team.agents]
        self._ref_p0 = np.array([ln[0] for ln in lines])
        self._ref_p1 = np.array([ln[1] for ln in lines])
        self._ref_t = np.array([[ln[2], ln[3]] for ln in lines])
        self._turning = any(a.turns for a in self.team.agents)

    def reference(self, times: Array) -> tuple[Array, Array]:
        """Desired COM positions and velocities (len(times), N, 2) of every agent (their gaits' references)."""
        if self._turning:
            refs = [a.com_references(times) for a in self.team.agents]
            return np.stack([p for p, _ in refs], axis=1), np.stack([v for _, v in refs], axis=1)
        t = np.asarray(times, float)[:, None]
        t1, t2 = self._ref_t[:, 0], self._ref_t[:, 1]
        span = np.maximum(t2 - t1, 1e-12)
        s = np.clip((t - t1) / span, 0.0, 1.0)  # (len, N)
        moving = ((t > t1) & (t < t2))[..., None]
        delta = self._ref_p1 - self._ref_p0
        return self._ref_p0 + s[..., None] * delta, np.where(moving, delta / span[:, None], 0.0)

    # -- layout -------------------------------------------------------------------------------
    def _w(self, j: int) -> int:
        return j * self._ns

    def _x(self, j: int) -> int:
        """Column of x_j (j ≥ 1)."""
        return (j - 1) * self._ns + self._nw + self._nl

    def _n_multipliers(self) -> int:
        """Multiplier variables per stage between w_j and x_{j+1}: none in this (dense-stage) formulation."""
        return 0

    def _build_pattern(self) -> None:
        n, nx, nw, Nh = self._n, self._nx, self._nw, self.horizon
        nz = Nh * self._ns

        def agent_blocks(r0: int, c0: int, entries: list[tuple[int, int]]) -> tuple[Array, Array]:
            return agent_block_entries(n, r0, c0, entries)

        full_2x2 = [(0, 0), (0, 1), (1, 0), (1, 1)]
        self._build_dynamics()
        ineq = FixedPattern(Nh * nw, nz)
        for j in range(1, Nh):
            ineq.add_entries(j * nw + np.arange(nw), self._x(j) + np.arange(nw), np.ones(nw))
        self._slot_T = ineq.add_entries(*stack([agent_blocks(j * nw, self._w(j), full_2x2) for j in range(Nh)]))
        self._ineq = ineq
        self._G = ineq.freeze()

        s = self.settings
        cost = FixedPattern(nz, nz)
        diag = np.zeros(nz)
        for j in range(Nh):
            w = s.terminal_weight if j == Nh - 1 else s.state_weight
            diag[self._x(j + 1) : self._x(j + 1) + nx] = 2.0 * w
        xcols = np.flatnonzero(diag)
        cost.add_entries(xcols, xcols, diag[xcols])
        upper_2x2 = [(0, 0), (0, 1), (1, 1)]
        self._slot_Pw = cost.add_entries(*stack([agent_blocks(self._w(j), self._w(j), upper_2x2) for j in range(Nh)]))
        self._cost = cost
        self._P = cost.freeze()
        self._x_weights = diag
        self._c = np.zeros(nz)
        self._h_l = np.zeros(Nh * nw)
        self._h_u = np.zeros(Nh * nw)
        self._x_l = np.full(nz, -np.inf)
        self._x_u = np.full(nz, np.inf)
        self._wcols = np.concatenate([np.arange(self._w(j), self._w(j) + nw) for j in range(Nh)])
        self._xcols = np.concatenate([np.arange(self._x(j + 1), self._x(j + 1) + nx) for j in range(Nh)])
        self._tabulate_event_constants()

    def _build_dynamics(self) -> None:
        """The equality rows: the affine dynamics ``x_{j+1} − A x_j − B T_j w_j = d + B c_j`` per stage."""
        nx, nw, Nh = self._nx, self._nw, self.horizon
        eq = FixedPattern(Nh * nx, Nh * self._ns)
        for j in range(Nh):
            eq.add_block(j * nx, self._x(j + 1), np.eye(nx))
        self._slot_A = None
        if Nh > 1:
            self._slot_A = eq.add_entries(*stack([block_entries(j * nx, self._x(j), nx, nx) for j in range(1, Nh)]))
        self._slot_BT = eq.add_entries(*stack([block_entries(j * nx, self._w(j), nx, nw) for j in range(Nh)]))
        self._eq = eq
        self._Aeq = eq.freeze()
        self._beq = np.zeros(Nh * nx)

    def _tabulate_dynamics(self) -> None:
        """The data positions of the refilled dynamics blocks."""
        Nh, nx, nw = self.horizon, self._nx, self._nw
        self._idx_A = self._eq.data_index(self._slot_A).reshape(Nh - 1, nx, nx) if self._slot_A is not None else None
        self._idx_BT = self._eq.data_index(self._slot_BT).reshape(Nh, nx, nw)
        # ... in the layout of the per-agent products B_i T_ji: (Nh, N, 4N, 2)
        self._idx_BT_agent = np.ascontiguousarray(self._idx_BT.reshape(Nh, nx, self._n, 2).transpose(0, 2, 1, 3))

    def _tabulate_event_constants(self) -> None:
        """What an event writes that depends only on the domains and the sample, never on the state:
        the matrices' data positions of each refilled block, and per domain (index 0 unused) the
        bounds, friction offsets and COP cost terms, per sample the state cost's linear term."""
        Nh, nx, nw, n = self.horizon, self._nx, self._nw, self._n
        self._tabulate_dynamics()
        self._idx_T = self._ineq.data_index(self._slot_T).reshape(Nh, n, 2, 2)
        self._idx_Pw = self._cost.data_index(self._slot_Pw).reshape(Nh, n, 3)
        bound, r = self._friction_bound, self.settings.input_weight
        m = self._centers.shape[0]
        flat = self._centers.reshape(m, nw)
        self._h_l_dom, self._h_u_dom = flat - bound, flat + bound
        self._lower_dom, self._upper_dom = self._lower.reshape(m, nw), self._upper.reshape(m, nw)
        axes = self._axes
        self._c_w_dom = (2.0 * r * np.einsum("diab,dia->dib", axes, self._centers)).reshape(m, nw)
        self._Pw_dom = 2.0 * r * np.einsum("diab,diac->dibc", axes, axes).reshape(m, n, 4)[..., [0, 1, 3]]
        sched = self.team.schedule
        samples = np.arange(1, sched.n_samples + Nh + 1)
        pos, vel = self.reference(samples * self.sample_time)
        xdes = np.concatenate([pos.reshape(len(samples), nw), vel.reshape(len(samples), nw)], axis=1)
        self._xdes = xdes  # (samples, 4N): row s − 1 is sample s
        self._neg_x_weights = -self._x_weights[self._xcols].reshape(Nh, nx)
        self._stage = np.arange(Nh)
        #: The domain of every sample of the walk and the horizon beyond it (an event reads a slice).
        self._dom_s = np.minimum(np.arange(sched.n_samples + Nh) // sched.samples_per_domain + 1, sched.n_domains)
        # Per-stage views of the vectors (stage j's variables are one row of ``ns``: w_j, multipliers, x_{j+1}).
        ns, nl = self._ns, self._nl
        self._c_w, self._c_x = self._c.reshape(Nh, ns)[:, :nw], self._c.reshape(Nh, ns)[:, nw + nl :]
        self._x_l_w, self._x_u_w = self._x_l.reshape(Nh, ns)[:, :nw], self._x_u.reshape(Nh, ns)[:, :nw]
        self._h_l_st, self._h_u_st = self._h_l.reshape(Nh, nw), self._h_u.reshape(Nh, nw)

    # -- one event ----------------------------------------------------------------------------
    def solve(self, sample: int, x: Array, u_prev: Array) -> Plan:
        """Plan from event sample ``sample`` with measured state ``x`` (4N,) and last COPs ``u_prev`` (2N,).

        Raises :class:`PlanningError` if PIQP does not return a solution.
        """
        t0 = time.perf_counter()
        x = np.asarray(x, float)
        centers, axes = self._fill(sample, x, self._linearize(x, u_prev))
        t1 = time.perf_counter()
        solver = self._solver
        if solver is None:
            solver = piqp.SparseSolver()
            solver.settings.kkt_solver = getattr(piqp.KKTSolver, self.kkt_solver)
            solver.settings.verbose = False
            # Keep the setup's Ruiz scaling on updates: recomputing it was ≈ 50 µs of a ≈ 0.6 ms N = 2 event;
            # the matrices change little between events (docs/BENCHMARKS.md, issue 13 session 9).
            solver.settings.preconditioner_reuse_on_update = True
            solver.setup(self._P, self._c, self._Aeq, self._beq, self._G, self._h_l, self._h_u, self._x_l, self._x_u)
            self._solver = solver
        else:
            # P and G depend only on the support shapes in the horizon; pass them when they change.
            changed = {"P": self._P, "G": self._G} if self._shapes_changed else {}
            solver.update(
                c=self._c, A=self._Aeq, b=self._beq, h_l=self._h_l, h_u=self._h_u, x_l=self._x_l, x_u=self._x_u,
                **changed,
            )
        status = solver.solve()
        t2 = time.perf_counter()
        if status != piqp.PIQP_SOLVED:
            raise PlanningError(getattr(status, "name", str(status)), sample)
        Nh, n = self.horizon, self._n
        result = solver.result  # (each attribute access of the solver builds a new wrapper: once)
        info = result.info
        z = np.asarray(result.x).reshape(Nh, self._ns)
        states = np.empty((Nh + 1, self._nx))
        states[0] = x
        states[1:] = z[:, self._nw + self._nl :]
        w = z[:, : self._nw].reshape(Nh, n, 2)
        cops = (centers + (axes * w[:, :, None, :]).sum(axis=3)).reshape(Nh, 2 * n)  # c + T w per agent
        t3 = time.perf_counter()
        return Plan(
            sample=sample,
            sample_time=self.sample_time,
            states=states,
            cops=cops,
            cost=float(info.primal_obj),
            iterations=int(info.iter),
            solve_ms=(t2 - t1) * 1e3,
            event_ms=(t3 - t0) * 1e3,
        )

    def _linearize(self, x: Array, u_prev: Array) -> tuple[Array, Array, Array]:
        """The event's prediction model: ``(A, B, d)`` of :meth:`LIPNetwork.linearize` at ``(x, u_prev)``."""
        s = self.settings
        return self.model.linearize(x, u_prev, self.sample_time, s.discretization, s.substeps)

    def _fill(self, sample: int, x0: Array, lin: tuple[Array, ...]) -> tuple[Array, Array]:
        """Write the event's values into the fixed-pattern matrices and vectors (in place; the vectors through
        per-stage views)."""
        Nh, nw = self.horizon, self._nw
        if sample + Nh <= len(self._dom_s):
            doms = self._dom_s[sample : sample + Nh]
        else:
            sched = self.team.schedule
            doms = np.minimum((sample + self._stage) // sched.samples_per_domain + 1, sched.n_domains)
        centers, axes = self._centers[doms], self._axes[doms]  # (Nh, N, 2), (Nh, N, 2, 2)
        self._fill_dynamics(x0, lin, centers, axes)
        key = axes.tobytes()
        self._shapes_changed = key != self._last_axes
        self._last_axes = key
        if self._shapes_changed:
            self._G.data[self._idx_T] = -axes
            self._P.data[self._idx_Pw] = self._Pw_dom[doms]
        h_l, h_u = self._h_l_st, self._h_u_st
        np.take(self._h_l_dom, doms, axis=0, out=h_l)
        np.take(self._h_u_dom, doms, axis=0, out=h_u)
        h_l[0] -= x0[:nw]
        h_u[0] -= x0[:nw]
        self._x_l_w[:] = self._lower_dom[doms]
        self._x_u_w[:] = self._upper_dom[doms]
        # Cost: x terms −2 W x_des; COP terms R‖c + T w‖² = R(wᵀTᵀT w + 2 cᵀT w) + const.
        xdes = self._xdes[sample : sample + Nh]
        if len(xdes) < Nh:  # past the tabulated walk (settle domains): the reference holds its end
            pos, vel = self.reference((sample + 1 + self._stage) * self.sample_time)
            xdes = np.concatenate([pos.reshape(Nh, nw), vel.reshape(Nh, nw)], axis=1)
        np.multiply(self._neg_x_weights, xdes, out=self._c_x)
        self._c_w[:] = self._c_w_dom[doms]
        return centers, axes

    def _fill_dynamics(self, x0: Array, lin: tuple[Array, ...], centers: Array, axes: Array) -> None:
        """Write the dynamics rows' values: ``−A``, ``−B T_j`` and ``d + B c_j`` (+ ``A x_0`` at j = 0)."""
        Nh, nx, nw, n = self.horizon, self._nx, self._nw, self._n
        A, B, d = lin
        eq = self._Aeq.data
        if self._idx_A is not None:
            eq[self._idx_A] = -A
        # −B T per stage and agent: (N, 4N, 2) @ (Nh, N, 2, 2) → (Nh, N, 4N, 2), written in that layout
        eq[self._idx_BT_agent] = np.matmul(np.negative(B).reshape(nx, n, 2).transpose(1, 0, 2), axes)
        beq = self._beq.reshape(Nh, nx)
        np.matmul(centers.reshape(Nh, nw), B.T, out=beq)
        beq += d
        beq[0] += A @ x0
