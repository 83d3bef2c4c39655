# SPDX-License-Identifier: Apache-2.0
"""Distributed planning with a one-step communication delay (``deployment: distributed``).

Every agent solves, at every event (every sample by default in the reduced-order world, once per domain in
the full-order one: ``mpc.distributed_event_samples``), its own QP (:class:`~coloco.supervisor.local_qp.LocalLIPQP`:
its LIP, its support polygons and friction, the MPC's horizon and weights) and then sends its predicted
trajectory to its neighbours on the team graph; it plans with the trajectories its neighbours sent at
the previous event (Jacobi iteration across events, one event of delay). Two things couple the agents:

- **Interaction forces** (known input of the local QP). For each incident bar k = (a, b),
  ``e_k = r_a − r_b``, and each stage j, the multipliers solve Eq. (5), ``Λ λ = b``, with ``b_k`` from the
  agent's own and the neighbour's predicted positions, velocities and COPs. By default
  (``force_estimate="propagation"``, :func:`bar_messages`) every message carries, per bar and stage, the
  sender's side of ``Λ λ = b`` eliminated onto that bar (Gaussian belief propagation; exact on a tree once
  the messages have crossed it); ``"jacobi"`` takes one Jacobi step per event instead,
  ``λ_k = (b_k − e_kᵀ(F_a^other − F_b^other)) / (2‖e_k‖²)``, with ``F_v^other`` the sum of the forces that
  agent v's other bars exert on v (the agent's own estimates for itself, the neighbour's from its
  message). The force on the agent is ``±e_k λ_k`` (+ at a).
- **Agreement on the shared bars** (cost of the local QP). With p_t the neighbour's predicted position
  and n̂_t the unit vector from it to the agent's own predicted position (both from the previous event)
  and L_k the bar's length: ``ρ Σ_{t=1}^{N_h} (n̂_tᵀ(r_t − p_t) − L_k)²``, the linearised deviation of the
  agent's new positions from keeping the bar's length against the neighbour's prediction.

Predictions older than the current event are shifted to it; stages they do not cover are extrapolated
at constant velocity (COP held at its last offset from the COM, forces held). An agent not heard from is
taken at rest at its start. Nothing here knows about a bus: :class:`DelayedTeam` holds the N agents and
moves their :class:`PlanMessage` between them (with an optional per-link delay in events), so that the
bus wiring only has to carry those messages over the links.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import msgpack
import numpy as np
from numpy.typing import NDArray

from coloco.models.gait import AgentGait, TeamGait
from coloco.models.lip import PAPER_LIP, InterconnectedLIP
from coloco.supervisor.local_qp import LocalLIPQP, LocalPlan
from coloco.supervisor.mpc import Plan, PlanningError
from coloco.supervisor.planner_settings import (
    AGREEMENT_WEIGHT,
    EVENT_SAMPLES,
    FORCE_ESTIMATE,
    FORCE_ESTIMATES,
    ForceEstimate,
    MPCSettings,
)

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Bar:
    """One bar at an agent: edge index, the neighbour (0-based), the agent's sign in e_k, length (m)."""

    edge: int
    neighbour: int
    sign: int
    length: float


@dataclass(frozen=True)
class PlanMessage:
    """What agent ``sender`` sends each neighbour after its event at ``sample``.

    Attributes:
        sender: 0-based agent index.
        sample: event sample k of the prediction.
        states: predicted own states x_{k+j|k}, j = 0 … N_h, (N_h + 1, 4): r (m), ṙ (m/s), world frame.
        cops: own planned COPs, (N_h, 2) m.
        bar_forces: per incident edge index, the force (N_h, 2) N that bar exerts on the sender per stage.
        bar_beliefs: per incident edge index, the sender's side of that bar's multiplier per stage, (N_h, 2)
            rows ``[P, h]`` (m², N·m): the Gaussian message of :func:`bar_messages` (empty with the Jacobi
            estimate).
    """

    sender: int
    sample: int
    states: Array
    cops: Array
    bar_forces: Mapping[int, Array]
    bar_beliefs: Mapping[int, Array] = field(default_factory=dict)

    def to_body(self) -> dict:
        """Plain body (nested lists of floats, as coloco's bus messages encode arrays)."""
        return {
            "sender": self.sender,
            "sample": self.sample,
            "states": np.asarray(self.states, float).tolist(),
            "cops": np.asarray(self.cops, float).tolist(),
            "bar_forces": {str(k): np.asarray(v, float).tolist() for k, v in self.bar_forces.items()},
            "bar_beliefs": {str(k): np.asarray(v, float).tolist() for k, v in self.bar_beliefs.items()},
        }

    def encoded_bytes(self) -> int:
        """Size of the msgpack encoding of :meth:`to_body` (bytes; without the bus envelope)."""
        return len(msgpack.packb(self.to_body(), use_bin_type=True))


