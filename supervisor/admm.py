# SPDX-License-Identifier: Apache-2.0
"""Node–edge consensus ADMM planning (``deployment: admm``).

The team's QP is split into node-local and edge-local problems. The bar force is a decision variable:
bar k = (a, b) pushes agent a with ``m τ_k n̂_k`` and agent b with ``−m τ_k n̂_k`` (``τ_k`` in m/s², n̂_k the
unit vector of ``e_k = r_a − r_b`` at the event's nominal; ``τ_k = λ_k ‖e_k‖ / m``). Per stage:

- **node i** (agent i, :class:`~coloco.supervisor.local_qp.LocalLIPQP` with one force variable per incident
  bar): its MPC cost, dynamics ``r̈_i = (g/ℓ)(r_i − u_i) + Σ_k s_ik n̂_k τ_k^{(i)}``, support and friction,
  plus for every incident bar ``(ρ_r/2)‖r_i − (z_k,i − y_k,i)‖² + (ρ_τ/2)(τ_k^{(i)} − (ζ_k − η_k,i))²``;
- **edge k** (bar k, hosted by its first agent a): consensus copies ``z_k,a``, ``z_k,b`` of both ends'
  positions and ``ζ_k`` of the force, constrained to keep the bar, linearised: ``n̂_kᵀ(z_k,a − z_k,b) = L_k``.
  Its update is a closed-form projection: with ``q_v = r_v + y_k,v`` and ``δ = n̂ᵀ(q_a − q_b) − L_k``,
  ``z_k,a = q_a − (δ/2) n̂``, ``z_k,b = q_b + (δ/2) n̂``, ``ζ_k = ½ Σ_v (τ_k^{(v)} + η_k,v)``;
- **duals** (scaled, at the edge): ``y_k,v += r_v − z_k,v``, ``η_k,v += τ_k^{(v)} − ζ_k``.

K iterations run per event (every ``ADMMSettings.event_samples`` samples, by default every sample;
warm-started from the previous event's edge state, shifted to the event's sample, its duals scaled by
``ADMMSettings.dual_carry``);
each agent applies the COPs of its last node solve. Messages are neighbour-only: per iteration the edge
host sends each end an :class:`EdgeTarget` (``z − y``, ``ζ − η``, n̂), each end answers with a
:class:`NodeIterate` (its predicted positions and force). The host's own end needs no link. The
primal residuals ``‖r − z‖`` (m) and ``|τ − ζ|`` (m/s²) and the dual residuals ``ρ_r‖Δz‖``, ``ρ_τ‖Δζ‖`` of every
iteration are reported per event (:class:`ADMMReport`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import msgpack
import numpy as np
from numpy.typing import NDArray

from coloco.models.gait import TeamGait
from coloco.models.lip import InterconnectedLIP
from coloco.supervisor.distributed import Bar, team_bars, team_plan
from coloco.supervisor.local_qp import LocalLIPQP, LocalPlan
from coloco.supervisor.mpc import Plan, PlanningError
from coloco.supervisor.planner_settings import ADMMSettings, MPCSettings

Array = NDArray[np.float64]


def _body(obj) -> dict:
    out = {}
    for k, v in obj.__dict__.items():
        out[k] = np.asarray(v, float).tolist() if isinstance(v, np.ndarray) else v
    return out


@dataclass(frozen=True)
class EdgeTarget:
    """Edge host → end ``receiver`` of bar ``edge``, iteration ``iteration`` of the event at ``sample``:
    the consensus targets ``positions = z − y`` (N_h, 2) m for r_1 … r_{N_h}, ``force = ζ − η`` (N_h,) m/s²
    and the bar's unit directions ``directions`` (N_h, 2) over the stages (sign: from the edge's a to b)."""

    edge: int
    receiver: int
    sample: int
    iteration: int
    positions: Array
    force: Array
    directions: Array

    def encoded_bytes(self) -> int:
        return len(msgpack.packb(_body(self), use_bin_type=True))


@dataclass(frozen=True)
class NodeIterate:
    """End ``sender`` → host of bar ``edge``: its predicted positions r_1 … r_{N_h} (N_h, 2) m and its
    copy of the bar force τ (N_h,) m/s² after iteration ``iteration``."""

    edge: int
    sender: int
    sample: int
    iteration: int
    positions: Array
    force: Array

    def encoded_bytes(self) -> int:
        return len(msgpack.packb(_body(self), use_bin_type=True))


@dataclass
class ADMMReport:
    """Residuals of every iteration of one event (index = iteration)."""

    sample: int
    primal_m: list[float] = field(default_factory=list)
    primal_force: list[float] = field(default_factory=list)
    dual_m: list[float] = field(default_factory=list)
    dual_force: list[float] = field(default_factory=list)
    #: Edge updates skipped for want of a current iterate from one end (lost message or failed node QP).
    skipped_updates: int = 0


class EdgeConsensus:
    """Bar ``edge`` between agents a (its host) and b: consensus copies, duals and the closed-form update.

    Both ends' copies are held as one array, end a in row 0 and end b in row 1: ``z`` and ``y`` (2, N_h, 2) m,
    ``eta`` (2, N_h) m/s²; ``zeta`` (N_h,) m/s² is shared."""

    def __init__(self, edge: int, a: int, b: int, start_a: Array, start_b: Array, length: float, horizon: int,
                 settings: ADMMSettings):  # fmt: skip
        self.edge, self.a, self.b, self.length = edge, a, b, float(length)
        self.settings = settings
        Nh = horizon
        self._row = {a: 0, b: 1}
        self.z = np.stack([np.tile(np.asarray(start_a, float), (Nh, 1)), np.tile(np.asarray(start_b, float), (Nh, 1))])
        self.zeta = np.zeros(Nh)
        self.y = np.zeros((2, Nh, 2))
        self.eta = np.zeros((2, Nh))
        self.sample = 0
        self.directions = self._directions()

    def _directions(self) -> Array:
        d = self.z[0] - self.z[1]
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def start_event(self, sample: int) -> None:
        """Shift the consensus state to the event at ``sample`` (stages past the old horizon: positions
        extrapolated linearly, forces and duals held), scale the duals by ``dual_carry`` (at a new event only) and
        fix the event's directions n̂."""
        o = sample - self.sample
        if o:
            Nh = len(self.zeta)
            idx = o + np.arange(Nh)
            last = np.minimum(idx, Nh - 1)
            beyond = np.maximum(idx - (Nh - 1), 0)[:, None]
            z = self.z
            step = z[:, -1] - z[:, -2] if Nh > 1 else np.zeros((2, 2))
            self.z = z[:, last] + beyond * step[:, None, :]
            self.y = self.y[:, last]
            self.eta = self.eta[:, last]
            self.zeta = self.zeta[last]
            self.sample = sample
            carry = self.settings.dual_carry
            if carry != 1.0:
                self.y = self.y * carry
                self.eta = self.eta * carry
        self.directions = self._directions()

    def target(self, receiver: int, iteration: int) -> EdgeTarget:
        v = self._row[receiver]
        return EdgeTarget(self.edge, receiver, self.sample, iteration, self.z[v] - self.y[v],
                          self.zeta - self.eta[v], self.directions)  # fmt: skip

    def update(self, iterates: dict[int, NodeIterate]) -> tuple[float, float, float, float]:
        """z-, ζ- and dual update from both ends' iterates; returns the squared primal (m², (m/s²)²) and
        dual (squared, scaled by ρ) residual contributions."""
        s, n_hat = self.settings, self.directions
        r = np.stack([np.asarray(iterates[self.a].positions, float), np.asarray(iterates[self.b].positions, float)])
        tau = np.stack([np.asarray(iterates[self.a].force, float), np.asarray(iterates[self.b].force, float)])
        q = r + self.y
        delta = np.einsum("ti,ti->t", n_hat, q[0] - q[1]) - self.length
        half = 0.5 * delta[:, None] * n_hat
        z_old, zeta_old = self.z, self.zeta
        self.z = z = np.stack([q[0] - half, q[1] + half])
        te = tau + self.eta
        self.zeta = zeta = 0.5 * (te[0] + te[1])
        res = r - z
        self.y = self.y + res
        res_f = tau - zeta
        self.eta = self.eta + res_f
        p_m, p_f = (res * res).sum(axis=(1, 2)), (res_f * res_f).sum(axis=1)
        d_m = ((z - z_old) ** 2).sum(axis=(1, 2))
        primal_m = float(p_m[0]) + float(p_m[1])
        primal_f = float(p_f[0]) + float(p_f[1])
        dual_m = float(d_m[0]) * s.rho_position**2 + float(d_m[1]) * s.rho_position**2
        dual_f = 2.0 * float(np.sum((zeta - zeta_old) ** 2)) * s.rho_force**2
        return primal_m, primal_f, dual_m, dual_f


