# SPDX-License-Identifier: Apache-2.0
"""An agent's plans in the ``admm`` deployment (node–edge consensus ADMM, :mod:`coloco.supervisor.admm`),
its K iterations spread over the ticks of the planning lead.

The agent is the node of its own local QP and the host of the bars whose first end it is. At the event
tick (``lead_ticks`` before the domain start; the first domain at tick 0) it predicts its own state to
the domain start and, as a host, shifts its bars' consensus state and sends iteration 0's targets. Then,
tick after tick, whatever arrived moves the iterations on:

- the node solves iteration j as soon as it holds iteration j's target of every incident bar, and sends
  its iterate (``aiterate/agent/<i>``) to the hosts of its other bars;
- a host updates bar k's iteration j once both ends' iterates of j are in, and sends iteration j + 1's
  target (``atarget/agent/<i>``).

A host's own end needs no link, so each iteration costs at least two link hops (target out, iterate
back): on ideal links (one tick per hop) two ticks, K = 10 in 20 of the 30 ms lead.

A lost message would stall the event at its iteration (under 20 % loss a full-order event completed a median of 2
of its 10 iterations), so with ``ADMMSettings.resend`` (the default) a host whose far end's iterate is overdue —
twice the longest round trip it has seen in the run (target sent to iterate back, an iteration answered without a
re-send), none before the first — sends the same target again, and a node that receives the target of an iteration
it has already solved sends that iterate again. Over lossless links neither happens while both ends solve (a far
end whose QP failed is asked again, and stays silent); a stale copy never replaces a newer one. The plan is due one
tick before the domain starts (so that its first COP takes effect at the start): the agent then holds the
plan of its last node solve, however many iterations were done (``ADMMEvent.iterations``; status
``partial`` if fewer than K). Messages of another event than the current one are dropped (counted).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from coloco.agents.plan_book import PlanBook
from coloco.agents.plan_follower import PlanFollower
from coloco.bus.protocol import (
    ADMMEvent,
    ADMMIterate,
    ADMMTargets,
    PlannerEvent,
    admm_event_key,
    admm_iterate_key,
    admm_target_key,
    event_key,
    sent_by_agent,
)
from coloco.bus.role import Delivery, Publish
from coloco.supervisor.admm import ADMMNode, EdgeConsensus, EdgeTarget, NodeIterate
from coloco.supervisor.distributed import predict_lip
from coloco.supervisor.event_planner import EventRecord, event_sample, summarize_events
from coloco.supervisor.mpc import PlanningError

Array = NDArray[np.float64]


class ADMMFollower(PlanFollower):
    """Agent ``index`` (1-based) of ``n_agents``: ``node`` its ADMM node (0-based agent ``index − 1``),
    ``edges`` the bars it hosts, ``iterations`` K, ``omega_sq`` = g/ℓ (1/s²) of its LIP; timing as
    :class:`~coloco.agents.neighbour_follower.NeighbourFollower`."""

    def __init__(self, index: int, n_agents: int, ticks_per_sample: int, samples_per_domain: int, n_samples: int,
                 lead_ticks: int, dt: float, node: ADMMNode, edges: Sequence[EdgeConsensus], iterations: int,
                 start: tuple[float, float], omega_sq: float, book: PlanBook | None = None,
                 event_samples: int | None = None):  # fmt: skip
        super().__init__(index, n_agents, ticks_per_sample, com_period=1, events=None, book=book)
        if node.agent != index - 1 or any(e.a != index - 1 for e in edges):
            raise ValueError(f"agent {index} must be its node and the host of its edges")
        self.homogeneous = True  # no team plans to follow
        self.own_cols = slice(0, 2)
        self.node, self.iterations = node, iterations
        self.hosted = {e.edge: e for e in edges}
        self.host_of = {b.edge: (index - 1 if b.sign > 0 else b.neighbour) for b in node.bars}
        self.neighbours = frozenset(b.neighbour + 1 for b in node.bars)
        #: Ticks between two events: ``event_samples`` samples (None: one domain).
        self.ticks_per_domain = ticks_per_sample * (samples_per_domain if event_samples is None else event_samples)
        self.n_samples, self.lead_ticks, self.dt = n_samples, lead_ticks, dt
        self.w2 = float(omega_sq)
        self.start = np.asarray(start, float)
        self.records: list[EventRecord] = []
        self.dropped = 0  # messages of another event, from a non-neighbour, or not addressed to it
        self.resent_targets = 0  # targets sent again (their iterate overdue)
        self.resent_iterates = 0  # iterates sent again (their target came again)
        self._longest_rtt = 0  # ticks: the longest round trip seen, target sent to iterate back
        self._sample: int | None = None
        self._deadline = -1
        self._done = True
        self._acc: Array | None = None  # bar accelerations (N_h, 2) m/s² of the last plan, for prediction

    # -- timing -----------------------------------------------------------------------------------
    def event_sample(self, tick: int) -> int | None:
        """The event sample planned at this tick (:func:`event_sample`, with events every ``event_samples``)."""
        return event_sample(tick, self.lead_ticks, self.ticks_per_sample, self.ticks_per_domain, self.n_samples)

    def plans_at(self, tick: int) -> bool:
        """The agent needs its own state at its event ticks only (the iterations in between use the event's)."""
        return self.event_sample(tick) is not None

    # -- messages in --------------------------------------------------------------------------------
    def take(self, inbox: Sequence[Delivery]) -> None:
        me = self.index - 1
        for d in inbox:
            m = d.message
            if not isinstance(m, (ADMMTargets, ADMMIterate)):
                continue
            if not (m.agent in self.neighbours and sent_by_agent(d.envelope.sender, m.agent, self.n_agents)):
                self.dropped += 1
                continue
            if m.sample != self._sample or self._done:
                self.dropped += 1
                continue
            h = self.node.qp.horizon
            if isinstance(m, ADMMTargets):
                for j, (edge, receiver) in enumerate(zip(m.edges, m.receivers, strict=True)):
                    if round(receiver) - 1 != me:
                        continue
                    rows = slice(j * h, (j + 1) * h)
                    k = round(edge) - 1
                    held = self._targets.get(k)
                    if m.iteration < self._node_it:  # solved already: its iterate was lost, or this is a copy
                        self._answer_again = True
                    if held is not None and m.iteration < held.iteration:
                        continue  # a late copy of an older iteration's target
                    self._targets[k] = EdgeTarget(k, me, m.sample, m.iteration, m.positions[rows], m.force[rows],
                                                  m.directions[rows])  # fmt: skip
            else:
                for j, edge in enumerate(m.edges):
                    k = round(edge) - 1
                    held = self._iterates.get((k, m.agent - 1))
                    if k in self.hosted and (held is None or m.iteration >= held.iteration):
                        self._iterates[(k, m.agent - 1)] = NodeIterate(k, m.agent - 1, m.sample, m.iteration,
                                                                       m.positions, m.force[j * h : (j + 1) * h])

    # -- the event ----------------------------------------------------------------------------------
    def plan_if_event(self, tick: int, own: tuple[float, Array, Array] | None = None) -> list[Publish]:
        out: list[Publish] = []
        k = self.event_sample(tick)
        if k is not None:
            if not self._done:
                out += self._finish(tick)  # the previous event ran out of time
            out += self._start(tick, k, own)
        if not self._done:
            out += self._progress(tick)
            if self._node_it >= self.iterations:
                self._hold()  # the plan is ready; the hosts' last updates (next event's warm start) may follow
            edges_done = all(j >= self.iterations for j in self._edge_it.values())
            if (self._node_it >= self.iterations and edges_done) or tick >= self._deadline or self._failed is not None:
                out += self._finish(tick)
        return out

    def _hold(self) -> None:
        """Put this event's newest node plan into the book (once per event)."""
        plan = self.node.last_plan
        if not self._held and self._plan_it >= 0 and plan is not None and plan.sample == self._sample:
            self.book.hold(plan.sample, plan.states, plan.cops)
            self._held = True

    def _start(self, tick: int, k: int, own: tuple[float, Array, Array] | None) -> list[Publish]:
        target_t = k * self.ticks_per_sample * self.dt
        if own is None:
            t0, x = target_t, np.concatenate([self.start, np.zeros(2)])
        else:
            t0, x = own[0], np.concatenate([np.asarray(own[1], float), np.asarray(own[2], float)])
        self._x = self._predict(x, t0, target_t)
        self._age_ms = (target_t - t0) * 1e3
        self._sample, self._done, self._failed = k, False, None
        start_tick = k * self.ticks_per_sample
        self._deadline = start_tick - 1 if start_tick - 1 > tick else tick + max(self.lead_ticks - 1, 0)
        self._targets: dict[int, EdgeTarget] = {}
        self._iterates: dict[tuple[int, int], NodeIterate] = {}
        self._node_it = 0
        self._edge_it = {e: 0 for e in self.hosted}
        self._sums: list[Array] = []
        self._plan_it = -1
        self._held = False
        self._sent_at: dict[int, tuple[int, int]] = {}  # per hosted edge: (first, last) tick its target was sent
        self._last_iterate: Publish | None = None  # the node's newest iterate message (sent again on request)
        self._answered: dict[int, int] = {}  # per hosted edge: the iteration whose far-end iterate was timed
        self._answer_again = False
        self.node.solve_ms = self.node.event_ms = 0.0
        for edge in self.hosted.values():
            edge.start_event(k)
        return self._send_targets(list(self.hosted), 0, tick)

    def _send_targets(self, edges: list[int], iteration: int, tick: int, again: bool = False) -> list[Publish]:
        me, out_edges, targets = self.index - 1, [], []
        for e in edges:
            edge = self.hosted[e]
            if not again:
                self._targets[e] = edge.target(me, iteration)  # the host's own end: no link
            first = self._sent_at[e][0] if again else tick
            self._sent_at[e] = (first, tick)
            t = edge.target(edge.b, iteration)
            out_edges.append(e)
            targets.append(t)
        if not targets:
            return []
        return [Publish(admm_target_key(self.index), ADMMTargets(
            agent=self.index, sample=self._sample, iteration=iteration,
            edges=np.array([e + 1 for e in out_edges], float),
            receivers=np.array([t.receiver + 1 for t in targets], float),
            positions=np.concatenate([t.positions for t in targets]), force=np.concatenate([t.force for t in targets]),
            directions=np.concatenate([t.directions for t in targets])))]  # fmt: skip

    def _progress(self, tick: int) -> list[Publish]:
        out: list[Publish] = []
        me = self.index - 1
        resend = self.node.settings.resend
        if self._answer_again and resend and self._last_iterate is not None:
            out.append(self._last_iterate)  # a host asks again for an iteration this node has solved
            self.resent_iterates += 1
        self._answer_again = False
        for e in self.hosted:  # far ends' iterates arrived at this tick: round trips
            j = self._edge_it[e]
            if j < self.iterations and self._answered.get(e) != j and self._far_end_has(e, j):
                self._answered[e] = j
                first, last = self._sent_at[e]
                if first == last:  # answered without a re-send: a round trip of this link
                    self._longest_rtt = max(self._longest_rtt, tick - first)
        moved = True
        while moved:
            moved = False
            it = self._node_it
            current = all(e in self._targets and self._targets[e].iteration == it for e in self.host_of)
            if self._failed is None and it < self.iterations and current:
                self.node.targets = dict(self._targets)
                try:
                    iterates = self.node.iterate(self._sample, it, self._x)
                except PlanningError as exc:
                    self._failed = exc.status
                    break
                self._plan_it = it
                self._acc = self._bar_acc()
                self._node_it += 1
                moved = True
                remote = []
                for m in iterates:
                    if m.edge in self.hosted:
                        self._iterates[(m.edge, me)] = m
                    else:
                        remote.append(m)
                if remote:
                    self._last_iterate = Publish(admm_iterate_key(self.index), ADMMIterate(
                        agent=self.index, sample=self._sample, iteration=it, positions=remote[0].positions,
                        edges=np.array([m.edge + 1 for m in remote], float),
                        force=np.concatenate([m.force for m in remote])))  # fmt: skip
                    out.append(self._last_iterate)
            ready: dict[int, list[int]] = {}
            for e, edge in self.hosted.items():
                j = self._edge_it[e]
                held = {v: self._iterates.get((e, v)) for v in (edge.a, edge.b)}
                if j < self.iterations and all(h is not None and h.iteration == j for h in held.values()):
                    sums = np.array(edge.update(held))  # type: ignore[arg-type]
                    while len(self._sums) <= j:
                        self._sums.append(np.zeros(4))
                    self._sums[j] += sums
                    self._edge_it[e] = j + 1
                    if j + 1 < self.iterations:
                        ready.setdefault(j + 1, []).append(e)
                    moved = True
            for j, edges in sorted(ready.items()):
                out += self._send_targets(edges, j, tick)
        if resend and self._longest_rtt > 0:
            overdue = [e for e, j in self._edge_it.items() if j < self.iterations and not self._far_end_has(e, j)
                       and tick - self._sent_at[e][1] >= 2 * self._longest_rtt]  # fmt: skip
            for e in overdue:  # its far end's iterate is overdue: the same target again
                out += self._send_targets([e], self._edge_it[e], tick, again=True)
                self.resent_targets += 1
        return out

    def _far_end_has(self, edge: int, iteration: int) -> bool:
        """Whether this host holds its far end's iterate of ``iteration`` for hosted bar ``edge``."""
        held = self._iterates.get((edge, self.hosted[edge].b))
        return held is not None and held.iteration == iteration

    def _bar_acc(self) -> Array:
        plan = self.node.last_plan
        acc = np.zeros((len(plan.cops), 2))
        if not self.node.bar_forces_in_plan:
            return acc  # planned without bar forces: predicted without them
        for c, bar in enumerate(self.node.bars):
            acc += bar.sign * self.node.targets[bar.edge].directions * plan.forces[:, c : c + 1]
        return acc

    def _predict(self, x: Array, t0: float, t1: float) -> Array:
        plan = self.node.last_plan
        held = None if plan is None or self._acc is None else (plan.sample, plan.cops, self._acc)
        return predict_lip(x, t0, t1, self.dt, self.w2, self.node.qp.sample_time, held)

    def _finish(self, tick: int) -> list[Publish]:
        self._done = True
        name, k, node = self.name, self._sample, self.node
        skipped = sum(1 for e in self.hosted if self._edge_it[e] < self._node_it)  # waiting for the far end
        roots = np.sqrt(np.array(self._sums)) if self._sums else np.zeros((0, 4))
        plan = node.last_plan if self._plan_it >= 0 and node.last_plan.sample == k else None
        if plan is None:
            status = self._failed or "no_iterate"
            self.records.append(EventRecord(k, tick, status, math.nan, math.nan, self._age_ms))
        else:
            status = "solved" if self._node_it >= self.iterations else "partial"
            self._hold()
            self.records.append(EventRecord(k, tick, "solved", node.event_ms, node.solve_ms, self._age_ms))
        ok = plan is not None
        return [
            Publish(event_key(name), PlannerEvent(planner=name, sample=k, status="solved" if ok else status,
                                                  event_ms=node.event_ms if ok else 0.0,
                                                  solve_ms=node.solve_ms if ok else 0.0, state_age_ms=self._age_ms)),
            Publish(admm_event_key(self.index), ADMMEvent(
                planner=name, sample=k, status=status, iterations=self._node_it, skipped_updates=skipped,
                event_ms=node.event_ms, solve_ms=node.solve_ms, primal_m=roots[:, 0], primal_force=roots[:, 1],
                dual_m=roots[:, 2], dual_force=roots[:, 3])),
        ]  # fmt: skip

    def com_report(self, tick: int, t: float, com: Array, com_vel: Array) -> list[Publish]:
        return []

    def summary(self) -> dict[str, Any]:
        return {"dropped_admm_messages": self.dropped, "resent_admm_targets": self.resent_targets,
                "resent_admm_iterates": self.resent_iterates, "planner": summarize_events(self.records)}