@lru_cache(maxsize=256)
def _shift_plan(h0: int, d: int, horizon: int, Ts: float) -> tuple[Array, int, Array, int]:
    """How :func:`shifted` maps a prediction of ``h0`` stages made ``d`` samples ago onto ``horizon`` stages:
    the state rows to take (``min(d + i, h0)``), the first extrapolated row, the extrapolation times (s,
    column) of the rows from there on, and the number of COP rows the prediction covers (read-only)."""
    rows = np.minimum(d + np.arange(horizon + 1), h0)
    n_in = max(min(h0 - d + 1, horizon + 1), 0)  # rows the prediction covers (its stages d … h0)
    times = ((np.arange(horizon + 1 - n_in) + (d + n_in - h0)) * Ts)[:, None]
    c_in = max(min(h0 - d, horizon), 0)
    for arr in (rows, times):
        arr.flags.writeable = False
    return rows, n_in, times, c_in


def shifted(states: Array, cops: Array, k0: int, k: int, Ts: float, horizon: int,
            out: tuple[Array, Array] | None = None) -> tuple[Array, Array]:  # fmt: skip
    """A prediction made at sample k0 (states (H0 + 1, 4), COPs (H0, 2)) seen from sample k ≥ k0 over
    ``horizon`` stages: states (horizon + 1, 4) and COPs (horizon, 2), written into ``out`` if given;
    stages past its end are extrapolated at constant velocity, the COP keeping its last offset from the COM."""
    h0 = len(cops)
    rows, n_in, times, c_in = _shift_plan(h0, k - k0, horizon, Ts)
    if out is None:
        st, u = states[rows], np.empty((horizon, 2))
    else:
        st, u = out
        np.take(states, rows, axis=0, out=st)
    if n_in <= horizon:  # beyond its end: constant velocity from its last state
        st[n_in:, :2] += times * states[h0, 2:]
    d = k - k0
    u[:c_in] = cops[d : d + c_in]
    if c_in < horizon:  # the COP keeps its last offset from the COM
        u[c_in:] = st[c_in:horizon, :2] + (cops[h0 - 1] - states[h0 - 1, :2])
    return st, u


@lru_cache(maxsize=256)
def _row_index(n_rows: int, d: int, horizon: int) -> Array:
    idx = np.minimum(d + np.arange(horizon), n_rows - 1)
    idx.flags.writeable = False
    return idx


def shifted_rows(rows: Array, k0: int, k: int, horizon: int) -> Array:
    """Per-stage rows (H0, …) made at sample k0 seen from sample k over ``horizon`` stages (last one held)."""
    return rows[_row_index(len(rows), k - k0, horizon)]


#: Index pairs of a symmetric 2 × 2 matrix's upper triangle [xx, xy, yy].
_UPPER_I, _UPPER_J = np.array([0, 0, 1]), np.array([0, 1, 1])


def _over_bars(per_bar: Array) -> Array:
    """Sum over the leading (bar) axis; a single bar's row as it is (the same values, one call less)."""
    return per_bar[0] if len(per_bar) == 1 else per_bar.sum(axis=0)