class ADMMNode:
    """Agent ``agent``'s node: its local QP with one force variable per incident bar, or (a QP without force
    variables, the full-order default: docs/SUPERVISOR.md "Full order") its LIP planned without bar forces, the
    consensus on the bars' positions only (its iterates' forces are zero)."""

    def __init__(self, agent: int, qp: LocalLIPQP, bars: tuple[Bar, ...], settings: ADMMSettings):
        if qp.n_force not in (0, len(bars)):
            raise ValueError(f"node {agent}: its QP has {qp.n_force} force variables, expected 0 or {len(bars)}")
        self.agent, self.qp, self.bars, self.settings = agent, qp, bars, settings
        # ρ_r I per incident bar, as the upper triangles [xx, xy, yy] of H_t (the same at every stage and event).
        hess = np.zeros((qp.horizon, 3))
        for _ in bars:
            hess += settings.rho_position * np.array([1.0, 0.0, 1.0])
        self._hess = hess
        self.last_plan: LocalPlan | None = None
        self.targets: dict[int, EdgeTarget] = {}
        #: This event's sums over its iterations (wall ms): PIQP solves, node steps.
        self.solve_ms = 0.0
        self.event_ms = 0.0

    @property
    def bar_forces_in_plan(self) -> bool:
        """Does the node plan its bars' forces (its QP has a force variable per bar)?"""
        return self.qp.n_force > 0

    def receive(self, target: EdgeTarget) -> None:
        self.targets[target.edge] = target

    def iterate(self, sample: int, iteration: int, x_own: Array) -> list[NodeIterate]:
        """Solve the node QP with the held targets; returns one iterate per incident bar."""
        t0 = time.perf_counter()
        s, Nh = self.settings, self.qp.horizon
        nf = len(self.bars)
        gl = np.zeros((Nh, 2))
        for bar in self.bars:
            gl -= s.rho_position * self.targets[bar.edge].positions
        if self.bar_forces_in_plan:
            dirs = np.empty((Nh, 2, nf))
            fl = np.empty((Nh, nf))
            for c, bar in enumerate(self.bars):
                t = self.targets[bar.edge]
                dirs[:, :, c] = bar.sign * t.directions
                fl[:, c] = -s.rho_force * t.force
            plan = self.qp.solve(sample, x_own, force_dirs=dirs, pos_hess=self._hess, pos_lin=gl,
                                 force_weight=s.rho_force, force_lin=fl)  # fmt: skip
            forces = plan.forces
        else:
            plan = self.qp.solve(sample, x_own, pos_hess=self._hess, pos_lin=gl)
            forces = np.zeros((Nh, nf))
        self.last_plan = plan
        self.solve_ms += plan.solve_ms
        self.event_ms += (time.perf_counter() - t0) * 1e3
        pos = plan.states[1:, :2]
        return [NodeIterate(bar.edge, self.agent, sample, iteration, pos, forces[:, c])
                for c, bar in enumerate(self.bars)]  # fmt: skip


