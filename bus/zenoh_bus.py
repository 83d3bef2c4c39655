# SPDX-License-Identifier: Apache-2.0
"""One role (or the recorder) in its own process, over Zenoh, with conservative lookahead.

A role runs tick ``t`` as soon as no message it has not yet seen announced can be delivered to it
at or before ``t`` (docs/PROTOCOL.md): every other role has granted its ticks up to ``t − d`` (``d``
the least delay of that link, 1 unless the link model says more) or promised not to publish on
this role's keys before a later tick, every role that may end the run has granted ``t − 1`` without
ending it, and every message announced to it is in (:attr:`Inbound.ready`). After its tick it
publishes its messages on ``coloco/<run_id>/<key>``, then its grant ``_clock/tick/<name>`` (the
announcements, its progress, whether it finished, its promises), which every other participant
reads — peer to peer through the router, no conductor on the path. The conductor starts the run
(go 0, the roster), watches the grants for the end and for failures, and aborts.

Zenoh callbacks only put ``(source, key, bytes)`` on a queue; all state lives in the main thread,
so arrival order never matters and nothing needs a lock.

The recorder participant subscribes to ``coloco/<run_id>/**``, resolves every announced message
the same way, computes every receiver's fate with the same pure link model and records the messages
of tick ``t`` in canonical order once every role has granted ``t``; nobody waits for it, except that
no role runs more than ``window`` ticks beyond its last acknowledgement (bounded backlog).
"""

from __future__ import annotations

import contextlib
import math
import os
import queue
import resource
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import partial
from typing import Any

import zenoh

from coloco.bus import control
from coloco.bus.envelope import DecodeError, Envelope
from coloco.bus.keyexpr import KeyMatcher, matches
from coloco.bus.role import NEVER, LinkModel, Recorder, Role
from coloco.bus.scheduler import (
    MAX_HELD,
    Inbound,
    Outbox,
    PublishError,
    RoleInbox,
    Routing,
    Sent,
    announce,
    fates_for,
)

_GO = -1  # queue source ids besides data-subscription indices
_FINISH = -2
_HUB_GONE = -3
_GRANT = -4
_ACK = -5
_GRANT_TO = -6
_LOGGED = -7  # the recorder's: digests and rejection reports (``_clock/tick/*``, ``_clock/rejected/*``)

#: Zenoh ``express`` for the run's publishers (data, grants, gos): False lets a put return once queued.
EXPRESS = False

#: The recorder process's GIL switch interval, s (Python's default: 5 ms).
RECORDER_SWITCH_S = 1e-4

#: A role that promises silence still grants the other roles at least every this many ticks.
_GRANT_EVERY = 50

#: A role that may end the run sends a receiver that needs its ticks their messages (and the grant announcing
#: them) at least every this many ticks, and whenever it cannot run further itself.
_NEWS_BATCH = 10

#: Longest blocking wait on the queue before checking parent and deadlines, s.
_IDLE_CHECK_S = 0.25


@dataclass(frozen=True)
class Timeouts:
    """Wall-clock limits that turn a hang into a report, s.

    Attributes:
        startup_s: from launch until every participant has joined.
        tick_s: longest wall time one tick's barrier may take (slowest role's tick included).
        shutdown_s: from the stop until every participant has said bye (and the log is closed).
        kill_grace_s: between SIGTERM and SIGKILL for processes that do not exit.
        run_s: longest wall time of the ticking phase (None: no limit).
        remote_s: with participants served from other hosts, how long the conductor waits for them once
            every local one has joined (None: ``startup_s`` covers all); ``startup_s`` must cover both, as
            every participant waits that long for the run to start.
    """

    startup_s: float = 60.0
    tick_s: float = 10.0
    shutdown_s: float = 10.0
    kill_grace_s: float = 2.0
    run_s: float | None = None
    remote_s: float | None = None


#: The defaults, as a module-level value (usable as a parameter default).
DEFAULT_TIMEOUTS = Timeouts()


class ParticipantAbortError(Exception):
    """The participant gives up (hub gone, parent gone, timeout); the message says why."""


