# SPDX-License-Identifier: Apache-2.0
"""All roles of a run in one process, over the same lockstep core as the Zenoh transport.

Every message goes through encode → bytes → decode and the same announcement matching as on
Zenoh (:mod:`coloco.bus.scheduler`), so a role sees exactly the same inbox on both transports.

Example::

    bus = MemoryBus("run-1", [World(), Agent("agent/1")], links=IdealLinks())
    result = bus.run(max_ticks=1000)
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Sequence

from coloco.bus.result import RunFailure, RunResult
from coloco.bus.role import IdealLinks, LinkModel, Recorder, Role
from coloco.bus.scheduler import (
    Outbox,
    RoleInbox,
    Routing,
    Sent,
    announce,
    canonical_order,
    check_role_name,
    fates_for,
)


class MemoryBus:
    """Runs roles in lockstep in this process.

    Args:
        run_id: the run's id (part of every envelope).
        roles: the roles; names unique.
        links: the link model deciding every message's fate (default: ideal, one tick).
        recorder: receives every sent message with its fates, and every rejection.
        wall_clock: wall-clock source for envelopes, ns (injectable for tests).
        progress: called with the number of ticks done after every tick.
    """

    def __init__(
        self,
        run_id: str,
        roles: Sequence[Role],
        links: LinkModel | None = None,
        recorder: Recorder | None = None,
        wall_clock: Callable[[], int] = time.time_ns,
        progress: Callable[[int], None] | None = None,
    ):
        names = [check_role_name(r.name) for r in roles]
        if len(set(names)) != len(names):
            dup = sorted(n for n in names if names.count(n) > 1)[0]
            raise ValueError(f"role name {dup!r} used twice")
        self.run_id = run_id
        self.roles = list(roles)
        self.links: LinkModel = links if links is not None else IdealLinks()
        self.recorder = recorder
        self.progress = progress  # called with the number of ticks done after every tick
        subscriptions = {r.name: list(r.subscriptions()) for r in self.roles}
        self.routing = Routing(subscriptions)
        self._outboxes = {r.name: Outbox(run_id, r.name, wall_clock) for r in self.roles}
        self._inboxes: dict[str, RoleInbox] = {}
        for r in self.roles:
            inbox = RoleInbox(run_id, r.name, subscriptions[r.name], self.links, self._reporter(r.name))
            inbox.inbound.roster = frozenset(names)
            self._inboxes[r.name] = inbox
        self._injected: dict[int, list[tuple[str, bytes]]] = {}

    def _reporter(self, receiver: str):
        if self.recorder is None:
            return None
        recorder = self.recorder

        def report(tick: int, full_key: str, raw: bytes, reason: str, detail: str) -> None:
            recorder.record_rejected(receiver, tick, full_key, raw, reason, detail)

        return report

    def inject(self, key: str, raw: bytes, tick: int = 0) -> None:
        """Make raw bytes arrive on relative ``key`` during tick ``tick``, as a foreign publisher would.

        They reach every role subscribed to ``key`` before that tick's real messages.
        """
        self._injected.setdefault(tick, []).append((key, raw))

    def run(self, max_ticks: int) -> RunResult:
        """Run ticks ``0 … max_ticks - 1``, or until a role reports finished; close every role."""
        result = RunResult(self.run_id)
        start = time.perf_counter()
        tick = 0
        current = ""
        tick_cpu = result.tick_cpu = dict.fromkeys((r.name for r in self.roles), 0.0)
        clock = time.thread_time
        try:
            for tick in range(max_ticks):
                sent: list[Sent] = []
                for role in self.roles:
                    current = role.name
                    inbox = self._inboxes[role.name].take(tick)
                    c0 = clock()
                    outputs = role.on_tick(tick, inbox)
                    tick_cpu[current] += clock() - c0
                    sent.extend(self._outboxes[role.name].publish(tick, outputs))
                current = ""
                self._exchange(tick, canonical_order(sent))
                result.ticks = tick + 1
                if self.progress is not None:
                    self.progress(result.ticks)
                finished = tuple(sorted(r.name for r in self.roles if r.finished))
                if finished:
                    result.finished_by = finished
                    break
        except Exception as exc:  # a role (or link model) bug ends the run with a report
            result.failure = RunFailure(current, tick, f"{type(exc).__name__}: {exc}", traceback.format_exc())
        finally:
            result.wall_s = time.perf_counter() - start
            self._close(result)
        return result

    def _exchange(self, tick: int, sent: list[Sent]) -> None:
        """Deliver one tick's messages: payloads first, then the tick's announcements."""
        for key, raw in self._injected.pop(tick, ()):
            for name in self.routing.subscribers(key):
                self._inboxes[name].inbound.offer(key, raw)
        for s in sent:
            for name in self.routing.receivers(s.envelope.sender, s.envelope.key):
                self._inboxes[name].inbound.offer(s.envelope.key, s.raw)
        if sent:
            announcements = announce(sent)
            for inbox in self._inboxes.values():
                inbox.inbound.announce(announcements)
        if self.recorder is not None:
            for s in sent:
                self.recorder.record_sent(s.envelope, s.raw, fates_for(self.links, self.routing, s.envelope))

    def _close(self, result: RunResult) -> None:
        for role in self.roles:
            try:
                result.summaries[role.name] = role.summary()
            except Exception as exc:  # a summary bug must not lose the run's result
                result.summaries[role.name] = {"error": f"{type(exc).__name__}: {exc}"}
        for role in self.roles:
            try:
                role.close()
            except Exception as exc:
                if result.failure is None:
                    result.failure = RunFailure(role.name, result.ticks, f"close: {type(exc).__name__}: {exc}")
        for name, inbox in self._inboxes.items():
            inbox.inbound.finish()
            result.rejections[name] = dict(inbox.inbound.rejections)
            for sender, counts in inbox.counts.items():
                result.links[(sender, name)] = counts
        if self.recorder is not None:
            self.recorder.close()