#: A link hook: (sender, receiver, message) → the message delivered, or None if it is lost.
Link = Callable[[int, int, object], object | None]


class ADMMTeam:
    """N ADMM nodes and the edges they host, in one process (bus-free driver).

    :meth:`solve` has the :class:`~coloco.supervisor.mpc.SupervisoryMPC` call shape. Every message between two
    agents passes through ``link(sender, receiver, message)`` (default: delivered at once); a lost message
    (None) leaves the receiver with what it held (the previous iteration's target or iterate). Messages
    between an edge and its host's own node are local and not passed through the link.
    """

    def __init__(self, model: InterconnectedLIP, team: TeamGait, settings: MPCSettings | None = None,
                 admm: ADMMSettings | None = None, link: Link | None = None):  # fmt: skip
        if model.n_agents != team.n_agents:
            raise ValueError(f"model has {model.n_agents} agents, team has {team.n_agents}")
        self.model, self.team = model, team
        self.admm = admm = admm or ADMMSettings()
        #: Samples between events (a closed loop calls :meth:`solve` every ``event_samples`` samples).
        self.event_samples = admm.event_samples
        self.link = link
        starts = team.starts()
        self.bars = team_bars(model, starts)
        self.nodes = [
            ADMMNode(i, LocalLIPQP(team.agents[i], settings, len(bars), model.mass, model.height, model.g), bars, admm)
            for i, bars in enumerate(self.bars)
        ]
        self.horizon = self.nodes[0].qp.horizon
        self.sample_time = self.nodes[0].qp.sample_time
        lengths = np.linalg.norm(model.edges(starts), axis=1)
        self.edges = [EdgeConsensus(k, a, b, starts[a], starts[b], lengths[k], self.horizon, admm)
                      for k, (a, b) in enumerate(model.graph)]  # fmt: skip
        self._iterates: dict[tuple[int, int], NodeIterate] = {}
        self.reports: list[ADMMReport] = []
        #: Messages of the last event that crossed a link, as (sender, receiver, message).
        self.sent: list[tuple[int, int, object]] = []
        self.failures: list[tuple[int, int, str]] = []

    def _pass(self, sender: int, receiver: int, message: object) -> object | None:
        if sender == receiver:
            return message
        self.sent.append((sender, receiver, message))
        return message if self.link is None else self.link(sender, receiver, message)

    def solve(self, sample: int, x: Array, u_prev: Array | None = None) -> Plan:
        """K ADMM iterations for the event at ``sample``; returns the nodes' last plans as the team plan and
        appends the event's residuals to :attr:`reports`. ``u_prev`` is unused."""
        n = self.model.n_agents
        x = np.asarray(x, float)
        own = np.concatenate([x[: 2 * n].reshape(n, 2), x[2 * n :].reshape(n, 2)], axis=1)  # (N, 4) [r, ṙ]
        self.sent = []
        report = ADMMReport(sample)
        for node in self.nodes:
            node.solve_ms = node.event_ms = 0.0
        for edge in self.edges:
            edge.start_event(sample)
        failed: set[int] = set()
        for it in range(self.admm.iterations):
            for edge in self.edges:  # edge hosts send the targets
                for v in (edge.a, edge.b):
                    msg = self._pass(edge.a, v, edge.target(v, it))
                    if msg is not None:
                        self.nodes[v].receive(msg)  # type: ignore[arg-type]
            for i, node in enumerate(self.nodes):  # nodes solve and answer their edges' hosts
                if i in failed:
                    continue
                try:
                    iterates = node.iterate(sample, it, own[i])
                except PlanningError as exc:
                    self.failures.append((sample, i, exc.status))
                    failed.add(i)
                    continue
                for m in iterates:
                    host = self.edges[m.edge].a
                    got = self._pass(i, host, m)
                    if got is not None:
                        self._iterates[(m.edge, i)] = got  # type: ignore[assignment]
            sums = np.zeros(4)
            for edge in self.edges:  # edge updates at the hosts
                held = {v: self._iterates.get((edge.edge, v)) for v in (edge.a, edge.b)}
                if any(h is None or h.sample != sample for h in held.values()):
                    report.skipped_updates += 1  # an end failed, or its iterates of this event were lost
                    continue
                sums += edge.update(held)  # type: ignore[arg-type]
            p_m, p_f, d_m, d_f = np.sqrt(sums)
            report.primal_m.append(float(p_m))
            report.primal_force.append(float(p_f))
            report.dual_m.append(float(d_m))
            report.dual_force.append(float(d_f))
        self.reports.append(report)
        plans = [node.last_plan for node in self.nodes]
        return team_plan(sample, self.sample_time, self.horizon, plans, own,
                         np.array([nd.solve_ms for nd in self.nodes]), np.array([nd.event_ms for nd in self.nodes]))
