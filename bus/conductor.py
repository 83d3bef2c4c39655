# SPDX-License-Identifier: Apache-2.0
"""The run's conductor: runs in the hub process; starts the run, sees it end, detects failures.

It lives in the launcher's router-mode session: it is the process that must outlive the roles to
report their deaths. It is not on the run's critical path: roles wait only for each other's grants
(``_clock/tick/<role>``, peer to peer, :mod:`coloco.bus.zenoh_bus`). The conductor publishes go 0
with the roster (who subscribes to what, which roles may end the run, the tick limit, the recorder's
window), then reads every grant: the run's progress is the lowest tick every role has granted
(:attr:`Conductor.tick` is the next one). The run ends after the first tick at which a role reports
finished (or the tick limit) once every role has granted it; the conductor then says ``stop``.
Failures — a ``_clock/fail``, a vanished liveliness token, a dead process, no progress within
``tick_s``, Ctrl-C — end the run with a :class:`~coloco.bus.result.RunFailure` naming the role and
the tick ``T``; the abort go tells every participant ``T`` (roles finish the ticks before it, the
recorder logs exactly ticks ``0 … T − 1``). At a normal end it checks that the recorder logged every
message the roles announced.
"""

from __future__ import annotations

import contextlib
import dataclasses
import queue
import signal
import time
from array import array
from collections.abc import Callable, Collection
from dataclasses import dataclass
from typing import Any

import zenoh

from coloco.bus import control
from coloco.bus.envelope import DecodeError
from coloco.bus.keyexpr import KeyExprError, check_expr
from coloco.bus.result import INTERRUPTED, INTERRUPTED_AT_STARTUP, LinkCounts, RunFailure, RunResult
from coloco.bus.scheduler import check_role_name
from coloco.bus.zenoh_bus import DEFAULT_TIMEOUTS, EXPRESS, Timeouts, process_usage

_SAMPLE, _ALIVE, _DEAD, _EXIT, _ERROR, _INTERRUPT = range(6)

#: Default for ``recorder_lag``: a role runs at most this many ticks beyond the recorder's last
#: acknowledgement (the recorder acknowledges every quarter of it), so its backlog stays bounded
#: while nobody waits for it in a normal run.
DEFAULT_RECORDER_LAG = 1000

#: Runs of at most this many roles grant peer to peer; larger ones through the conductor's relay.
#: Peer to peer saves a hop per tick; a grant for every role is received by every other role (N²
#: receptions per tick against 2 N relayed), but the roles that promise (all of coloco's) grant each
#: receiver only when it can use it, mostly on the data message it needs anyway: peer to peer then
#: beats the relay at every size measured (chain-n16: 9.4 against 16.0 ms per tick; docs/BENCHMARKS.md).
DIRECT_MAX_ROLES = 64

#: The name :attr:`RunResult.usage` gives the launcher's process (the hub and this conductor).
LAUNCHER = "_launcher"

#: A relayed run passes on the grants it holds once no event is queued, or once it holds this many.
_RELAY_MAX = 64

#: How long a participant that seems gone (token vanished, process exited) may still have its
#: fail or bye in flight before the conductor decides, s.
_GRACE_S = 0.3


class _RunFailedError(Exception):
    def __init__(self, failure: RunFailure):
        super().__init__(str(failure))
        self.failure = failure


@dataclass
class _Member:
    name: str
    hello: control.Hello
    bye: control.Bye | None = None
    done: int = -1  # last tick granted (recorder: last tick acknowledged)
    gone: bool = False  # token vanished or process exited
    fin_at: int = -1  # the tick at which it reported finished (-1: never)


def describe_exit(code: int | None) -> str:
    if code is None:
        return "exited"
    if code < 0:
        try:
            return f"was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"was killed by signal {-code}"
    return f"exited with status {code}"