def process_usage() -> tuple[float, int]:
    """CPU seconds (user + system) and voluntary context switches of this process, every thread."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime, usage.ru_nvcsw


def _publisher(session: zenoh.Session, key: str) -> zenoh.Publisher:
    # BLOCK: the lockstep protocol relies on every message arriving; never drop under load.
    # express=False: measured ≈ 5 µs per put against ≈ 65 µs for an express put, with the same loopback round
    # trip (nothing waited for a batch; docs/BENCHMARKS.md, "Issue 13, session 7").
    return session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK, express=EXPRESS)


class _Participant:
    """Session plumbing shared by role and recorder processes."""

    kind = "role"

    def __init__(
        self,
        session: zenoh.Session,
        run_id: str,
        name: str,
        subscriptions: Sequence[str],
        timeouts: Timeouts,
        index: int = -1,
        parent_pid: int | None = None,
        control_keys: Sequence[tuple[int, str]] = (),
        may_finish: bool = False,
    ):
        self.session = session
        self.run_id = run_id
        self.name = name
        self.prefix = f"coloco/{run_id}/"
        self.timeouts = timeouts
        self.index = index
        self.parent_pid = parent_pid
        self.may_finish = may_finish
        self.subscriptions = tuple(subscriptions)
        self.matcher = KeyMatcher(self.subscriptions)
        self.q: queue.SimpleQueue[tuple[int, str, bytes]] = queue.SimpleQueue()
        self.roster: tuple[tuple[str, tuple[str, ...]], ...] = ()
        self.started = False  # go 0 received
        self.closed = False
        self.stopping: control.Go | None = None
        self.control_rejections = 0  # gos: garbage, repeated or out of sequence
        self.grant_rejections = 0  # grants: garbage or out of sequence
        self.aborted_at: int | None = None  # the tick an aborted run stopped at
        # Per role of the roster: its last grant's tick, and the tick it promised us it will not publish before.
        self.known: dict[str, int] = {}
        self.promised: dict[str, int] = {}
        # Per role: promises on single subscriptions of ours, where later than its promise above.
        self.promised_on: dict[str, dict[str, int]] = {}
        self.finishers: frozenset[str] = frozenset()
        self.fin_at: float = math.inf  # the first tick at which a role finished
        self.limit: float = math.inf  # no tick at or beyond runs
        self.window = 0
        self.relay = False  # grants go to the conductor, which relays them in gos 1, 2, …
        self._next_batch = 1
        self.recorder_ack = -1
        self._early_grants: list[tuple[str, bytes]] = []
        self._needs: dict[str, int] = {}  # per role: the first of our ticks it needs granted (``Done.need``)
        self._entities: list[Any] = []
        self._pubs: dict[str, zenoh.Publisher] = {}
        remote = zenoh.Locality.REMOTE
        for i, expr in enumerate(self.subscriptions):
            self._entities.append(
                session.declare_subscriber(self.prefix + expr, partial(self._on_sample, i), allowed_origin=remote)
            )
        for source, key in ((_GO, control.GO), (_FINISH, control.FINISH), *control_keys):
            self._entities.append(session.declare_subscriber(self.prefix + key, partial(self._on_sample, source),
                                                             allowed_origin=remote))
        liveliness = session.liveliness()
        self._entities.append(
            liveliness.declare_subscriber(self.prefix + control.ALIVE + control.CONDUCTOR, self._on_hub)
        )
        self._entities.append(liveliness.declare_token(self.prefix + control.ALIVE + name))
        self._done_pub = _publisher(session, self.prefix + control.DONE + name)
        #: Other role processes this one reaches directly (a mesh, docs/PROTOCOL.md): its hello waits until
        #: their liveliness tokens reached this session, which their subscriptions preceded on the same path,
        #: so that nothing it publishes from go 0 on can miss a receiver it does not know of yet.
        self.mesh_peers = 0
        self._tokens: set[str] = set()
        self._usage_at_go: tuple[float, int] | None = None  # process CPU s and voluntary switches at go 0

    def _on_token(self, sample: zenoh.Sample) -> None:
        name = str(sample.key_expr)[len(self.prefix + control.ALIVE):]
        if sample.kind == zenoh.SampleKind.DELETE:
            self._tokens.discard(name)
        else:
            self._tokens.add(name)

    def ticking_usage(self) -> tuple[float, int]:
        """CPU seconds and voluntary context switches of this whole process (every thread) since go 0."""
        if self._usage_at_go is None:
            return 0.0, 0
        cpu, switches = process_usage()
        return cpu - self._usage_at_go[0], switches - self._usage_at_go[1]

    def peers_declared(self) -> int:
        """How many other roles' liveliness tokens (hence subscriptions) this session knows of."""
        return len(self._tokens - {self.name, control.CONDUCTOR})

    # -- Zenoh callbacks (other threads): enqueue only -----------------------------------------
    def _on_sample(self, source: int, sample: zenoh.Sample) -> None:
        self.q.put((source, str(sample.key_expr), sample.payload.to_bytes()))

    def _on_hub(self, sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.DELETE:
            self.q.put((_HUB_GONE, "", b""))

    # -- publishing -----------------------------------------------------------------------------
    def put(self, relative_key: str, payload: bytes) -> None:
        pub = self._pubs.get(relative_key)
        if pub is None:
            pub = self._pubs[relative_key] = _publisher(self.session, self.prefix + relative_key)
        pub.put(payload)

    def put_control(self, prefix: str, msg: Any) -> None:
        self.session.put(self.prefix + prefix + self.name, control.encode(msg),
                         congestion_control=zenoh.CongestionControl.BLOCK, express=True)

    # -- the loop -------------------------------------------------------------------------------
    def serve(self) -> None:
        """Join, then run until the run stops. Raises ParticipantAbortError on give-up."""
        hello = control.Hello(self.index, os.getpid(), self.kind, self.subscriptions, self.may_finish)
        next_hello = 0.0
        deadline = time.monotonic() + self.timeouts.startup_s + self.timeouts.shutdown_s
        if self.mesh_peers:
            self._entities.append(self.session.liveliness().declare_subscriber(
                self.prefix + control.ALIVE + "**", self._on_token, history=True))
        while not self.closed:
            now = time.monotonic()
            if not self.started:
                # repeated: a hello can precede the hub's interest in it
                if now >= next_hello and self.peers_declared() >= self.mesh_peers:
                    self.put_control(control.HELLO, hello)
                    next_hello = now + 0.05
                wait = min(0.05, max(0.0, deadline - now))
            else:
                wait = _IDLE_CHECK_S
            try:
                item = self.q.get(timeout=wait)
            except queue.Empty:
                self._idle(deadline)
                continue
            while True:  # take every sample already queued before deciding anything
                self._dispatch(*item)
                try:
                    item = self.q.get_nowait()
                except queue.Empty:
                    break
            if self.started and self._advance():
                deadline = time.monotonic() + self._patience()

    def _patience(self) -> float:
        return self.timeouts.tick_s + self.timeouts.shutdown_s

    def _idle(self, deadline: float) -> None:
        if self.parent_pid is not None and os.getppid() != self.parent_pid:
            raise ParticipantAbortError("the launcher process is gone")
        if time.monotonic() > deadline:
            if self.started:
                missing = ", ".join(f"{s} {k!r} seq {q}" for s, k, q in self.missing())
                if missing:
                    raise ParticipantAbortError(f"announced messages never arrived ({missing})")
                raise ParticipantAbortError(f"no grant to go on (waiting at tick {self.waiting_at()})")
            if self.peers_declared() < self.mesh_peers:
                raise ParticipantAbortError(f"saw {self.peers_declared()} of the {self.mesh_peers} other roles join")
            raise ParticipantAbortError("no word from the conductor")

    def _dispatch(self, source: int, key: str, payload: bytes) -> None:
        if source >= 0:
            rel = key[len(self.prefix):] if key.startswith(self.prefix) else key
            if rel.startswith("_"):
                self.on_control_sample(rel, payload)
            elif self.matcher.first_match(rel) == source:  # overlapping subscriptions: count once
                self.on_data(rel, payload)
        elif source == _GO:
            try:
                go = control.decode_go(payload)
            except DecodeError:
                self.control_rejections += 1
                return
            self.on_go(go)
        elif source == _GRANT:
            self.on_grant(key[len(self.prefix) + len(control.GRANT):], payload)
        elif source == _GRANT_TO:
            self.on_grant(key[self._to_me:], payload)
        elif source == _LOGGED:
            self.on_control_sample(key[len(self.prefix):], payload)

        elif source == _ACK:
            try:
                ack = control.decode_done(payload, control.RECORDER)
            except DecodeError:
                return
            self.recorder_ack = max(self.recorder_ack, ack.tick)
        elif source == _FINISH:
            try:
                self.on_finish(control.decode_finish(payload))
            except DecodeError:
                self.control_rejections += 1
        elif source == _HUB_GONE:
            raise ParticipantAbortError("the conductor's liveliness token vanished")

    def on_go(self, go: control.Go) -> None:
        """Go 0 starts the run; a stop with ``abort`` ends it early; a normal stop confirms the end."""
        if go.stop:
            if go.abort and self.aborted_at is None and self.started:
                self.aborted_at = go.tick
            elif go.abort and not self.started:
                self.aborted_at = go.tick
                self.closed = True  # aborted before it began (a late joiner)
            return
        if self.started and self.relay and go.tick == self._next_batch:
            self._next_batch += 1
            self.on_batch(go)
            return
        if go.tick != 0 or self.started:  # a repeated or out-of-sequence go (not from this run's conductor)
            self.control_rejections += 1
            return
        self.start(go)

    def on_batch(self, go: control.Go) -> None:
        """A relayed run's go 1, 2, …: the grants the conductor received since the previous one."""
        for name, grant in go.grants:
            if name != self.name:
                self.take_grant(name, grant)

    def start(self, go: control.Go) -> None:
        """Take up a go: go 0's roster, then every role's grant of tick ``go.tick - 1`` (its announcements)."""
        if go.roster and not self.started:
            self.started = True
            self._usage_at_go = process_usage()
            self.roster = go.roster
            self.known = {n: -1 for n, _ in go.roster if n != self.name}
            self.promised = dict.fromkeys(self.known, 0)
            self.promised_on = {n: {} for n in self.known}
            self.finishers = frozenset(go.finishers) & frozenset(self.known)
            self.limit = go.limit or math.inf
            self.window = go.window
            self.relay = go.relay
            self.on_roster()
            early, self._early_grants = self._early_grants, []
            for name, payload in early:
                self.on_grant(name, payload)
        if go.announcements:
            self.announce(go.announcements)
        for n in self.known:  # a go of tick t stands for every role's grant of tick t - 1
            if self.known[n] < go.tick - 1:
                self.known[n] = go.tick - 1
                self.promised[n] = max(self.promised[n], go.tick)

    def on_grant(self, name: str, payload: bytes) -> None:
        """A role's grant (``_clock/tick/<name>``): its announcements, progress, finish and promises."""
        if not self.started:
            if len(self._early_grants) < MAX_HELD:
                self._early_grants.append((name, payload))
            return
        if name not in self.known:
            self.grant_rejections += 1
            return
        try:
            grant = control.decode_done(payload, name)
        except DecodeError:
            self.grant_rejections += 1
            return
        self.take_grant(name, grant)

    @property
    def carry_data(self) -> bool:
        """A grant for one receiver may carry the messages only it subscribes to: in a mesh (one host, no access
        control — behind one a role could so publish on keys the rules deny it), roles only."""
        return self.mesh_peers > 0 and self.kind == "role"

    def take_grant(self, name: str, grant: control.Done) -> bool:
        """A decoded grant of role ``name`` (direct, or out of a relayed go); False if rejected."""
        last = self.known.get(name)
        if last is None or grant.tick <= last:
            self.grant_rejections += 1
            return False
        try:
            self.announce(grant.announcements)
        except ValueError:
            self.grant_rejections += 1
            return False
        self.known[name] = grant.tick
        self._needs[name] = grant.need
        promise = grant.tick + 1
        for receiver, tick in grant.promises:
            if receiver == self.name:
                promise = tick
        self.promised[name] = promise
        self.promised_on[name] = {expr: tick for receiver, expr, tick in grant.key_promises if receiver == self.name}
        if grant.finished and grant.tick < self.fin_at:
            self.fin_at = grant.tick
        return True

    @property
    def end_tick(self) -> float:
        """The last tick of the run, as far as known (inf: not known yet)."""
        end = min(self.fin_at, self.limit - 1)
        if self.aborted_at is not None:
            end = min(end, self.aborted_at - 1)
        return end

    # -- hooks -----------------------------------------------------------------------------------
    def on_roster(self) -> None:
        """Go 0 arrived: the roster is known."""

    def announce(self, announcements: Sequence[Any]) -> None:
        raise NotImplementedError

    def on_data(self, key: str, payload: bytes) -> None:
        raise NotImplementedError

    def on_control_sample(self, key: str, payload: bytes) -> None:
        """A ``_…`` key seen through a wildcard data subscription (ignored by roles)."""

    def on_finish(self, finish: control.Finish) -> None:
        """The conductor's ``_clock/finish`` (only the recorder acts on it)."""

    def _advance(self) -> bool:
        raise NotImplementedError

    def waiting_at(self) -> float:
        return -1

    def flush_grant(self) -> None:
        """Before a failure report: grant whatever ran and was not granted yet (roles only)."""

    def missing(self) -> list[tuple[str, str, int]]:
        return []

    def close_entities(self) -> None:
        for entity in reversed(self._entities):
            with contextlib.suppress(zenoh.ZError):
                entity.undeclare()
        self._entities.clear()


def _implements(obj: object, base: type, method: str) -> bool:
    return getattr(type(obj), method, None) is not getattr(base, method)


class ZenohRoleRunner(_Participant):
    """Runs one :class:`~coloco.bus.role.Role` over a Zenoh session, waiting only for the roles that
    can still deliver to it (conservative lookahead; docs/PROTOCOL.md)."""

    def __init__(
        self,
        session: zenoh.Session,
        run_id: str,
        role: Role,
        links: LinkModel,
        timeouts: Timeouts = DEFAULT_TIMEOUTS,
        index: int = -1,
        parent_pid: int | None = None,
        wall_clock: Callable[[], int] = time.time_ns,
    ):
        self.role = role
        self.links = links
        self.reports = 0
        subs = list(role.subscriptions())
        to_me = control.TO + control.chunk_of(role.name) + "/"
        keys = ((_GRANT, control.GRANT + "**"), (_GRANT_TO, to_me + "**"), (_ACK, control.DONE + control.RECORDER))
        super().__init__(session, run_id, role.name, subs, timeouts, index, parent_pid, keys,
                         _implements(role, Role, "finished"))
        self.inbox = RoleInbox(run_id, role.name, subs, links, self._report)
        self.outbox = Outbox(run_id, role.name, wall_clock)
        self.ticks = 0  # ticks run
        self.tick_cpu_s = 0.0  # thread CPU seconds of the role's on_tick calls (RunResult.tick_cpu)
        self.failed = False
        self.promising = _implements(role, Role, "next_send_tick")
        self._early: list[tuple[str, bytes]] = []  # data before the roster is known (go 0)
        self._grant_pub = _publisher(session, self.prefix + control.GRANT + role.name)
        self._relay_pub = _publisher(session, self.prefix + control.RELAYED + role.name)
        self._digest_pub = _publisher(session, self.prefix + control.TICK + role.name)
        self._delay: dict[str, int] = {}  # per sender: least delay of its messages to this role, ticks
        self._unsent: list[Sent] = []  # published since the last grant for every role (not in ``_targeted`` mode)
        self._granted = -1  # tick of the last grant sent
        self._undigested: list[Sent] = []  # published since the last digest (for the conductor and the recorder)
        self._digested = -1  # tick of the last digest sent
        # Grants per receiver (decided at go 0: a role that promises and may not end the run):
        self._targeted = False
        self._to_me = len(self.prefix) + len(to_me)
        self._to_pubs: dict[str, zenoh.Publisher] = {}
        self._granted_to: dict[str, int] = {}  # per receiver: the tick of its last grant
        self._need_told: dict[str, int] = {}  # per role that may end the run: the last need we told it
        self._deferred: dict[str, list[Sent]] = {}  # per receiver: messages held until its grant is due
        self._promise_floor = 0  # the least promise given to any receiver (``_grants_due`` decides from then on)
        self._sent_log: list[Sent] = []  # published since the oldest grant some receiver has not had
        self._log_base = 0  # number of messages published before ``_sent_log[0]``
        self._since: dict[str, int] = {}  # per receiver: number of messages published before its last grant
        self._news: set[str] = set()  # receivers of messages published since their last grant
        self._told: dict[str, int] = {}  # per receiver: the first tick it may need to hear from us about
        self._told_on: dict[tuple[str, str], int] = {}  # (receiver, its subscription): the same, where later
        self._told_on_max: dict[str, int] = {}  # per receiver: the largest of its ``_told_on`` promises
        self._triggers: dict[str, tuple[str, ...]] = {}  # receiver's expression -> our subscriptions it hangs on
        self._trigger_matchers: dict[tuple[str, ...], KeyMatcher] = {}
        self._peer_subs: dict[str, tuple[str, ...]] = {}
        self._routing: Routing | None = None

    def _report(self, tick: int, full_key: str, raw: bytes, reason: str, detail: str) -> None:
        self.reports += 1
        self.put_control(control.REJECTED, control.Rejected(tick, full_key, raw, reason, detail))

    def on_data(self, key: str, payload: bytes) -> None:
        inbound = self.inbox.inbound
        if inbound.roster:
            inbound.offer(key, payload)
        elif len(self._early) < MAX_HELD:
            self._early.append((key, payload))
        else:
            inbound.reject(key, payload, "overflow", f"more than {MAX_HELD} payloads before the run started")

    def on_roster(self) -> None:
        inbound = self.inbox.inbound
        inbound.roster = frozenset(name for name, _ in self.roster)
        for key, payload in self._early:
            inbound.offer(key, payload)
        self._early.clear()
        min_delay = getattr(self.links, "min_delay", None)
        for name, subs in self.roster:
            if name == self.name:
                continue
            self._peer_subs[name] = subs
            self._told[name] = 0
            if not self.subscriptions:  # nothing can be delivered to this role: no sender to wait for
                self._delay[name] = NEVER
            else:
                self._delay[name] = max(1, int(min_delay(name, self.name))) if min_delay else 1
        self._routing = Routing(dict(self.roster))
        self._targeted = self.promising and not self.relay
        self._granted_to = dict.fromkeys(self._peer_subs, -1)
        self._since = dict.fromkeys(self._peer_subs, 0)

    def announce(self, announcements: Sequence[Any]) -> None:
        self.inbox.inbound.announce(announcements)

    def take_grant(self, name: str, grant: control.Done) -> bool:
        """A grant, then the messages it carries (announced in it; only in a mesh: :attr:`carry_data`)."""
        if grant.payloads and not self.carry_data:
            self.grant_rejections += 1
            return False
        if not super().take_grant(name, grant):
            return False
        for key, raw in grant.payloads:
            self.on_data(key, raw)
        return True

    def is_ready(self) -> bool:
        return self.inbox.inbound.ready

    def missing(self) -> list[tuple[str, str, int]]:
        return self.inbox.inbound.missing()

    def horizon(self) -> float:
        """The last tick this role may run now: no message it has not seen announced can be delivered
        to it at or before that tick, and no role that may end the run has ended it before."""
        h = self.end_tick
        for name, known in self.known.items():
            f = max(known + 1, self.promised[name]) + self._delay[name] - 1
            if name in self.finishers and known + 1 < f:
                f = known + 1
            if f < h:
                h = f
        if self.window and self.recorder_ack + self.window < h:
            h = self.recorder_ack + self.window
        return h

    def waiting_at(self) -> float:
        return self.ticks

    def _idle(self, deadline: float) -> None:
        # Nothing arrived for a while: bring the conductor's view up to every tick granted, so that a hang's
        # report names the role that is late, not one whose digest was merely not due yet.
        if self.started and not self.closed and self._digested < self.ticks - 1:
            with contextlib.suppress(zenoh.ZError):
                self._put_digest(self.ticks - 1, False)
        super()._idle(deadline)

    def _advance(self) -> bool:
        progressed = False
        while not self.closed and self.ticks <= self.horizon() and self.inbox.inbound.ready:
            self.execute(control.Go(self.ticks, ()))
            progressed = True
        if self.closed:
            return progressed
        if self._news and self.may_finish and self._targeted and self.ticks <= self.end_tick:
            # It cannot run further: whoever it holds messages for gets them now (it may be what we wait for).
            self._grant(self.ticks - 1, bool(self.role.finished), flush=True)
        if self.ticks > self.end_tick:
            progressed |= self._finish_run()
        elif self._digested < self.ticks - 1 and self.window and self.ticks > self.recorder_ack + self.window:
            # Held by the recorder's window, which waits for every role's digest: give ours (a skipped one).
            self._catch_up(bool(self.role.finished))
        return progressed

    def _finish_run(self) -> bool:
        """After the last tick: send the last grant, then close once every role's last grant is in."""
        end = self.end_tick
        if self.aborted_at is not None:
            self.flush_grant()  # a promising role may have skipped its last grants: the recorder needs them
            self.closed = True  # aborted: ticks before the abort are run; nothing more to wait for
            return True
        if self._granted < end or self._digested < end:
            self._catch_up(bool(self.role.finished))
        if all(k >= end for k in self.known.values()) and self.inbox.inbound.ready:
            self.closed = True
            return True
        return False

    def execute(self, go: control.Go) -> None:
        """Run tick ``go.tick`` (or, for a stop, close)."""
        if go.stop:
            self.closed = True
            return
        tick = go.tick
        try:
            inbox = self.inbox.take(tick)
            c0 = time.thread_time()
            outputs = self.role.on_tick(tick, inbox)
            self.tick_cpu_s += time.thread_time() - c0
            sent = self.outbox.publish(tick, outputs)
            if sent and self.promising:
                self._check_promises(tick, sent)
        except Exception as exc:  # the role's bug ends the run with a report naming it
            self.flush_grant()  # first: ticks < ``tick`` ran, and the recorder logs them once granted
            self.put_control(control.FAIL, control.Fail(tick, f"{type(exc).__name__}: {exc}", traceback.format_exc()))
            self.failed = True
            self.closed = True
            # The others' messages of this tick (and later) could never be announced to this role: like an
            # abort at ``tick``, they are not counted as unannounced.
            self.aborted_at = tick
            return
        self._undigested.extend(sent)
        if not self._targeted:
            self._unsent.extend(sent)
        elif sent:
            assert self._routing is not None
            self._sent_log += sent
            for s in sent:
                self._news.update(self._receivers_of(s.envelope.key))
        self.ticks = tick + 1
        finished = bool(self.role.finished)
        if finished and tick < self.fin_at:
            self.fin_at = tick
        last = finished or tick >= self.end_tick
        # A role that may end the run grants each tick to every role, unless it grants per receiver: then to each
        # receiver from the tick that receiver needs on (``need``), or with news for it.
        force = last or (self.may_finish and not self._targeted)
        self._grant(tick, finished, force=force, digest=last, sent=sent)

    def _send_all(self, sent: Sequence[Sent]) -> None:
        """Put each message on its key for the roles that subscribe to it; a log-only one (no role does) is not
        put at all: the recorder gets them all from the next digest. (Grants announce log-only messages too: a
        relayed run's conductor counts what the recorder must log from the grants.)"""
        for s in sent:
            if self._receivers_of(s.envelope.key):
                self.put(s.envelope.key, s.raw)

    def _send(self, sent: Sequence[Sent], grants: dict[str, control.Done]) -> None:
        """Per receiver: this tick's messages (as :meth:`_send_all`) and its grant, if due. The messages only that
        receiver subscribes to ride in its grant (:attr:`carry_data`): one put and one wake-up for them all.
        A role that may end the run holds a receiver's messages (those only it subscribes to) while that
        receiver's grant is not due — before the tick it needs (:attr:`control.Done.need`): it could not run
        their ticks before the grant anyway, and it wakes once for the batch instead of once per message."""
        if not (sent or grants):
            return
        batches: dict[str, list[Sent]] = {}
        for s in sent:
            receivers = self._receivers_of(s.envelope.key)
            if len(receivers) == 1:
                batches.setdefault(receivers[0], []).append(s)
            elif receivers:
                self.put(s.envelope.key, s.raw)
        for name, batch in batches.items():
            if name not in grants:  # (only a role that may end the run skips a receiver it has news for)
                self._deferred.setdefault(name, []).extend(batch)
        carry = self.carry_data
        for name, grant in grants.items():
            batch = self._deferred.pop(name, []) + batches.get(name, [])
            if batch and carry:
                grant = replace(grant, payloads=tuple((s.envelope.key, s.raw) for s in batch))
            else:
                self._send_all(batch)
            self._put_to(name, control.encode(grant))

    def _receivers_of(self, key: str) -> tuple[str, ...]:
        """The roles that take what this role publishes on ``key`` (cached by :meth:`Routing.receivers`)."""
        assert self._routing is not None
        return self._routing.receivers(self.name, key)

    def _check_promises(self, tick: int, sent: list[Sent]) -> None:
        assert self._routing is not None
        for s in sent:
            key = s.envelope.key
            for receiver in self._receivers_of(key):
                promised = self._told.get(receiver, 0)
                if tick >= max(promised, self._told_on_max.get(receiver, 0)):
                    continue  # no promise to this receiver reaches beyond this tick
                for expr in self._peer_subs[receiver]:
                    on = self._told_on.get((receiver, expr), 0)
                    if on > promised and matches(expr, key):
                        promised = on
                if tick < promised:
                    raise PublishError(f"{self.name} published on {key!r} at tick {tick}, before the "
                                       f"tick {promised} it promised {receiver}")

    def _trigger_exprs(self, expr: str) -> tuple[str, ...]:
        triggers = self._triggers.get(expr)
        if triggers is None:
            triggers = self._triggers[expr] = tuple(sorted(set(self.role.send_triggers(expr))))
        return triggers

    def earliest_delivery(self, exprs: tuple[str, ...]) -> int:
        """The first tick at which a message on one of our subscriptions ``exprs`` could still be delivered to
        us: one already scheduled (announced, fated), or one a sender has not announced yet — sent no earlier
        than the tick after its last grant and than its promise on those subscriptions, and delivered no
        earlier than its link's least delay after that. (Asked right after a tick: every announced message is in.)"""
        matcher = self._trigger_matchers.get(exprs)
        if matcher is None:
            matcher = self._trigger_matchers[exprs] = KeyMatcher(exprs)
        first = self.inbox.first_pending(matcher)
        for name, known in self.known.items():
            least, on = self.promised[name], self.promised_on.get(name, {})
            p = min(max(least, on.get(e, 0)) for e in exprs)
            first = min(first, max(known + 1, p) + self._delay[name])
        return first

    def _promises(self, tick: int) -> dict[str, tuple[int, dict[str, int]]]:
        """Per receiver: the first tick we may publish on any of its subscriptions, and on those of its
        subscriptions where that is later. A promise that hangs on inputs (:meth:`Role.send_triggers`) holds
        until the first tick such an input could be delivered."""
        out = {}
        earliest: dict[tuple[str, ...], int] = {}
        for name, subs in self._peer_subs.items():
            per: dict[str, int] = {}
            for expr in subs:
                p = int(self.role.next_send_tick(expr, tick))
                if p > tick + 1:
                    triggers = self._trigger_exprs(expr)
                    if triggers:
                        first = earliest.get(triggers)
                        if first is None:
                            first = earliest[triggers] = self.earliest_delivery(triggers)
                        p = min(p, first)
                per[expr] = max(tick + 1, p)
            least = min(per.values(), default=NEVER)
            out[name] = (least, {expr: p for expr, p in per.items() if p > least})
        return out

    def _grant(self, tick: int, finished: bool, force: bool = False, digest: bool = False,
               sent: Sequence[Sent] = (), flush: bool = False) -> None:  # fmt: skip
        """Put the messages ``sent`` at ``tick`` (:meth:`_send`), then tell the other roles that ticks ``≤ tick``
        are done, unless no receiver could use it: a role that promised silence beyond the next tick to every
        receiver skips grants until a promise would run out (or ``_GRANT_EVERY`` ticks passed). ``digest``:
        also digest now for the conductor and the recorder."""
        if self._targeted:
            self._send(sent, self._grants_due(tick, finished, force, flush))
        else:
            self._send_all(sent)
            self._grant_all(tick, finished, force)
        if digest or tick - self._digested >= control.DIGEST_EVERY:
            self._put_digest(tick, finished)

    def _grant_all(self, tick: int, finished: bool, force: bool) -> None:
        """One grant for every other role (a role that may end the run, or promises nothing), or none while every
        receiver's promise holds."""
        told: list[tuple[str, int]] = []
        told_on: list[tuple[str, str, int]] = []
        if self.promising:
            promises = self._promises(tick)
            skip = not force and tick - self._granted < _GRANT_EVERY
            if skip and not any(self._tells_more(name, p, on) for name, (p, on) in promises.items()):
                return
            for name, (p, on) in promises.items():
                self._record_promise(name, p, on)
                if p > tick + 1:
                    told.append((name, p))
                told_on += ((name, expr, pe) for expr, pe in on.items())
        self._put_grant(tick, finished, tuple(told), tuple(told_on))

    def _record_promise(self, name: str, least: int, on: dict[str, int]) -> None:
        """A promise given to ``name``. Once given it holds (a later, smaller one does not lift it): the check of
        our publications uses the largest."""
        self._told[name] = max(self._told[name], least)
        for expr, pe in on.items():
            self._told_on[(name, expr)] = max(self._told_on.get((name, expr), 0), pe)
            self._told_on_max[name] = max(self._told_on_max.get(name, 0), pe)

    def _put_grant(self, tick: int, finished: bool, told: tuple[tuple[str, int], ...] = (),
                   told_on: tuple[tuple[str, str, int], ...] = ()) -> None:  # fmt: skip
        """Send the grant of ``tick`` to the other roles: what was published since the last one, and the promises
        given."""
        unsent, self._unsent = self._unsent, []
        grant = control.encode(control.Done(tick, tuple(announce(unsent)), finished, told, told_on))
        (self._relay_pub if self.relay else self._grant_pub).put(grant)
        self._granted = tick

    def _grants_due(self, tick: int, finished: bool, force: bool, flush: bool = False) -> dict[str, control.Done]:
        """A promising role's grant of ``tick``, for each receiver that can use it: one with news
        (messages on its keys since its last grant), one this grant's promise lets run further, one that had none
        for ``_GRANT_EVERY`` ticks (all of them if ``force``). A receiver it skips keeps the promise it has, which
        still holds: what it may run is what it would run with the grant. The caller sends them.

        A role that may end the run (whose every tick its receivers need) grants a receiver that told it the tick
        it needs (:attr:`control.Done.need`) from that tick on: each tick if it has no news for it, with news every
        ``_NEWS_BATCH`` ticks and whenever ``flush`` (it cannot run further: :meth:`_advance`).

        Nothing to decide (and its promises are not even asked) while it has no news, every promise it gave holds
        beyond the next tick, no receiver's grant is due by time, and no receiver needs its every tick yet: a
        promise it could give now would only extend one that still holds, and it gives that one when the first
        of them runs out."""
        if not (force or flush or self._news or tick + 1 >= self._promise_floor or tick - self._granted >= _GRANT_EVERY
                or (self.may_finish and tick >= min(self._needs.values(), default=0))):
            return {}
        promises = self._promises(tick)
        chosen = []
        for name, (p, on) in promises.items():
            waited = tick - self._granted_to[name]
            if waited <= 0:
                continue
            if self.may_finish and name in self._needs:
                # Its receivers run no further than its grant's tick + 1 whatever it promises: a promise tells them
                # something only where it reaches beyond that (what their own promises may hang on).
                due = tick >= self._needs[name] and (flush or waited >= _NEWS_BATCH or name not in self._news)
                if not (force or due or waited >= _GRANT_EVERY or self._tells_more(name, p, on, tick + 1)):
                    continue
            elif not (force or name in self._news or waited >= _GRANT_EVERY or self._tells_more(name, p, on)):
                continue
            self._record_promise(name, p, on)
            chosen.append(name)
        # What a role that may end the run must grant us, and when: the tick before the first one at which we may
        # publish anything (each promise given holds: the least of them), told again whenever it moves.
        self._promise_floor = min(self._told.values(), default=NEVER)
        need = max(0, self._promise_floor - 1) if self.finishers else 0
        for name in self.finishers:
            if self._need_told.get(name) != need and self._granted_to[name] < tick and name not in chosen:
                chosen.append(name)
        due = {}
        for name in chosen:
            p, on = promises[name]
            told = ((name, p),) if p > tick + 1 else ()
            told_on = tuple((name, e, pe) for e, pe in on.items())
            due[name] = self._grant_to(name, tick, finished, told, told_on, need if name in self.finishers else 0)
        self._granted = min(self._granted_to.values(), default=tick)
        self._trim_sent_log()
        return due

    def _grant_to(self, name: str, tick: int, finished: bool, told: tuple[tuple[str, int], ...],
                  told_on: tuple[tuple[str, str, int], ...], need: int = 0) -> control.Done:  # fmt: skip
        """One receiver's grant: the announcements of what was published on its keys since its last one; ``need``
        for a role that may end the run (:attr:`control.Done.need`)."""
        receivers = self._receivers_of
        news = [s for s in self._sent_log[self._since[name] - self._log_base:] if name in receivers(s.envelope.key)]
        grant = control.Done(tick, tuple(announce(news)), finished, told, told_on, need=need)
        if need:
            self._need_told[name] = need
        self._granted_to[name] = tick
        self._since[name] = self._log_base + len(self._sent_log)
        self._news.discard(name)
        return grant

    def _put_to(self, name: str, grant: bytes) -> None:
        """A grant for ``name`` alone (wire bytes), on its own key ``@clock/to/<name>/<us>``."""
        pub = self._to_pubs.get(name)
        if pub is None:
            pub = self._to_pubs[name] = _publisher(
                self.session, self.prefix + control.TO + control.chunk_of(name) + "/" + self.name)
        pub.put(grant)

    def _trim_sent_log(self) -> None:
        drop = min(self._since.values(), default=self._log_base + len(self._sent_log)) - self._log_base
        if drop >= 64 or (drop and drop == len(self._sent_log)):
            del self._sent_log[:drop]
            self._log_base += drop

    def _put_digest(self, tick: int, finished: bool) -> None:
        """To the conductor and the recorder: ticks ``≤ tick`` done, and everything published since the last
        digest (the log needs every announcement; none of them waits for this)."""
        undigested, self._undigested = self._undigested, []
        payloads = tuple((s.envelope.key, s.raw) for s in undigested)
        self._digest_pub.put(control.encode(control.Done(tick, tuple(announce(undigested)), finished,
                                                         payloads=payloads)))
        self._digested = tick

    def _catch_up(self, finished: bool) -> None:
        """Grant and digest every tick run that was not yet (a skipped grant, a digest not yet due)."""
        last = self.ticks - 1
        if self._granted < last:
            self._grant(last, finished, force=True, digest=True)
        elif self._digested < last:
            self._put_digest(last, finished)

    def flush_grant(self) -> None:
        """Grant every tick run, announcing what was published since the last grant — the last word of a
        role that fails: a promising role skips grants, and without this the recorder (which logs tick t once
        every role has granted it) would end the log at the failing role's last grant, ticks before the
        failure. It promises nothing: the run is ending."""
        if self.started:
            with contextlib.suppress(zenoh.ZError):
                if self._targeted:
                    last = self.ticks - 1
                    late = {name: self._grant_to(name, last, False, (), ())
                            for name, granted in self._granted_to.items() if granted < last}  # fmt: skip
                    self._send((), late)
                    self._granted = min(self._granted_to.values(), default=last)
                elif self._granted < self.ticks - 1:
                    self._put_grant(self.ticks - 1, False)
                if self._digested < self.ticks - 1:
                    self._put_digest(self.ticks - 1, False)

    def _tells_more(self, name: str, least: int, on: dict[str, int], beyond: int = 0) -> bool:
        """Would this promise to ``name`` let it run further than the ones it already has? (Only where it reaches
        beyond tick ``beyond``.)"""
        told = self._told[name]
        if least > told and least > beyond:
            return True
        return any(p > max(told, beyond, self._told_on.get((name, expr), 0)) for expr, p in on.items())

    def bye(self) -> control.Bye:
        """Close the role and build the farewell (summary and counts)."""
        try:
            summary = self.role.summary()
        except Exception as exc:
            summary = {"error": f"summary: {type(exc).__name__}: {exc}"}
        stopped_early = self.aborted_at is not None or self.failed or not self.closed
        self.inbox.inbound.finish(self.aborted_at, self.known if stopped_early else None)
        rejections = tuple((k, r, n) for (k, r), n in sorted(self.inbox.inbound.rejections.items()))
        if self.control_rejections:
            rejections += (("_clock/go", "control", self.control_rejections),)
        if self.grant_rejections:
            rejections += ((control.GRANT.rstrip("/"), "control", self.grant_rejections),)
        links = tuple((s, tuple(c.as_list())) for s, c in sorted(self.inbox.counts.items()))
        return control.Bye(self.ticks, summary, rejections, links, self.reports, *self.ticking_usage(), self.tick_cpu_s)


class ZenohRecorderRunner(_Participant):
    """Logs every message of the run with its fates, in canonical order, off the run's critical path.

    It follows the roles' grants (their announcements) and records the messages of tick t once every
    role has granted t (so an aborted run's log ends exactly before the abort); it acknowledges what it
    recorded every ``window // 4`` ticks, and no role runs more than ``window`` ticks beyond that.
    """

    kind = "recorder"

    def __init__(
        self,
        session: zenoh.Session,
        run_id: str,
        recorder: Recorder,
        links: LinkModel,
        timeouts: Timeouts = DEFAULT_TIMEOUTS,
        index: int = -1,
        parent_pid: int | None = None,
    ):
        # No data key: every message reaches it in its sender's digests (``_clock/tick/<name>``); the rejection
        # reports come on ``_clock/rejected/<name>``.
        keys = ((_LOGGED, control.TICK + "**"), (_LOGGED, control.REJECTED + "**"))
        super().__init__(session, run_id, control.RECORDER, [], timeouts, index, parent_pid, keys)
        self.recorder = recorder
        self.links = links
        self.inbound = Inbound(run_id, control.RECORDER, ["**"], self._resolved)
        self.routing: Routing | None = None
        self._batch: list[tuple[Envelope, bytes]] = []
        self.reports: dict[str, int] = {}
        self.finish: control.Finish | None = None
        self.recorded = 0
        self.recorded_upto = -1  # every message of ticks ≤ this is recorded
        self._acked = -1
        self._abort_deadline = math.inf

    def _resolved(self, env: Envelope, raw: bytes, _prepared: object) -> None:
        self._batch.append((env, raw))

    def on_data(self, key: str, payload: bytes) -> None:
        """Never called: the recorder subscribes to no data key (the messages come in the digests)."""

    def on_control_sample(self, key: str, payload: bytes) -> None:
        if key.startswith(control.TICK):
            self.on_grant(key[len(control.TICK):], payload)
            return
        if not key.startswith(control.REJECTED):
            return
        receiver = key[len(control.REJECTED):]
        try:
            r = control.decode_rejected(payload)
        except DecodeError:
            self.control_rejections += 1
            return
        self.reports[receiver] = self.reports.get(receiver, 0) + 1
        self.recorder.record_rejected(receiver, r.tick, r.full_key, r.raw, r.reason, r.detail)

    def on_finish(self, finish: control.Finish) -> None:
        self.finish = finish

    def take_grant(self, name: str, grant: control.Done) -> bool:
        """A role's digest: its announcements, then the bytes of the messages they announce."""
        if not super().take_grant(name, grant):
            return False
        for key, raw in grant.payloads:
            self.inbound.offer(key, raw)
        return True

    def on_roster(self) -> None:
        self.routing = Routing(dict(self.roster))
        self.inbound.roster = frozenset(self.routing.roles)
        self.finishers = frozenset()  # the recorder waits for no role's ticks but to record them

    def on_batch(self, go: control.Go) -> None:
        """The recorder reads the grants themselves (``**``), not the conductor's relay."""

    def on_go(self, go: control.Go) -> None:
        super().on_go(go)
        if self.aborted_at is not None and self._abort_deadline == math.inf:
            self._abort_deadline = time.monotonic() + self.timeouts.shutdown_s

    def announce(self, announcements: Sequence[Any]) -> None:
        self.inbound.announce(announcements)

    def missing(self) -> list[tuple[str, str, int]]:
        return self.inbound.missing()

    def _idle(self, deadline: float) -> None:
        if self.aborted_at is not None and time.monotonic() > self._abort_deadline:
            self.closed = True  # what could be resolved of an aborted run is recorded
            self.stopping = control.Go(self.aborted_at, (), stop=True, abort="?")
            return
        super()._idle(deadline)

    def _advance(self) -> bool:
        if self.routing is None:
            return False
        committed = min(self.known.values(), default=-1)
        upto = min(committed, self.end_tick)
        progressed = False
        if upto > self.recorded_upto and self.inbound.ready:
            self._record(int(upto))
            progressed = True
        if self.recorded_upto >= self.end_tick:
            if self._acked < self.recorded_upto:
                self._ack()
            self.stopping = control.Go(self.recorded_upto + 1, (), stop=True)
            self.closed = True
        return progressed

    def _record(self, upto: int) -> None:
        batch = [item for item in self._batch if item[0].tick <= upto]
        if len(batch) < len(self._batch):
            self._batch = [item for item in self._batch if item[0].tick > upto]
        else:
            self._batch = []
        batch.sort(key=lambda item: (item[0].tick, item[0].sender, item[0].key, item[0].seq))
        assert self.routing is not None
        for env, raw in batch:
            self.recorder.record_sent(env, raw, fates_for(self.links, self.routing, env))
        self.recorded += len(batch)
        self.recorded_upto = upto
        if upto - self._acked >= max(1, self.window // 4):
            self._ack()

    def _ack(self) -> None:
        self._done_pub.put(control.encode(control.Done(self.recorded_upto, ())))
        self._acked = self.recorded_upto

    def wait_finish(self) -> None:
        """After the stop: wait for the conductor's finish and every announced rejection report."""
        deadline = time.monotonic() + self.timeouts.shutdown_s
        while time.monotonic() < deadline:
            if self.finish is not None and all(
                self.reports.get(name, 0) >= n for name, n in self.finish.reports.items()
            ):
                return
            try:
                source, key, payload = self.q.get(timeout=0.05)
            except queue.Empty:
                continue
            if source >= 0 or source == _FINISH:
                self._dispatch(source, key, payload)

    def serve(self) -> None:
        super().serve()  # returns once the last tick is recorded
        if self.stopping is not None:
            self.wait_finish()

    def bye(self) -> control.Bye:
        discard = self.aborted_at if self.aborted_at is not None else None
        self.inbound.finish(discard, self.known if discard is not None else None)
        rejections = tuple((k, r, n) for (k, r), n in sorted(self.inbound.rejections.items()))
        if self.control_rejections:
            rejections += (("_clock", "control", self.control_rejections),)
        return control.Bye(0, {"recorded": self.recorded, "recorded_upto": self.recorded_upto}, rejections, (), 0,
                           *self.ticking_usage())


def _farewell(runner: ZenohRoleRunner | ZenohRecorderRunner, close: Callable[[], None], failed: str) -> None:
    if failed:
        runner.flush_grant()
        tick = int(runner.waiting_at()) if runner.started else 0
        with contextlib.suppress(zenoh.ZError):
            runner.put_control(control.FAIL, control.Fail(tick, failed))
    bye = runner.bye()
    try:
        close()
    except Exception as exc:  # a close bug is reported, the farewell still goes out
        bye.summary["close_error"] = f"{type(exc).__name__}: {exc}"
    with contextlib.suppress(zenoh.ZError):
        runner.put_control(control.BYE, bye)
    runner.close_entities()  # the liveliness token goes after the bye


def _serve(runner: Any, close: Callable[[], None]) -> str:
    """Serve a participant until the run stops, then say goodbye and ``close``; the reason it gave up, or ""."""
    failed = ""
    try:
        runner.serve()
    except ParticipantAbortError as exc:
        failed = str(exc)
    finally:
        _farewell(runner, close, failed)
    return failed


def serve_role(
    session: zenoh.Session,
    run_id: str,
    role: Role,
    links: LinkModel,
    timeouts: Timeouts = DEFAULT_TIMEOUTS,
    index: int = -1,
    parent_pid: int | None = None,
    mesh_peers: int = 0,
) -> int:
    """Run ``role`` until the run stops; close it; return 0 (clean) or 1 (gave up or failed).

    ``mesh_peers``: the other role processes its session connects to directly (:attr:`_Participant.mesh_peers`).
    """
    runner = ZenohRoleRunner(session, run_id, role, links, timeouts, index, parent_pid)
    runner.mesh_peers = mesh_peers
    return 1 if _serve(runner, role.close) or runner.failed else 0


def serve_recorder(
    session: zenoh.Session,
    run_id: str,
    recorder: Recorder,
    links: LinkModel,
    timeouts: Timeouts = DEFAULT_TIMEOUTS,
    index: int = -1,
    parent_pid: int | None = None,
    mesh_peers: int = 0,
) -> int:
    """Record the run until the conductor's finish; close the recorder; return 0 or 1 (``mesh_peers``: as
    :func:`serve_role`'s)."""
    runner = ZenohRecorderRunner(session, run_id, recorder, links, timeouts, index, parent_pid)
    runner.mesh_peers = mesh_peers
    # Its main thread records in long stretches while Zenoh's threads wait for the GIL to hand it samples:
    # with Python's 5 ms switch interval its socket backs up and, congestion control being BLOCK, the
    # router stalls everyone's traffic. A short interval lets the samples in.
    sys.setswitchinterval(RECORDER_SWITCH_S)
    return 1 if _serve(runner, recorder.close) else 0
