# SPDX-License-Identifier: Apache-2.0
"""One role (or the recorder) in its own process, in lockstep over Zenoh.

The participant's loop, per tick ``t``: wait for ``_clock/go`` with tick ``t`` from the conductor;
announce its watermarks to the :class:`~coloco.bus.scheduler.Inbound` and wait until every
announced message on the role's keys is in (:attr:`Inbound.ready`); hand the role its inbox;
publish what it returns on ``coloco/<run_id>/<key>``, then ``_clock/done/<name>`` with the tick's
announcements. Zenoh callbacks only put ``(source, key, bytes)`` on a queue; all state lives in
the main thread, so arrival order never matters and nothing needs a lock.

The recorder participant subscribes to ``coloco/<run_id>/**``, resolves every announced message
the same way, computes every receiver's fate with the same pure link model and records each tick's
messages in canonical order; it lags the roles by at most ``recorder_lag`` ticks (the conductor
waits for its acknowledgements), so its backlog is bounded and its log complete at the end.
"""

from __future__ import annotations

import contextlib
import os
import queue
import time
import traceback
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import zenoh

from coloco.bus import control
from coloco.bus.envelope import DecodeError, Envelope
from coloco.bus.keyexpr import KeyMatcher
from coloco.bus.role import LinkModel, Recorder, Role
from coloco.bus.scheduler import MAX_HELD, Inbound, Outbox, RoleInbox, Routing, announce, fates_for

_GO = -1  # queue source ids besides data-subscription indices
_FINISH = -2
_HUB_GONE = -3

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
    """

    startup_s: float = 60.0
    tick_s: float = 10.0
    shutdown_s: float = 10.0
    kill_grace_s: float = 2.0
    run_s: float | None = None


#: The defaults, as a module-level value (usable as a parameter default).
DEFAULT_TIMEOUTS = Timeouts()


class ParticipantAbortError(Exception):
    """The participant gives up (hub gone, parent gone, timeout); the message says why."""


def _publisher(session: zenoh.Session, key: str) -> zenoh.Publisher:
    # BLOCK: the lockstep protocol relies on every message arriving; never drop under load.
    # express: send at once, do not wait to batch (one tick's messages are few and small).
    return session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK, express=True)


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
    ):
        self.session = session
        self.run_id = run_id
        self.name = name
        self.prefix = f"coloco/{run_id}/"
        self.timeouts = timeouts
        self.index = index
        self.parent_pid = parent_pid
        self.subscriptions = tuple(subscriptions)
        self.matcher = KeyMatcher(self.subscriptions)
        self.q: queue.SimpleQueue[tuple[int, str, bytes]] = queue.SimpleQueue()
        self.gos: deque[control.Go] = deque()
        self.current: control.Go | None = None
        self.stopping: control.Go | None = None
        self.closed = False
        self.control_rejections = 0
        self.aborted_at: int | None = None  # the tick an aborted run stopped at
        self._next_go = 0  # tick of the next go to accept
        self._stop_queued = False
        self._entities: list[Any] = []
        self._pubs: dict[str, zenoh.Publisher] = {}
        remote = zenoh.Locality.REMOTE
        for i, expr in enumerate(self.subscriptions):
            self._entities.append(
                session.declare_subscriber(self.prefix + expr, partial(self._on_sample, i), allowed_origin=remote)
            )
        self._entities.append(session.declare_subscriber(self.prefix + control.GO, partial(self._on_sample, _GO)))
        self._entities.append(
            session.declare_subscriber(self.prefix + control.FINISH, partial(self._on_sample, _FINISH))
        )
        liveliness = session.liveliness()
        self._entities.append(
            liveliness.declare_subscriber(self.prefix + control.ALIVE + control.CONDUCTOR, self._on_hub)
        )
        self._entities.append(liveliness.declare_token(self.prefix + control.ALIVE + name))
        self._done_pub = _publisher(session, self.prefix + control.DONE + name)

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
        """Join, then follow the conductor until the run stops. Raises ParticipantAbortError on give-up."""
        hello = control.Hello(self.index, os.getpid(), self.kind, self.subscriptions)
        next_hello = 0.0
        started = False
        deadline = time.monotonic() + self.timeouts.startup_s + self.timeouts.shutdown_s
        while not self.closed:
            now = time.monotonic()
            if not started:
                if now >= next_hello:  # repeated: a hello can precede the hub's interest in it
                    self.put_control(control.HELLO, hello)
                    next_hello = now + 0.05
                wait = min(0.05, max(0.0, deadline - now))
            else:
                wait = _IDLE_CHECK_S
            try:
                source, key, payload = self.q.get(timeout=wait)
            except queue.Empty:
                self._idle(deadline)
                continue
            self._dispatch(source, key, payload)
            progressed = self._advance()
            if progressed:
                started = True
                deadline = time.monotonic() + self._patience()

    def _patience(self) -> float:
        return self.timeouts.tick_s + self.timeouts.shutdown_s

    def _idle(self, deadline: float) -> None:
        if self.parent_pid is not None and os.getppid() != self.parent_pid:
            raise ParticipantAbortError("the launcher process is gone")
        if time.monotonic() > deadline:
            if self.current is not None:
                missing = ", ".join(f"{s} {k!r} seq {q}" for s, k, q in self.missing())
                raise ParticipantAbortError(f"tick {self.current.tick}: announced messages never arrived ({missing})")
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
            if go.stop:
                if not self._stop_queued:  # an abort may be repeated for late joiners
                    self._stop_queued = True
                    self.gos.append(go)
                    if go.abort:
                        self.aborted_at = go.tick
            elif go.tick == self._next_go and not self._stop_queued:
                self._next_go += 1
                self.gos.append(go)
            else:  # a repeated or out-of-sequence go (not from this run's conductor)
                self.control_rejections += 1
        elif source == _FINISH:
            try:
                self.on_finish(control.decode_finish(payload))
            except DecodeError:
                self.control_rejections += 1
        elif source == _HUB_GONE:
            raise ParticipantAbortError("the conductor's liveliness token vanished")

    def _advance(self) -> bool:
        """Start and run every go whose messages are in; True if any go was taken up."""
        progressed = False
        while True:
            if self.current is None:
                if not self.gos:
                    return progressed
                self.current = self.gos.popleft()
                progressed = True
                self.start(self.current)
            if self.current.abort or self.is_ready():
                go, self.current = self.current, None
                self.execute(go)
                if self.closed:
                    return True
            else:
                return progressed

    # -- hooks -----------------------------------------------------------------------------------
    def on_data(self, key: str, payload: bytes) -> None:
        raise NotImplementedError

    def on_control_sample(self, key: str, payload: bytes) -> None:
        """A ``_…`` key seen through a wildcard data subscription (ignored by roles)."""

    def on_finish(self, finish: control.Finish) -> None:
        """The conductor's ``_clock/finish`` (only the recorder acts on it)."""

    def start(self, go: control.Go) -> None:
        raise NotImplementedError

    def is_ready(self) -> bool:
        raise NotImplementedError

    def missing(self) -> list[tuple[str, str, int]]:
        return []

    def execute(self, go: control.Go) -> None:
        raise NotImplementedError

    def close_entities(self) -> None:
        for entity in reversed(self._entities):
            with contextlib.suppress(zenoh.ZError):
                entity.undeclare()
        self._entities.clear()