class DelayedAgentPlanner:
    """Agent ``agent``'s planner of the one-step-delay protocol (no I/O: messages in, a message out)."""

    def __init__(self, agent: int, gait: AgentGait, bars: tuple[Bar, ...], neighbour_starts: Mapping[int, Array],
                 settings: MPCSettings | None = None, mass: float = PAPER_LIP.mass,
                 height: float = PAPER_LIP.height, g: float = PAPER_LIP.g,
                 agreement_weight: float = AGREEMENT_WEIGHT, bar_forces_in_plan: bool = True,
                 force_estimate: ForceEstimate = FORCE_ESTIMATE):  # fmt: skip
        if agreement_weight < 0:
            raise ValueError(f"agreement_weight must be ≥ 0, got {agreement_weight}")
        if force_estimate not in FORCE_ESTIMATES:
            raise ValueError(f"force_estimate must be one of {FORCE_ESTIMATES}, got {force_estimate!r}")
        self.agent = agent
        #: Plan with the estimated bar forces as a known input (the rigid bars of the reduced-order world); if
        #: False they are still estimated and sent, but the agent plans its own LIP with the agreement term only
        #: (full order, whose compliant arms let the bars carry a few newtons: docs/SUPERVISOR.md).
        self.bar_forces_in_plan = bool(bar_forces_in_plan)
        self.bars = bars
        self.qp = LocalLIPQP(gait, settings, 0, mass, height, g)
        self.horizon = self.qp.horizon
        self.sample_time = self.qp.sample_time
        self.mass, self.mg_l = mass, mass * g / height
        self.agreement_weight = float(agreement_weight)
        self._start = np.asarray(gait.start, float)
        self._neighbour_starts = {j: np.asarray(p, float) for j, p in neighbour_starts.items()}
        self._signs = np.array([bar.sign for bar in bars], float).reshape(-1, 1, 1)
        self._lengths = np.array([bar.length for bar in bars], float).reshape(-1, 1)
        #: How the bar forces are estimated (:data:`~coloco.supervisor.planner_settings.FORCE_ESTIMATE`).
        self.force_estimate = force_estimate
        self.heard: dict[int, PlanMessage] = {}
        self.last_plan: LocalPlan | None = None
        self._bar_forces: dict[int, Array] = {}
        self._forces_sample = 0
        # Per-event buffers: the own (row 0) and the neighbours' (rows 1 …, one per bar) shifted predictions,
        # the predictions they are shifted from, and the neighbours' other bars' forces, per bar.
        self._all_x = np.empty((len(bars) + 1, self.horizon + 1, 4))
        self._all_u = np.empty((len(bars) + 1, self.horizon, 2))
        self._nb_x, self._nb_u = self._all_x[1:], self._all_u[1:]
        self._src_x = np.empty((len(bars) + 1, self.horizon + 1, 4))
        self._src_u = np.empty((len(bars) + 1, self.horizon, 2))
        self._f_nb = np.empty((len(bars), self.horizon, 2))
        self._in_beliefs = np.empty((len(bars), self.horizon, 2))  # the far ends' messages [P, h] per bar
        self._zero_forces = np.zeros((len(bars), self.horizon, 2))
        self._held_rows, self._held_made = self._zero_forces, None  # own forces of the last event, stacked
        #: Timing of the last event (wall ms): the whole local event, and PIQP's update and solve.
        self.event_ms = 0.0
        self.solve_ms = 0.0

    def receive(self, message: PlanMessage) -> None:
        """Keep a neighbour's message if it is newer than the one held."""
        held = self.heard.get(message.sender)
        if held is None or message.sample > held.sample:
            self.heard[message.sender] = message

    def plan(self, sample: int, x_own: Array) -> tuple[LocalPlan, PlanMessage]:
        """Solve the local QP at event sample ``sample`` from the agent's own state ``x_own`` (4,).

        Raises :class:`PlanningError` if the QP fails (nothing is sent then: the neighbours keep the last
        message, and the agent keeps executing its previous plan).
        """
        t0 = time.perf_counter()  # (no CPU clock here: process_time costs 4–60 µs a call on a loaded VM)
        bars = self.bars
        x_own = np.asarray(x_own, float)
        acc = H = gl = None
        forces: dict[int, Array] = {}
        jacobi = self.force_estimate == "jacobi"
        together = bool(bars) and not jacobi and self._shift_together(sample)
        if together:  # the own and the neighbours' predictions shifted in one go
            own_x, own_u = self._all_x[0], self._all_u[0]
            own_x[0] = x_own
        else:
            own_x, own_u = self._own_nominal(sample, x_own)
        if bars:  # every incident bar at once: arrays (bars, stages, …)
            nb_x, nb_u, f_nb = self._nb_x, self._nb_u, self._f_nb
            nb_forces = False  # whether any neighbour reported forces of its other bars (read by Jacobi only)
            if not together:
                for j, bar in enumerate(bars):
                    nb_forces |= self._neighbour_nominal_into(j, bar, sample, jacobi)
            sign = self._signs
            sd = sign * (own_x[None, :-1] - nb_x[:, :-1])
            e = sd[:, :, :2]  # e_k = r_a − r_b per bar and stage (and its rate in sd[:, :, 2:])
            du = sign * (own_u[None] - nb_u)
            ee, edd = (sd * sd).reshape(len(bars), self.horizon, 2, 2).sum(axis=3).transpose(2, 0, 1)  # ‖e‖², ‖ė‖²
            b = self.mg_l * ((e * du).sum(axis=2) - ee) - self.mass * edd
            if jacobi:
                f_own = self._other_own_forces(sample)  # the forces of the agent's other bars, per bar
                if nb_forces or f_own is not self._zero_forces:
                    df = sign * (f_own - f_nb)  # F_a^other − F_b^other
                    b = b - (e * df).sum(axis=2)
                lam = b / (2.0 * ee)
                beliefs: dict[int, Array] = {}
            else:
                p_in, h_in = self._incoming_beliefs(sample, ee, b)
                lam, p_out, h_out = bar_messages(ee, b, sd[:, :, :2] * sign if len(bars) > 1 else None, p_in, h_in)
                out = np.empty((len(bars), self.horizon, 2))  # rows [P, h] (fresh: the messages keep them)
                out[:, :, 0], out[:, :, 1] = p_out, h_out
                beliefs = {bar.edge: out[j] for j, bar in enumerate(bars)}
            bar_forces = sign * e * lam[:, :, None]
            forces = {bar.edge: bar_forces[j] for j, bar in enumerate(bars)}
            self._held_rows, self._held_made = bar_forces, forces
            acc = _over_bars(bar_forces) / self.mass if self.bar_forces_in_plan else None
            # Agreement: ρ Σ_t (n̂ᵀ(r_t − p_t) − L)², t = 1 … N_h; H_t as upper triangles [xx, xy, yy].
            rho = self.agreement_weight
            if rho > 0:
                p = nb_x[:, 1:, :2]
                d = own_x[None, 1:, :2] - p
                n_hat = d / np.sqrt((d * d).sum(axis=2, keepdims=True))
                H = (2.0 * rho) * _over_bars(n_hat[:, :, _UPPER_I] * n_hat[:, :, _UPPER_J])
                gl = -2.0 * rho * _over_bars(((n_hat * p).sum(axis=2) + self._lengths)[:, :, None] * n_hat)
        else:
            beliefs = {}
        plan = self.qp.solve(sample, x_own, known_acc=acc, pos_hess=H, pos_lin=gl)
        self.last_plan = plan
        self._bar_forces, self._forces_sample = forces, sample
        message = PlanMessage(self.agent, sample, plan.states, plan.cops, forces, beliefs)
        self.solve_ms = plan.solve_ms
        self.event_ms = (time.perf_counter() - t0) * 1e3
        return plan, message

    # -- nominal trajectories ---------------------------------------------------------------------
    def _shift_together(self, sample: int) -> bool:
        """The common case in one shift: the agent's last plan and a message from every neighbour, all made at
        one sample over one horizon, shifted to ``sample`` together (the same rows and sums as :func:`shifted`
        per prediction) into ``_all_x`` / ``_all_u`` (row 0 the own, 1 … the bars' neighbours: ``_nb_x`` and
        ``_nb_u`` are views of them); False (nothing written) otherwise."""
        own = self.last_plan
        if own is None:
            return False
        msgs = [self.heard.get(bar.neighbour) for bar in self.bars]
        k0, h0 = own.sample, len(own.cops)
        for m in msgs:
            if m is None or m.sample != k0 or len(m.cops) != h0 or len(m.states) != h0 + 1:
                return False
        src_x, src_u = self._src_x, self._src_u
        if h0 != src_u.shape[1]:
            self._src_x = src_x = np.empty((len(msgs) + 1, h0 + 1, 4))
            self._src_u = src_u = np.empty((len(msgs) + 1, h0, 2))
        np.concatenate([own.states, *(m.states for m in msgs)], out=src_x.reshape(-1, 4))
        np.concatenate([own.cops, *(m.cops for m in msgs)], out=src_u.reshape(-1, 2))
        rows, n_in, times, c_in = _shift_plan(h0, sample - k0, self.horizon, self.sample_time)
        st, u, d = self._all_x, self._all_u, sample - k0
        np.take(src_x, rows, axis=1, out=st)
        if n_in <= self.horizon:  # beyond its end: constant velocity from its last state
            st[:, n_in:, :2] += times * src_x[:, h0, None, 2:]
        u[:, :c_in] = src_u[:, d : d + c_in]
        if c_in < self.horizon:  # the COP keeps its last offset from the COM
            u[:, c_in:] = st[:, c_in : self.horizon, :2] + (src_u[:, h0 - 1] - src_x[:, h0 - 1, :2])[:, None]
        return True

    def _own_nominal(self, sample: int, x_own: Array) -> tuple[Array, Array]:
        Nh, Ts = self.horizon, self.sample_time
        p = self.last_plan
        if p is None:
            states = np.tile(np.concatenate([x_own[:2], np.zeros(2)]), (Nh + 1, 1))
            return states, np.tile(x_own[:2], (Nh, 1))
        states, cops = shifted(p.states, p.cops, p.sample, sample, Ts, Nh)
        states[0] = x_own
        return states, cops

    def _neighbour_nominal_into(self, j: int, bar: Bar, sample: int, other_forces: bool = True) -> bool:
        """Bar j's neighbour's shifted prediction and (if ``other_forces``: the Jacobi estimate reads it) the sum
        of its other bars' forces on it, written into row j of the event buffers (``_nb_x``, ``_nb_u``,
        ``_f_nb``); False if that sum is zero by construction (no message, or a neighbour without other bars) or
        not wanted."""
        msg = self.heard.get(bar.neighbour)
        if msg is None:
            start = self._neighbour_starts[bar.neighbour]
            self._nb_x[j, :, :2], self._nb_x[j, :, 2:] = start, 0.0
            self._nb_u[j] = start
            self._f_nb[j] = 0.0
            return False
        shifted(msg.states, msg.cops, msg.sample, sample, self.sample_time, self.horizon,
                out=(self._nb_x[j], self._nb_u[j]))  # fmt: skip
        if not other_forces:
            return False
        others = [np.asarray(f, float) for k, f in msg.bar_forces.items() if k != bar.edge]
        if not others:
            self._f_nb[j] = 0.0
            return False
        total = others[0] if len(others) == 1 else np.sum(others, axis=0)
        self._f_nb[j] = shifted_rows(total, msg.sample, sample, self.horizon)
        return True

    def _incoming_beliefs(self, sample: int, ee: Array, b: Array) -> tuple[Array, Array]:
        """Per bar (bars, N_h): the far end's message ``[P, h]`` on the bar's multiplier, shifted to ``sample``;
        the bar's far half ``(‖e‖², b/2)`` from a neighbour not heard from or sending none."""
        got = self._in_beliefs
        for j, bar in enumerate(self.bars):
            msg = self.heard.get(bar.neighbour)
            rows = None if msg is None else msg.bar_beliefs.get(bar.edge)
            if rows is None:
                got[j, :, 0], got[j, :, 1] = ee[j], 0.5 * b[j]
            else:
                np.take(np.asarray(rows, float), _row_index(len(rows), sample - msg.sample, self.horizon), axis=0,
                        out=got[j])  # fmt: skip
        return got[:, :, 0], got[:, :, 1]

    def _other_own_forces(self, sample: int) -> Array:
        """Per bar, the sum of the agent's other bars' forces on it (bars, N_h, 2): its own estimates of its
        last event, shifted to ``sample`` (zero before the first, and with a single bar)."""
        held = self._bar_forces
        if not held or len(self.bars) == 1:
            return self._zero_forces
        if held is not self._held_made:  # (the stack of the dict this planner made, else restacked)
            self._held_rows = np.stack([held[bar.edge] for bar in self.bars])
            self._held_made = held
        rows = self._held_rows[:, _row_index(self.horizon, sample - self._forces_sample, self.horizon)]
        return rows.sum(axis=0) - rows


