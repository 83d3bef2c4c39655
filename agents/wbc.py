# SPDX-License-Identifier: Apache-2.0
"""The distributed whole-body controller of paper Sec. 4: the QP (19) for one agent at 1 kHz.

Outputs (paper Eq. 13), world frame, task rows of :mod:`coloco.agents.dynamics`:

- COM position (3, m); torso orientation (3: the rotation vector ``log(R R_dᵀ)`` in the world
  frame, rad — the roll/pitch/yaw error to first order; its rate is the torso's world angular
  velocity ω, exact at zero error); end-effector position (3, m); wrist pitch joint (1, rad);
  the swing feet's sphere centres (3 each, m).

With the dynamics ``D q̈ + H = Y τ + J_cᵀ F`` (Eq. 14) the output and stance-foot accelerations are
affine in ``x = (τ, F)``: ``ÿ = J_y q̈ + J̇_y q̇ − ḧ_d`` and ``p̈ = J_c q̈ + J̇_c q̇`` with
``q̈ = D⁻¹(Y τ + J_cᵀ F − H)``. The QP (19) is

    min ½‖τ‖² + ε/2 ‖F‖² + ω/2 ‖δ‖²
    s.t. ÿ(x) + δ = −K_P y − K_D ẏ      (16)
         p̈(x) = 0                      (18)
         |F_x|, |F_y| ≤ (μ/√2) F_z,  F_min ≤ F_z ≤ F_max   (pyramid inscribed in the cone)
         τ_min ≤ τ ≤ τ_max.

**Elimination** (a design choice the paper leaves open): q̈ is eliminated through D⁻¹ (Pinocchio's
``computeMinverse``, ≈ 4 µs), and so is δ, which is affine in x: ``δ = −(A_y x + b_y)``. The QP
solved is therefore ``min ½ xᵀ(W + ω A_yᵀA_y)x + ω b_yᵀA_y x`` with only the contact rows (18)
as equalities: 16 + 3 n_c variables (28 standing, 22 trotting), 3 n_c equalities, 4 n_c
friction rows and box bounds. It is the same problem with the same minimiser as the paper's
(τ, F, δ) form — δ is recovered exactly afterwards — at about a third of the variables, and it
is dense and small, so PIQP's ``DenseSolver`` is used (one solver per contact count, set up once
and updated in place: the sparsity-pattern trap of ``SparseSolver.update`` cannot occur).
ε (default 1e-9) only makes F unique when ω A_yᵀA_y leaves a force direction unweighted.

**Stance switches**: which feet are contact constraints and which are swing outputs comes from
the reference's ``stance`` (the gait schedule; no contact sensing). Swing-foot forces are not
variables (they are zero). Each distinct stance has its own row selection; switching costs
nothing.

**Failures**: any PIQP status other than solved, or a non-finite solution, triggers an explicit
fallback — the last solved torque is applied again (zero before the first solve) — counted in
:attr:`WholeBodyController.failures` and flagged in the tick's diagnostics.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
import piqp
from numpy.typing import ArrayLike, NDArray

from coloco.agents.controller_settings import WbcGains, WbcSettings
from coloco.agents.dynamics import AgentDynamics
from coloco.agents.references import DomainReference
from coloco.agents.task_rows import N_TASK_ROWS, ROW_COM, ROW_EE, ROW_TORSO, ROW_WRIST, foot_rows
from coloco.models.robot import RobotDescription

Array = NDArray[np.float64]
Gain = tuple[float, float]


@dataclass
class TickDiagnostics:
    """One control tick. Task-row layout (22,) for ``y``/``ydot`` (rows that are not outputs this
    tick — stance feet — are zero, see ``outputs``); SI units, world frame."""

    t: float
    tau: Array  # (16,) N·m, canonical joint order
    forces: Array  # (4, 3) N, world frame, what the ground exerts on each foot (zero in swing)
    y: Array  # (22,) output errors h_0(q) − h_d(t)
    ydot: Array  # (22,)
    outputs: NDArray[np.bool_]  # (22,) which rows are outputs this tick
    delta: Array  # (n_outputs,) the defect δ (output-acceleration units)
    delta_norm: float
    contact_residual: float  # ‖p̈_stance‖ of the applied solution (m/s²)
    status: str  # PIQP status name
    iterations: int
    solve_ms: float  # PIQP setup/update + solve
    model_ms: float  # Pinocchio terms (AgentDynamics.update)
    tick_ms: float  # whole controller tick (Pinocchio + build + solve)
    fallback: bool  # True if tau is the fallback, not this tick's QP solution
    stance: tuple[bool, ...] = field(default=(True, True, True, True))


_STATUS_NAMES: dict[object, str] = {}


def _status_name(status: object) -> str:
    """PIQP status name (cached: the enum's ``name`` lookup is slow on the hot path)."""
    name = _STATUS_NAMES.get(status)
    if name is None:
        name = _STATUS_NAMES[status] = getattr(status, "name", str(status))
    return name


@dataclass(frozen=True)
class QpProblem:
    """A copy of one tick's QP in the eliminated form, for inspection and tests (x = (τ, F)).

    ``δ = −(A_y x + b_y)``; equalities ``A x = b`` (stance-foot accelerations, (18)); friction
    rows ``G x ≤ 0``; bounds ``x_l ≤ x ≤ x_u``; cost ``½ xᵀ P x + cᵀ x``.
    """

    A_y: Array
    b_y: Array
    A: Array
    b: Array
    G: Array
    x_l: Array
    x_u: Array
    P: Array
    c: Array
    weights: Array
    stance: tuple[bool, ...]


try:  # numpy.linalg.lstsq's own kernel (LAPACK gelsd), called without its ~25 µs of Python per call
    from numpy.linalg import _umath_linalg as _lstsq_kernels
except ImportError:  # pragma: no cover - a numpy without the private module: the public call
    _lstsq_kernels = None


def _least_squares(a: Array, b: Array) -> Array:
    """``np.linalg.lstsq(a, b, rcond=None)[0]`` for a real (m, n) ``a`` and (m,) ``b``, bit for bit: the same
    gufunc with the same default rcond (eps · max(m, n)). A non-finite result (e.g. the SVD did not
    converge) is recomputed by the public call, which raises as it always did."""
    if _lstsq_kernels is not None:
        rcond = np.finfo(np.float64).eps * max(a.shape)
        x = _lstsq_kernels.lstsq(a, b[:, None], rcond, signature="ddd->ddid")[0][:, 0]
        if np.isfinite(x).all():
            return x
    return np.linalg.lstsq(a, b, rcond=None)[0]


class EndEffectorLoadEstimator:
    """Proprioceptive estimate of the force (3,) N, world, that a carried object exerts on the end effector.

    The arm joints' rows of the dynamics involve no contact force (the feet's Jacobians have no arm
    columns), so ``(D q̈ + H)_arm − τ_arm = J_ee,armᵀ f``: with q̈ the finite difference of two
    measured velocities, ``D q̈ + H`` by recursive Newton–Euler at the newer state, and τ the torques
    that acted over that interval, f is their least-squares solution (``J_ee`` from the dynamics'
    current update), low-pass filtered with time constant ``filter_time`` (s). The object's mass is
    not needed.
    """

    def __init__(self, dynamics: AgentDynamics, filter_time: float):
        self.dynamics = dynamics
        self.filter_time = filter_time
        desc = dynamics.description
        self.arm = np.array([6 + desc.joint_index(j) for j in ("shoulder_yaw", "shoulder_pitch", "elbow_pitch",
                                                             "wrist_pitch")])  # fmt: skip
        self.force = np.zeros(3)
        self._data = dynamics.model.createData()
        self._v: Array | None = None
        self._t = 0.0

    def update(self, q: Array, v: Array, t: float, tau_applied: Array) -> Array:
        """New estimate from the state at ``t`` (s) and the torques (16,) applied since the last call."""
        dyn = self.dynamics
        if self._v is not None and t > self._t:
            dt = t - self._t
            a = (v - self._v) / dt
            arm = self.arm
            # D(q) q̈ + H(q, q̇) by recursive Newton–Euler at the measured state (O(n), own workspace)
            residual = pin.rnea(dyn.model, self._data, q, v, a)[arm] - tau_applied[arm - 6]
            f = _least_squares(dyn.J[ROW_EE][:, arm].T, residual)
            alpha = min(dt / self.filter_time, 1.0)
            self.force += alpha * (f - self.force)
        self._v = v.copy()
        self._t = t
        return self.force


class _Workspace:
    """Preallocated QP arrays and the PIQP solver for one contact count n_c (n_y = 22 − 3 n_c outputs)."""

    def __init__(self, n_tau: int, n_c: int, settings: WbcSettings, tau_limit: Array):
        self.n = n = n_tau + 3 * n_c
        self.n_tau, self.n_c = n_tau, n_c
        self.n_y = n_y = N_TASK_ROWS - 3 * n_c
        #: [∂p̈/∂τ, ∂p̈/∂F] of every task row (22, n), then the output rows (n_y, n) and their offsets.
        self.A_all = np.zeros((N_TASK_ROWS, n))
        self.A_y = np.zeros((n_y, n))
        self.b_y = np.zeros(n_y)
        self.P = np.zeros((n, n), order="F")
        self.c = np.zeros(n)
        self.A = np.zeros((3 * n_c, n), order="F")
        self.b = np.zeros(3 * n_c)
        mu = settings.friction / math.sqrt(2.0)
        G = np.zeros((4 * n_c, n), order="F")
        for k in range(n_c):
            fx, fy, fz = n_tau + 3 * k, n_tau + 3 * k + 1, n_tau + 3 * k + 2
            for r, (col, sign) in enumerate(((fx, 1.0), (fx, -1.0), (fy, 1.0), (fy, -1.0))):
                G[4 * k + r, col] = sign
                G[4 * k + r, fz] = -mu
        self.G = G
        self.h_u = np.zeros(4 * n_c)
        self.h_l = np.full(4 * n_c, -np.inf)
        self.x_l = np.full(n, -np.inf)
        self.x_u = np.full(n, np.inf)
        self.x_l[:n_tau], self.x_u[:n_tau] = -tau_limit, tau_limit
        self.x_l[n_tau + 2 :: 3] = settings.min_normal_force
        self.x_u[n_tau + 2 :: 3] = settings.max_normal_force
        self.weights = np.r_[np.ones(n_tau), np.full(3 * n_c, settings.force_weight)]
        self.diagonal = np.diag_indices(n)
        self.solver = piqp.DenseSolver()
        self.solver.settings.verbose = False
        self.solver.settings.max_iter = settings.max_iter
        # PIQP's Ruiz preconditioner hurts here: with ω = 1e7 it took 26 (up to 119) iterations and
        # missed the KKT solution by N·m; without it 5–7 iterations land on it (docs/CONTROLLER.md).
        self.solver.settings.preconditioner_iter = 0
        self.ready = False

    def solve(self) -> piqp.Status:
        s = self.solver
        if not self.ready:
            if self.n_c:
                s.setup(self.P, self.c, self.A, self.b, self.G, self.h_l, self.h_u, self.x_l, self.x_u)
            else:
                s.setup(self.P, self.c, None, None, None, None, None, self.x_l, self.x_u)
            self.ready = True
        elif self.n_c:
            s.update(P=self.P, c=self.c, A=self.A, b=self.b)
        else:
            s.update(P=self.P, c=self.c)
        return s.solve()


class _StanceLayout:
    """Row selections for one stance: output rows and contact rows of the task arrays."""

    def __init__(self, stance: tuple[bool, ...]):
        self.stance = stance
        self.feet = [k for k in range(4) if stance[k]]
        swing = [k for k in range(4) if not stance[k]]
        base = [*range(ROW_COM.start, ROW_EE.stop), ROW_WRIST]
        self.output_rows = np.array(base + [r for k in swing for r in range(foot_rows(k).start, foot_rows(k).stop)])
        self.contact_rows = np.array([r for k in self.feet for r in range(foot_rows(k).start, foot_rows(k).stop)],
                                     dtype=np.int64)  # fmt: skip
        self.output_mask = np.zeros(N_TASK_ROWS, dtype=bool)
        self.output_mask[self.output_rows] = True
        self.output_weights = self.output_mask.astype(float)


class WholeBodyController:
    """One agent's QP controller (19): ``step(q, v, t, reference)`` → torques and diagnostics.

    A plain class: no globals, no I/O. ``description`` fixes the model (the controller knows
    neither payloads nor bars). Torques are in canonical joint order (N·m).
    """

    def __init__(self, description: RobotDescription | None = None, gains: WbcGains | None = None,
                 settings: WbcSettings | None = None, dynamics: AgentDynamics | None = None):  # fmt: skip
        self.dynamics = dynamics or AgentDynamics(description)
        self.description = self.dynamics.description
        self.gains = gains or WbcGains()
        self.settings = settings or WbcSettings()
        self.kp, self.kd = self.gains.vectors()
        self.n_tau = self.description.n_actuated
        self.tau_limit = self.description.torque_limits * self.settings.torque_scale
        self._workspaces: dict[int, _Workspace] = {}
        self._layouts: dict[tuple[bool, ...], _StanceLayout] = {}
        self._y = np.zeros(N_TASK_ROWS)
        self._yd = np.zeros(N_TASK_ROWS)
        self._K = np.zeros((N_TASK_ROWS, self.dynamics.nv))
        self._free = np.zeros(N_TASK_ROWS)
        self._rhs = np.zeros(N_TASK_ROWS)
        self.load = (EndEffectorLoadEstimator(self.dynamics, self.settings.load_filter_time)
                     if self.settings.load_filter_time > 0 else None)  # fmt: skip
        self._J_rel = np.zeros((N_TASK_ROWS, self.dynamics.nv))
        self._drift_rel = np.zeros(N_TASK_ROWS)
        desc = self.description
        held = [desc.joint_index(j) for j in ("shoulder_yaw", "shoulder_pitch", "elbow_pitch")]
        self._held_v = np.array([6 + j for j in held])  # velocity indices of the held arm joints
        self._held_nominal = np.asarray(desc.nominal_joint_positions, float)[held]
        self._yaw = 0.0
        self._R_d = np.eye(3)
        self._last: tuple[_Workspace, tuple[bool, ...]] | None = None
        self.last_tau = np.zeros(self.n_tau)
        #: The torques sent at the last ``actuation_delay_ticks + 1`` ticks, oldest first.
        self._sent: deque[Array] = deque([np.zeros(self.n_tau)] * (self.settings.actuation_delay_ticks + 1),
                                         maxlen=self.settings.actuation_delay_ticks + 1)  # fmt: skip
        self.failures = 0
        self.ticks = 0

    def _workspace(self, n_c: int) -> _Workspace:
        ws = self._workspaces.get(n_c)
        if ws is None:
            ws = self._workspaces[n_c] = _Workspace(self.n_tau, n_c, self.settings, self.tau_limit)
        return ws

    def _layout(self, stance: tuple[bool, ...]) -> _StanceLayout:
        lay = self._layouts.get(stance)
        if lay is None:
            lay = self._layouts[stance] = _StanceLayout(stance)
        return lay

    def applied_torque(self) -> Array:
        """The torques (16,) N·m that acted over the interval ending at the newest measured state:
        those sent ``actuation_delay_ticks + 1`` ticks ago."""
        return self._sent[0]

    def step(self, q: ArrayLike, v: ArrayLike, t: float, reference: DomainReference,
             measured: tuple[ArrayLike, ArrayLike, float] | None = None) -> TickDiagnostics:  # fmt: skip
        """Torques for state ``(q (23,), v (22,))`` (Pinocchio convention) at world time ``t`` (s).

        ``measured`` is the measured state ``(q, v, t)`` when ``(q, v, t)`` is a prediction of it (the
        delay compensation of the bus roles); the load estimate is made from measured states only.
        Its Pinocchio terms (bias forces, end-effector Jacobian) are those of ``(q, v)``.
        """
        t_start = time.perf_counter()
        dyn = self.dynamics
        q, v = np.asarray(q, float), np.asarray(v, float)
        dyn.update(q, v)
        load = None
        if self.load is not None:
            if measured is None:
                load = self.load.update(q, v, t, self.applied_torque())
            else:
                q_m, v_m, t_m = measured
                load = self.load.update(np.asarray(q_m, float), np.asarray(v_m, float), t_m, self.applied_torque())
        model_ms = (time.perf_counter() - t_start) * 1e3
        lay = self._layout(reference.stance)
        ws = self._workspace(len(lay.feet))
        hd, hd_dot, hd_ddot = reference.evaluate(t)
        y, yd, rhs = self._y, self._yd, self._rhs
        np.subtract(dyn.position, hd, out=y)
        np.subtract(dyn.velocity, hd_dot, out=yd)
        if load is not None and self.settings.load_com_shift:
            y[0:2] += self.com_shift()
        J, drift = dyn.J, dyn.drift  # relative EE rows: p_ee − p_com, tracked against the (shifted) COM
        if self.settings.ee_relative_to_com:
            J, drift = self._J_rel, self._drift_rel
            J[:] = dyn.J
            drift[:] = dyn.drift
            J[ROW_EE] -= dyn.J[ROW_COM]
            drift[ROW_EE] -= dyn.drift[ROW_COM]
            y[ROW_EE] -= y[ROW_COM]
            yd[ROW_EE] -= yd[ROW_COM]
        if self.settings.arm_hold:  # the end-effector rows become the held arm joints' angles
            if J is dyn.J:
                J, drift = self._J_rel, self._drift_rel
                J[:] = dyn.J
                drift[:] = dyn.drift
            J[ROW_EE] = 0.0
            J[ROW_EE.start + np.arange(3), self._held_v] = 1.0
            drift[ROW_EE] = 0.0
            y[ROW_EE] = q[self._held_v + 1] - self._held_nominal
            yd[ROW_EE] = v[self._held_v]
        y[ROW_TORSO] = pin.log3(dyn.torso_rotation @ self._yaw_rotation(reference.yaw).T)
        # K = J D⁻¹; free-motion accelerations J D⁻¹(−H) + J̇ q̇ − ḧ_d, plus the PD terms (22,).
        K = self._K
        np.matmul(J, dyn.Minv, out=K)
        if load is not None and self.settings.load_in_qp:
            # the estimated weight of the carried object: D q̈ + H = Y τ + J_cᵀ F + J_eeᵀ (0, 0, f_z)
            np.matmul(K, dyn.h - dyn.J[ROW_EE.start + 2] * load[2], out=self._free)
        else:
            np.matmul(K, dyn.h, out=self._free)
        np.subtract(drift, self._free, out=self._free)
        np.subtract(self._free, hd_ddot, out=rhs)
        if self.settings.ee_relative_to_com:
            rhs[ROW_EE] += hd_ddot[ROW_COM]  # the relative reference (constant offset) does not accelerate
        if self.settings.arm_hold:
            rhs[ROW_EE] = self._free[ROW_EE]  # held joints: a constant reference
        rhs += self.kp * y
        rhs += self.kd * yd
        n_tau, out, con = self.n_tau, lay.output_rows, lay.contact_rows
        A_all = ws.A_all
        A_all[:, :n_tau] = K[:, 6:]
        if ws.n_c:
            np.matmul(K, J[con].T, out=A_all[:, n_tau:])
        np.take(A_all, out, axis=0, out=ws.A_y)
        np.take(rhs, out, out=ws.b_y)
        omega = self.settings.defect_weight
        np.matmul(ws.A_y.T, ws.A_y, out=ws.P)
        ws.P *= omega
        ws.P[ws.diagonal] += ws.weights
        np.matmul(ws.A_y.T, ws.b_y, out=ws.c)
        ws.c *= omega
        if ws.n_c:
            np.take(A_all, con, axis=0, out=ws.A)
            np.take(self._free, con, out=ws.b)
            np.negative(ws.b, out=ws.b)
        self._last = (ws, lay.stance)
        t_solve = time.perf_counter()
        status = ws.solve()
        solve_ms = (time.perf_counter() - t_solve) * 1e3
        self.ticks += 1
        result = ws.solver.result
        x = result.x
        solved = status == piqp.PIQP_SOLVED and bool(np.isfinite(x).all())
        forces = np.zeros((4, 3))
        if solved:
            tau = np.minimum(np.maximum(x[:n_tau], -self.tau_limit), self.tau_limit)
            forces[lay.feet] = x[n_tau:].reshape(-1, 3)
            delta = ws.A_y @ x
            delta += ws.b_y
            np.negative(delta, out=delta)
            if ws.n_c:
                r = ws.A @ x - ws.b
                residual = math.sqrt(float(r @ r))
            else:
                residual = 0.0
            self.last_tau = tau
        else:
            self.failures += 1
            tau = self.last_tau.copy()
            delta = np.full(ws.n_y, np.nan)
            residual = float("nan")
        self._sent.append(tau.copy())
        mask = lay.output_weights
        return TickDiagnostics(
            t=t, tau=tau, forces=forces, y=y * mask, ydot=yd * mask, outputs=lay.output_mask, delta=delta,
            delta_norm=math.sqrt(float(delta @ delta)), contact_residual=residual, status=_status_name(status),
            iterations=int(result.info.iter), solve_ms=solve_ms, model_ms=model_ms,
            tick_ms=(time.perf_counter() - t_start) * 1e3, fallback=not solved, stance=reference.stance,
        )  # fmt: skip

    def com_shift(self) -> Array:
        """x-y shift (2,) m from the model COM to the COM of robot + estimated load (zero without an estimate).

        The load's vertical part is treated as a point mass at the end effector; at the current state.
        """
        if self.load is None or not self.settings.load_com_shift:
            return np.zeros(2)
        dyn = self.dynamics
        w = max(-self.load.force[2], 0.0)  # N, downward
        mg = dyn.mass * dyn.gravity
        return w * (dyn.position[ROW_EE][:2] - dyn.com[:2]) / (mg + w)

    def last_problem(self) -> QpProblem:
        """The QP of the last :meth:`step` (copies)."""
        if self._last is None:
            raise RuntimeError("no QP has been built yet")
        ws, stance = self._last
        return QpProblem(ws.A_y.copy(), ws.b_y.copy(), ws.A.copy(), ws.b.copy(), ws.G.copy(), ws.x_l.copy(),
                         ws.x_u.copy(), ws.P.copy(), ws.c.copy(), ws.weights.copy(), stance)  # fmt: skip

    def _yaw_rotation(self, yaw: float) -> Array:
        """R_d = Rz(yaw) (cached for the last heading)."""
        if yaw != self._yaw:
            c, s = math.cos(yaw), math.sin(yaw)
            self._R_d = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            self._yaw = yaw
        return self._R_d