class ZenohRoleRunner(_Participant):
    """Runs one :class:`~coloco.bus.role.Role` in lockstep over a Zenoh session."""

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
        self.reports = 0
        subs = list(role.subscriptions())
        super().__init__(session, run_id, role.name, subs, timeouts, index, parent_pid)
        self.inbox = RoleInbox(run_id, role.name, subs, links, self._report)
        self.outbox = Outbox(run_id, role.name, wall_clock)
        self.ticks = 0
        self.failed = False
        self._early: list[tuple[str, bytes]] = []  # data before the roster is known (go 0)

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

    def start(self, go: control.Go) -> None:
        inbound = self.inbox.inbound
        if go.roster and not inbound.roster:
            inbound.roster = frozenset(name for name, _ in go.roster)
            for key, payload in self._early:
                inbound.offer(key, payload)
            self._early.clear()
        inbound.announce(go.announcements)

    def is_ready(self) -> bool:
        return self.inbox.inbound.ready

    def missing(self) -> list[tuple[str, str, int]]:
        return self.inbox.inbound.missing()

    def execute(self, go: control.Go) -> None:
        if go.stop:
            self.closed = True
            return
        tick = go.tick
        try:
            outputs = self.role.on_tick(tick, self.inbox.take(tick))
            sent = self.outbox.publish(tick, outputs)
        except Exception as exc:  # the role's bug ends the run with a report naming it
            self.put_control(control.FAIL, control.Fail(tick, f"{type(exc).__name__}: {exc}", traceback.format_exc()))
            self.failed = True
            self.closed = True
            # The others' messages of this tick could only be announced by go tick + 1, which this
            # role will never take: like an abort at ``tick``, they are not counted as unannounced.
            self.aborted_at = tick
            return
        for s in sent:
            self.put(s.envelope.key, s.raw)
        self._done_pub.put(control.encode(control.Done(tick, tuple(announce(sent)), bool(self.role.finished))))
        self.ticks = tick + 1

    def bye(self) -> control.Bye:
        """Close the role and build the farewell (summary and counts)."""
        try:
            summary = self.role.summary()
        except Exception as exc:
            summary = {"error": f"summary: {type(exc).__name__}: {exc}"}
        self.inbox.inbound.finish(self.aborted_at)
        rejections = tuple((k, r, n) for (k, r), n in sorted(self.inbox.inbound.rejections.items()))
        if self.control_rejections:
            rejections += (("_clock/go", "control", self.control_rejections),)
        links = tuple((s, tuple(c.as_list())) for s, c in sorted(self.inbox.counts.items()))
        return control.Bye(self.ticks, summary, rejections, links, self.reports)