def bar_messages(ee: Array, b: Array, ev: Array | None, p_in: Array, h_in: Array) -> tuple[Array, Array, Array]:
    """One agent's step of Gaussian belief propagation on ``Λ λ = b`` (Eq. 5) over its incident bars, per stage.

    ``λ = Λ⁻¹ b`` minimises ``½ λᵀΛλ − bᵀλ``; the agent holds the part of that quadratic on its own bars: their
    off-diagonal terms ``Λ_il = e_iᵀe_l`` (``ev``: the bars' vectors from the neighbour to the agent; two bars meet
    only at an agent) and half of each bar's own term, ``‖e_l‖² λ_l² − (b_l/2) λ_l`` from its own view (the far
    end holds the other half from its view). A far end's message ``(P, h)`` is that neighbour's half of the bar
    plus everything beyond it (its other bars and their subtrees), eliminated onto the bar's multiplier: a
    quadratic ``½ P λ_l² − h λ_l``. The belief — the agent's potential plus every incoming message — gives λ; the
    message to bar l's far end is the agent's potential plus every other incoming message, with the agent's
    other bars eliminated (Schur complement). On a tree of agents this is exact once the messages have crossed
    the tree (junction-tree propagation: cliques = agents, separators = bars), on a cycle it is loopy Gaussian
    belief propagation (Λ = J Jᵀ is walk-summable on the shipped cycles, where it converges: tests); Jacobi's
    step uses the neighbours' last λ instead and needs ≈ 1/(1 − cos(π/(m + 1))) steps on a path of m bars.

    Args:
        ee: ‖e‖² (bars, N_h) m²; b: b of Eq. (5) (bars, N_h) N·m; ev: (bars, N_h, 2) m (None with one bar);
        p_in, h_in: the far ends' messages (bars, N_h), m² and N·m.

    Returns:
        λ (bars, N_h) N/m, and the messages to the far ends ``P`` (m²), ``h`` (N·m), each (bars, N_h).
    """
    half = 0.5 * b
    if ev is None:  # one bar: Λ = 2‖e‖²
        return (half + h_in) / (ee + p_in), ee.copy(), half
    d = len(ee)
    info = half + h_in  # (bars, N_h)
    diag = ee + p_in
    if d == 2:  # each bar's row against the other's (the reversed rows): the 2 × 2 solve and Schur complements
        c = (ev[0] * ev[1]).sum(axis=1)
        cc = c * c
        det = diag[0] * diag[1] - cc
        diag_o, info_o = diag[::-1], info[::-1]
        lam = (diag_o * info - c * info_o) / det
        return lam, ee - cc / diag_o, half - c * info_o / diag_o
    K = np.einsum("itc,jtc->tij", ev, ev)  # (N_h, bars, bars) e_iᵀ e_j
    idx = np.arange(d)
    K[:, idx, idx] = diag.T
    lam = np.linalg.solve(K, info.T[:, :, None])[:, :, 0].T
    p_out, h_out = np.empty_like(ee), np.empty_like(ee)
    for bar in range(d):
        o = np.delete(idx, bar)
        k_ob = K[:, o, bar]  # (N_h, d − 1)
        x = np.linalg.solve(K[:, o][:, :, o], np.stack([k_ob, info[o].T], axis=2))
        p_out[bar] = ee[bar] - np.einsum("ti,ti->t", k_ob, x[:, :, 0])
        h_out[bar] = half[bar] - np.einsum("ti,ti->t", k_ob, x[:, :, 1])
    return lam, p_out, h_out