class Conductor:
    """Barrier and failure detector of one run; call :meth:`run` once.

    Args:
        session: the hub's (router-mode) session.
        run_id: the run.
        participants: how many participants must join (roles + the recorder, if any).
        max_ticks: tick limit.
        timeouts: wall-clock limits.
        recorder_lag: most ticks a role may run beyond the recorder's acknowledgement (≥ 1): bounds the
            recorder's backlog; nobody waits for the recorder otherwise.
        describe: names launch index ``i`` before its participant has joined (e.g. its factory).
        direct: grants peer to peer (True) or relayed by the conductor in gos 1, 2, … (False); None:
            peer to peer for at most :data:`DIRECT_MAX_ROLES` roles.
        remote: launch indices served from other hosts: once every other participant has joined, they
            get ``timeouts.remote_s`` (if set) to join.
    """

    def __init__(
        self,
        session: zenoh.Session,
        run_id: str,
        participants: int,
        max_ticks: int,
        timeouts: Timeouts = DEFAULT_TIMEOUTS,
        recorder_lag: int = DEFAULT_RECORDER_LAG,
        describe: Callable[[int], str] = lambda i: f"process #{i}",
        progress: Callable[[int], None] | None = None,
        direct: bool | None = None,
        remote: Collection[int] = (),
    ):
        if recorder_lag < 1:
            raise ValueError("recorder_lag must be >= 1")
        self.session = session
        self.run_id = run_id
        self.prefix = f"coloco/{run_id}/"
        self.expected = participants
        self.max_ticks = max_ticks
        self.timeouts = timeouts
        self.recorder_lag = recorder_lag
        self.describe = describe
        self.progress = progress  # called with the number of ticks done after every tick
        self.direct = direct
        self.remote = frozenset(remote)
        self._relayed: list[tuple[str, control.Done]] = []  # grants not relayed yet
        self._relaying = False
        self._batch = 0  # the last relayed go's number
        self.q: queue.SimpleQueue[tuple[int, Any, Any]] = queue.SimpleQueue()
        self.members: dict[str, _Member] = {}
        self.by_index: dict[int, str] = {}
        self.errors: dict[int, str] = {}
        self.exited: set[int] = set()
        self.rejections: dict[tuple[str, str], int] = {}
        self.tick = 0
        self.announced = 0  # messages announced in the grants of the ticks run
        self._suspects: dict[str, tuple[float, str]] = {}
        self._ticking = False
        self._abort_go: control.Go | None = None
        #: perf_counter() at each go published (for benchmarks: the lockstep period per tick).
        self.go_times = array("d")
        self._entities: list[Any] = []
        # Only what is addressed to the conductor, and only from other sessions (not its own gos).
        for prefix in (control.HELLO, control.DONE, control.TICK, control.RELAYED, control.FAIL, control.BYE):
            self._entities.append(session.declare_subscriber(
                self.prefix + prefix + "**", self._on_sample, allowed_origin=zenoh.Locality.REMOTE
            ))
        self._entities.append(
            session.liveliness().declare_subscriber(self.prefix + control.ALIVE + "**", self._on_alive, history=True)
        )
        self._entities.append(session.liveliness().declare_token(self.prefix + control.ALIVE + control.CONDUCTOR))
        self._go = session.declare_publisher(
            self.prefix + control.GO, congestion_control=zenoh.CongestionControl.BLOCK, express=EXPRESS
        )
        self._finish = session.declare_publisher(
            self.prefix + control.FINISH, congestion_control=zenoh.CongestionControl.BLOCK, express=True
        )

    # -- callbacks and events (any thread) -------------------------------------------------------
    def _on_sample(self, sample: zenoh.Sample) -> None:
        self.q.put((_SAMPLE, str(sample.key_expr), sample.payload.to_bytes()))

    def _on_alive(self, sample: zenoh.Sample) -> None:
        kind = _DEAD if sample.kind == zenoh.SampleKind.DELETE else _ALIVE
        self.q.put((kind, str(sample.key_expr), None))

    def post_exit(self, index: int, exitcode: int | None) -> None:
        """The process of launch index ``index`` has exited (called by the process watcher)."""
        self.q.put((_EXIT, index, exitcode))

    def post_error(self, index: int, text: str) -> None:
        """The process of launch index ``index`` could not start its participant."""
        self.q.put((_ERROR, index, text))

    def interrupt(self) -> None:
        """Stop the run as Ctrl-C does (e.g. a Ctrl-C the launcher held back while it spawned processes)."""
        self.q.put((_INTERRUPT, None, None))

    # -- helpers -----------------------------------------------------------------------------------
    @property
    def roles(self) -> list[str]:
        return sorted(n for n, m in self.members.items() if m.hello.kind == "role")

    @property
    def recorder(self) -> _Member | None:
        return self.members.get(control.RECORDER)

    def _reject(self, key: str, reason: str) -> None:
        self.rejections[(key, reason)] = self.rejections.get((key, reason), 0) + 1

    def _fail(self, role: str, reason: str, detail: str = "") -> _RunFailedError:
        return _RunFailedError(RunFailure(role, self.tick, reason, detail))

    def _pump(self, deadline: float) -> bool:
        """Handle one event; False if the deadline passed first."""
        while True:
            now = time.monotonic()
            self._expire_suspects(now)
            if now >= deadline:
                return False
            wake = deadline
            if self._suspects:
                wake = min(wake, min(t for t, _ in self._suspects.values()) + _GRACE_S)
            try:
                kind, a, b = self.q.get(timeout=max(0.0, wake - now))
            except queue.Empty:
                continue
            break
        try:
            self._handle(kind, a, b)
        finally:  # grants received before a failure are passed on too: survivors run the ticks before it
            if self._relayed and (len(self._relayed) >= _RELAY_MAX or self.q.empty()):
                self._relay()
        return True

    def _relay(self) -> None:
        """Pass on, in one go, every grant received since the previous one (a relayed run)."""
        self._batch += 1
        grants, self._relayed = tuple(self._relayed), []
        self._publish_go(control.Go(self._batch, (), grants=grants))

    def _handle(self, kind: int, a: Any, b: Any) -> None:
        if kind == _SAMPLE:
            self._on_control(a[len(self.prefix):], b)
        elif kind == _DEAD:
            name = a[len(self.prefix) + len(control.ALIVE):]
            if name in self.members:
                self._suspect(name, "its liveliness token vanished (process died or lost its session)")
        elif kind == _EXIT:
            self._on_exit(a, b)
        elif kind == _ERROR:
            self.errors[a] = b
            raise self._fail(self.by_index.get(a, self.describe(a)), b)
        elif kind == _INTERRUPT:
            raise KeyboardInterrupt

    def _suspect(self, name: str, reason: str) -> None:
        """``name`` seems gone; its fail or bye may still be in flight: decide after a grace period."""
        self._suspects.setdefault(name, (time.monotonic(), reason))

    def _expire_suspects(self, now: float) -> None:
        for name, (since, reason) in list(self._suspects.items()):
            member = self.members.get(name)
            if member is not None and member.bye is not None and not self._ticking:
                del self._suspects[name]  # left after its bye, during shut-down: clean
                member.gone = True
            elif now - since >= _GRACE_S:
                del self._suspects[name]
                if member is not None:
                    member.gone = True
                raise self._fail(name, reason)

    def _on_exit(self, index: int, code: int | None) -> None:
        self.exited.add(index)
        name = self.by_index.get(index)
        if name is not None and code == 0:
            return  # a clean exit; its liveliness token vanishes after its bye, and that is what we go by
        who = name or self.describe(index)
        when = "" if name is not None else " before joining"
        detail = self.errors.get(index, "")
        self._suspect(who, f"its process {describe_exit(code)}{when}" + (f": {detail}" if detail else ""))

    def _on_control(self, key: str, payload: bytes) -> None:
        try:
            if key.startswith(control.TICK):
                if not self._relaying:  # a relayed run's conductor has every grant itself, not just the digests
                    self._on_grant(key[len(control.TICK):], payload)
            elif key.startswith(control.RELAYED):
                self._on_grant(key[len(control.RELAYED):], payload, control.RELAYED)
            elif key.startswith(control.DONE):
                self._on_done(key[len(control.DONE):], payload)
            elif key.startswith(control.HELLO):
                self._on_hello(key[len(control.HELLO):], control.decode_hello(payload))
            elif key.startswith(control.BYE):
                member = self.members.get(key[len(control.BYE):])
                if member is not None:
                    member.bye = control.decode_bye(payload)
            elif key.startswith(control.FAIL):
                name = key[len(control.FAIL):]
                if name in self.members:
                    fail = control.decode_fail(payload)
                    raise _RunFailedError(RunFailure(name, fail.tick, fail.reason, fail.detail))
                self._reject(key, "control")
        except DecodeError:
            self._reject(key, "control")

    def _on_hello(self, name: str, hello: control.Hello) -> None:
        known = self.members.get(name)
        if known is not None:
            if known.hello.index != hello.index:
                raise self._fail(name, f"role name used twice (launch #{known.hello.index} and #{hello.index})")
            return  # a repeated hello
        try:
            if hello.kind == "recorder":
                if name != control.RECORDER:
                    raise ValueError(f"the recorder must be named {control.RECORDER!r}")
            else:
                check_role_name(name)
            for expr in hello.subscriptions:
                check_expr(expr)
        except (ValueError, KeyExprError) as exc:
            raise self._fail(name, str(exc)) from None
        self.members[name] = _Member(name, hello)
        self.by_index[hello.index] = name
        if self._abort_go is not None:  # joined after the run was aborted: tell it too
            self._publish_go(self._abort_go)

    def _on_done(self, name: str, payload: bytes) -> None:
        """The recorder's acknowledgement."""
        member = self.members.get(name)
        if member is None or member.hello.kind != "recorder":
            self._reject(control.DONE + name, "control")
            return
        done = control.decode_done(payload, name)
        member.done = max(member.done, done.tick)

    def _on_grant(self, name: str, payload: bytes, prefix: str = control.TICK) -> None:
        member = self.members.get(name)
        if member is None or member.hello.kind != "role" or self._relaying != (prefix == control.RELAYED):
            self._reject(prefix + name, "control")
            return
        grant = control.decode_done(payload, name)
        if grant.tick <= member.done:
            self._reject(prefix + name, "control")
            return
        if self._relaying:
            self._relayed.append((name, grant))
        member.done = grant.tick
        self.announced += sum(len(a.crcs) for a in grant.announcements)
        if grant.finished and member.fin_at < 0:
            member.fin_at = grant.tick

    def _publish_go(self, go: control.Go) -> None:
        self._go.put(control.encode(go))
        self.go_times.append(time.perf_counter())

    # -- phases ------------------------------------------------------------------------------------
    def run(self) -> RunResult:
        """Join every participant, tick until the end, shut down; never raises on a failed run."""
        result = RunResult(self.run_id)
        start = time.perf_counter()
        joined = False
        try:
            self._join()
            joined = True
            start = time.perf_counter()
            usage_at_go = process_usage()
            self._ticking = True
            self._tick_loop(result)
            cpu, switches = process_usage()
            # the launcher's own process (hub, conductor, watcher) over the ticking phase
            result.usage[LAUNCHER] = (cpu - usage_at_go[0], switches - usage_at_go[1])
            self._ticking = False
            self._publish_go(control.Go(result.ticks, (), stop=True))
        except _RunFailedError as exc:
            result.failure = exc.failure
        except KeyboardInterrupt:
            reason = INTERRUPTED if joined else (f"{INTERRUPTED_AT_STARTUP} ({len(self.members)} of {self.expected} "
                                                 "participants had joined)")  # fmt: skip
            result.failure = RunFailure("", self.tick, reason)
        self._ticking = False
        result.wall_s = time.perf_counter() - start
        if result.failure is not None:
            result.finished_by = ()
            result.ticks = min(result.failure.tick, self.max_ticks)  # ticks 0 … T − 1 are the run's
            self._abort_go = control.Go(result.ticks, (), stop=True, abort=result.failure.reason)
            with contextlib.suppress(zenoh.ZError):
                self._publish_go(self._abort_go)
        self._shutdown(result)
        return result

    def _join(self) -> None:
        deadline = time.monotonic() + self.timeouts.startup_s
        within = f"within {self.timeouts.startup_s:g} s"
        waiting_remote = self.remote and self.timeouts.remote_s is not None
        while len(self.members) < self.expected:
            if waiting_remote and all(i in self.by_index for i in range(self.expected) if i not in self.remote):
                waiting_remote = False  # every local participant is in: the remote ones get remote_s from now
                deadline = time.monotonic() + float(self.timeouts.remote_s or 0.0)
                within = f"within {self.timeouts.remote_s:g} s of the others"
            if not self._pump(deadline):  # every hello is an event: the check above runs after each
                absent = [self.describe(i) for i in range(self.expected) if i not in self.by_index] or ["?"]
                raise self._fail(absent[0], f"{len(absent)} of {self.expected} participants did not join {within} "
                                            f"({', '.join(absent)})")
        if not self.roles:
            raise self._fail("", "no role joined the run")

    def _tick_loop(self, result: RunResult) -> None:
        roles = self.roles
        members = [self.members[n] for n in roles]
        roster = tuple((n, self.members[n].hello.subscriptions) for n in roles)
        finishers = tuple(n for n in roles if self.members[n].hello.may_finish)
        window = self.recorder_lag if self.recorder is not None else 0
        self._relaying = not (self.direct if self.direct is not None else len(roles) <= DIRECT_MAX_ROLES)
        self._publish_go(control.Go(0, (), roster, finishers=finishers, limit=self.max_ticks, window=window,
                                    relay=self._relaying))
        run_deadline = time.monotonic() + self.timeouts.run_s if self.timeouts.run_s else float("inf")
        progress_at = time.monotonic()
        granted = -1  # every role has granted every tick up to this one
        while True:
            fins = [m.fin_at for m in members if m.fin_at >= 0]
            end = min(min(fins, default=self.max_ticks - 1), self.max_ticks - 1)
            if granted >= end:
                if self._relayed:  # every role's last grant, before the stop
                    self._relay()
                result.ticks = end + 1
                result.finished_by = tuple(m.name for m in members if m.fin_at == end)
                return
            tick_deadline = progress_at + self.timeouts.tick_s
            deadline = min(tick_deadline, run_deadline)
            if not self._pump(deadline):
                if deadline < tick_deadline:
                    raise self._fail("", f"the run exceeded its wall-clock limit of {self.timeouts.run_s:g} s")
                recorder = self.recorder
                late = [m.name for m in members if m.done == granted]
                if recorder is not None and recorder.done + self.recorder_lag <= granted + 1:
                    late = [control.RECORDER]
                raise self._fail(late[0] if late else "", f"not done with tick {self.tick} within "
                                                          f"{self.timeouts.tick_s:g} s (waiting for {', '.join(late)})")
            now_granted = min(m.done for m in members)
            if now_granted > granted:
                granted = now_granted
                progress_at = time.monotonic()
                self.tick = granted + 1
                result.ticks = min(granted, end) + 1
                if self.progress is not None:
                    self.progress(result.ticks)

    def _shutdown(self, result: RunResult) -> None:
        """Collect every bye (roles first), then let the recorder finish and close its log."""
        deadline = time.monotonic() + self.timeouts.shutdown_s

        def roles_closed() -> bool:
            # Every participant that joined has said bye or is gone. One that had not joined when the run
            # stopped has nothing to report or record: the launcher ends its process (a late joiner gets the
            # abort on its hello, and is waited for like the others).
            for i in range(self.expected):
                member = self.members.get(self.by_index.get(i, ""))
                if member is None:
                    continue
                if member.hello.kind == "role" and member.bye is None and not member.gone:
                    return False
            return True

        self._drain(deadline, roles_closed)
        roles = [m for m in self.members.values() if m.hello.kind == "role"]
        recorder = self.recorder
        if recorder is not None and not recorder.gone:
            reports = {m.name: m.bye.reports for m in roles if m.bye is not None}
            with contextlib.suppress(zenoh.ZError):
                self._finish.put(control.encode(control.Finish(reports)))
            self._drain(time.monotonic() + self.timeouts.shutdown_s, lambda: recorder.bye is not None or recorder.gone)
        for m in self.members.values():
            if m.bye is None:
                continue
            if m.hello.kind == "role":
                result.summaries[m.name] = m.bye.summary
                result.tick_cpu[m.name] = m.bye.tick_cpu_s
            result.rejections[m.name] = {(k, r): n for k, r, n in m.bye.rejections}
            result.usage[m.name] = (m.bye.cpu_s, m.bye.switches)
            for sender, counts in m.bye.links:
                result.links[(sender, m.name)] = LinkCounts.from_list(list(counts))
        if self.rejections:
            result.rejections[control.CONDUCTOR] = dict(self.rejections)
        if result.failure is not None and recorder is not None and recorder.bye is not None:
            self._count_logged_ticks(result, recorder.bye.summary.get("recorded_upto"))
        if result.failure is None:
            unclean = sorted(m.name for m in self.members.values() if m.bye is None)
            if unclean:
                result.failure = RunFailure(unclean[0], self.tick, "did not close cleanly within "
                                                                   f"{self.timeouts.shutdown_s:g} s")
            elif recorder is not None and recorder.bye is not None:
                recorded = recorder.bye.summary.get("recorded")
                if recorded != self.announced:  # the recorder fell behind and lost something: say so
                    result.failure = RunFailure(control.RECORDER, result.ticks,
                                                f"logged {recorded} of the {self.announced} messages announced")

    def _count_logged_ticks(self, result: RunResult, recorded_upto: object) -> None:
        """A stopped run's ticks are at least those the recorder logged: it logs a tick once every role
        granted it, and at a Ctrl-C the roles (ahead by their promises) may have granted ticks beyond the
        conductor's tick, their grants still queued here. The user's stop is then counted at the log's end."""
        if not isinstance(recorded_upto, int) or recorded_upto + 1 <= result.ticks:
            return
        result.ticks = min(recorded_upto + 1, self.max_ticks)
        if result.failure is not None and result.failure.interrupted == "run":
            result.failure = dataclasses.replace(result.failure, tick=result.ticks)

    def _drain(self, deadline: float, done: Callable[[], bool]) -> None:
        """Handle events until ``done()`` or the deadline; later failures no longer change the result."""
        while not done():
            try:
                if not self._pump(deadline):
                    return
            except _RunFailedError:
                continue
            except KeyboardInterrupt:
                return

    def close(self) -> None:
        for entity in reversed(self._entities):
            with contextlib.suppress(zenoh.ZError):
                entity.undeclare()
        self._entities.clear()