class ZenohRecorderRunner(_Participant):
    """Logs every message of the run with its fates, in canonical order, lagging the roles."""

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
        super().__init__(session, run_id, control.RECORDER, ["**"], timeouts, index, parent_pid)
        self.recorder = recorder
        self.links = links
        self.inbound = Inbound(run_id, control.RECORDER, ["**"], self._resolved)
        self.routing: Routing | None = None
        self._batch: list[tuple[Envelope, bytes]] = []
        self._early: list[tuple[str, bytes]] = []
        self.reports: dict[str, int] = {}
        self.finish: control.Finish | None = None
        self.recorded = 0

    def _resolved(self, env: Envelope, raw: bytes, _prepared: object) -> None:
        self._batch.append((env, raw))

    def on_data(self, key: str, payload: bytes) -> None:
        if self.routing is not None:
            self.inbound.offer(key, payload)
        elif len(self._early) < MAX_HELD:
            self._early.append((key, payload))
        else:
            self.inbound.reject(key, payload, "overflow", f"more than {MAX_HELD} payloads before the run started")

    def on_control_sample(self, key: str, payload: bytes) -> None:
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

    def start(self, go: control.Go) -> None:
        if go.roster and self.routing is None:
            self.routing = Routing(dict(go.roster))
            self.inbound.roster = frozenset(self.routing.roles)
            for key, payload in self._early:
                self.inbound.offer(key, payload)
            self._early.clear()
        self.inbound.announce(go.announcements)

    def is_ready(self) -> bool:
        return self.inbound.ready

    def missing(self) -> list[tuple[str, str, int]]:
        return self.inbound.missing()

    def execute(self, go: control.Go) -> None:
        batch, self._batch = self._batch, []
        batch.sort(key=lambda item: (item[0].tick, item[0].sender, item[0].key, item[0].seq))
        assert self.routing is not None or not batch
        for env, raw in batch:
            self.recorder.record_sent(env, raw, fates_for(self.links, self.routing, env))  # type: ignore[arg-type]
        self.recorded += len(batch)
        self._done_pub.put(control.encode(control.Done(go.tick, ())))
        if go.stop:
            self.stopping = go
            self.closed = True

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
        super().serve()  # returns once the stop is recorded
        if self.stopping is not None:
            self.wait_finish()

    def bye(self) -> control.Bye:
        self.inbound.finish(self.aborted_at)
        rejections = tuple((k, r, n) for (k, r), n in sorted(self.inbound.rejections.items()))
        if self.control_rejections:
            rejections += (("_clock", "control", self.control_rejections),)
        return control.Bye(0, {"recorded": self.recorded}, rejections, (), 0)


def _farewell(runner: ZenohRoleRunner | ZenohRecorderRunner, close: Callable[[], None], failed: str) -> None:
    if failed:
        tick = runner.current.tick if runner.current is not None else getattr(runner, "ticks", 0)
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
) -> int:
    """Run ``role`` until the run stops; close it; return 0 (clean) or 1 (gave up or failed)."""
    runner = ZenohRoleRunner(session, run_id, role, links, timeouts, index, parent_pid)
    return 1 if _serve(runner, role.close) or runner.failed else 0


def serve_recorder(
    session: zenoh.Session,
    run_id: str,
    recorder: Recorder,
    links: LinkModel,
    timeouts: Timeouts = DEFAULT_TIMEOUTS,
    index: int = -1,
    parent_pid: int | None = None,
) -> int:
    """Record the run until the conductor's finish; close the recorder; return 0 or 1."""
    runner = ZenohRecorderRunner(session, run_id, recorder, links, timeouts, index, parent_pid)
    return 1 if _serve(runner, recorder.close) else 0