def team_bars(model: InterconnectedLIP, starts: Array) -> list[tuple[Bar, ...]]:
    """Every agent's bars on the model's graph, with the bars' lengths at the start positions."""
    R = np.asarray(starts, float).reshape(model.n_agents, 2)
    lengths = np.linalg.norm(model.edges(R), axis=1)
    return [tuple(Bar(k, j, s, float(lengths[k])) for k, j, s in model.incident_edges(i))
            for i in range(model.n_agents)]  # fmt: skip


class DelayedTeam:
    """N one-step-delay planners and the neighbour links between them, in one process (bus-free driver).

    :meth:`solve` has the :class:`~coloco.supervisor.mpc.SupervisoryMPC` call shape; each agent plans from its
    own rows of ``x`` only, and the returned team plan holds each agent's own COPs and prediction. A message
    sent at event e over the link i → j is delivered before event ``e + 1 + delay(i, j)`` (``delays``: one
    number of events for every link, or per directed link (i, j), 0-based). ``event_samples``: samples
    between events (a closed loop calls :meth:`solve` every ``event_samples`` samples); ``bar_forces_in_plan``
    and ``force_estimate``: each agent's :attr:`DelayedAgentPlanner.bar_forces_in_plan` and ``force_estimate``.
    """

    def __init__(self, model: InterconnectedLIP, team: TeamGait, settings: MPCSettings | None = None,
                 agreement_weight: float = AGREEMENT_WEIGHT,
                 delays: int | Mapping[tuple[int, int], int] = 0, event_samples: int = EVENT_SAMPLES,
                 bar_forces_in_plan: bool = True, force_estimate: ForceEstimate = FORCE_ESTIMATE):  # fmt: skip
        if model.n_agents != team.n_agents:
            raise ValueError(f"model has {model.n_agents} agents, team has {team.n_agents}")
        if event_samples < 1:
            raise ValueError(f"event_samples must be ≥ 1, got {event_samples}")
        self.event_samples = int(event_samples)
        self.model, self.team = model, team
        n = model.n_agents
        starts = team.starts()
        self.bars = team_bars(model, starts)
        self.agents = [
            DelayedAgentPlanner(i, team.agents[i], self.bars[i], {b.neighbour: starts[b.neighbour] for b in bars},
                                settings, model.mass, model.height, model.g, agreement_weight, bar_forces_in_plan,
                                force_estimate)
            for i, bars in enumerate(self.bars)
        ]  # fmt: skip
        self.sample_time = self.agents[0].sample_time
        self.horizon = self.agents[0].horizon
        self._delays = delays
        self._mail: list[list[tuple[int, PlanMessage]]] = [[] for _ in range(n)]
        self._event = 0
        #: Messages of the last event as (sender, receiver, message).
        self.sent: list[tuple[int, int, PlanMessage]] = []
        #: Per-agent local event and PIQP solve times (wall ms) of the last event.
        self.agent_event_ms = np.zeros(n)
        self.agent_solve_ms = np.zeros(n)
        #: Failed local QPs as (sample, agent, PIQP status).
        self.failures: list[tuple[int, int, str]] = []

    def delay(self, sender: int, receiver: int) -> int:
        d = self._delays
        return int(d) if isinstance(d, (int, np.integer)) else int(d.get((sender, receiver), 0))

    def solve(self, sample: int, x: Array, u_prev: Array | None = None) -> Plan:
        """One event: deliver due messages, let every agent plan, post their messages. ``u_prev`` is unused
        (each agent's own previous plan is its nominal). An agent whose QP fails sends nothing and keeps
        executing its previous plan (at rest under its COM if it has none); the failure is recorded in
        :attr:`failures`."""
        n = self.model.n_agents
        x = np.asarray(x, float)
        for i, agent in enumerate(self.agents):
            due = [m for at, m in self._mail[i] if at <= self._event]
            self._mail[i] = [(at, m) for at, m in self._mail[i] if at > self._event]
            for m in due:
                agent.receive(m)
        self.sent = []
        own = np.concatenate([x[: 2 * n].reshape(n, 2), x[2 * n :].reshape(n, 2)], axis=1)  # (N, 4) [r, ṙ]
        for i, agent in enumerate(self.agents):
            try:
                _, msg = agent.plan(sample, own[i])
            except PlanningError as exc:
                self.failures.append((sample, i, exc.status))
                continue
            self.agent_event_ms[i], self.agent_solve_ms[i] = agent.event_ms, agent.solve_ms
            for bar in agent.bars:
                j = bar.neighbour
                self._mail[j].append((self._event + 1 + self.delay(i, j), msg))
                self.sent.append((i, j, msg))
        self._event += 1
        return team_plan(sample, self.sample_time, self.horizon, [a.last_plan for a in self.agents], own,
                         self.agent_solve_ms, self.agent_event_ms)  # fmt: skip


def team_plan(sample: int, Ts: float, Nh: int, plans: list[LocalPlan | None], own: Array | list[Array],
              solve_ms: Array, event_ms: Array) -> Plan:  # fmt: skip
    """The agents' own plans, shifted to ``sample``, as one team :class:`Plan` (network layout); an agent
    without a plan stands under its COM. Times: the slowest agent's (the agents plan in parallel)."""
    n = len(plans)
    states = np.empty((Nh + 1, 4 * n))
    cops = np.empty((Nh, 2 * n))
    for i, p in enumerate(plans):
        if p is None:
            st = np.tile(np.concatenate([own[i][:2], np.zeros(2)]), (Nh + 1, 1))
            u = np.tile(own[i][:2], (Nh, 1))
        elif p.sample == sample and len(p.cops) == Nh:  # planned at this sample: nothing to shift
            st, u = p.states, p.cops
        else:
            st, u = shifted(p.states, p.cops, p.sample, sample, Ts, Nh)
        states[:, 2 * i : 2 * i + 2], states[:, 2 * n + 2 * i : 2 * n + 2 * i + 2] = st[:, :2], st[:, 2:]
        cops[:, 2 * i : 2 * i + 2] = u
    iterations = max((p.iterations for p in plans if p is not None), default=0)
    return Plan(sample, Ts, states, cops, float("nan"), iterations, float(np.max(solve_ms)), float(np.max(event_ms)))


def predict_own(planner: DelayedAgentPlanner, x: Array, t0: float, t1: float, dt: float) -> Array:
    """Agent state (4,) [r, ṙ] at time ``t1`` (s) from ``x`` at ``t0`` (s) under its last local plan's COPs
    and the bar forces of its last event (:func:`predict_lip`)."""
    plan = planner.last_plan
    if plan is None:
        return predict_lip(x, t0, t1, dt, planner.mg_l / planner.mass, planner.sample_time, None)
    h = len(plan.cops)
    acc = np.zeros((h, 2))
    for rows in planner._bar_forces.values():
        acc += shifted_rows(rows, planner._forces_sample, plan.sample, h) / planner.mass
    return predict_lip(x, t0, t1, dt, planner.mg_l / planner.mass, planner.sample_time, (plan.sample, plan.cops, acc))


def predict_lip(x: Array, t0: float, t1: float, dt: float, w2: float, Ts: float,
                plan: tuple[int, Array, Array] | None) -> Array:  # fmt: skip
    """One LIP's state (4,) [r, ṙ] at ``t1`` (s) from ``x`` at ``t0`` (s), RK4 at ``dt`` (s), of
    ``r̈ = ω² (r − u) + a``: ``w2`` = ω² = g/ℓ (1/s²); ``plan = (k0, cops (H, 2) m, a (H, 2) m/s²)`` per
    sample from sample k0 (the last row held past the end); without a plan, u = r(t0) and a = 0."""
    x = np.asarray(x, float).copy()
    hold = x[:2].copy()
    for s in range(max(round((t1 - t0) / dt), 0)):
        if plan is None:
            u, a = hold, np.zeros(2)
        else:
            k0, cops, acc = plan
            j = min(max(int(np.floor((t0 + s * dt) / Ts + 1e-9)) - k0, 0), len(cops) - 1)
            u, a = cops[j], acc[j]
        c = a - w2 * u
        k1 = _lip_rhs(x, w2, c)
        k2 = _lip_rhs(x + 0.5 * dt * k1, w2, c)
        k3 = _lip_rhs(x + 0.5 * dt * k2, w2, c)
        k4 = _lip_rhs(x + dt * k3, w2, c)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def _lip_rhs(z: Array, w2: float, c: Array) -> Array:
    """[ṙ, ω² r + c] of one LIP (c = a − ω² u, m/s²)."""
    return np.concatenate([z[2:], w2 * z[:2] + c])
