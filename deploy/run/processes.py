# SPDX-License-Identifier: Apache-2.0
"""One process per role over Zenoh: spawn, watch, stop, reap.

The launcher process opens the hub (router-mode session) and runs the lockstep conductor in it;
each role and the recorder run in a child started with the multiprocessing **spawn** context (a
Zenoh session does not survive ``fork``), built in the child from a picklable
:class:`FactorySpec` (``"module:function"`` + keyword arguments). On any child death, Ctrl-C or
timeout the run ends cleanly: the conductor stops the roles, then lets the recorder close its log;
children still running are sent SIGTERM, then SIGKILL after a grace period, and every child is
reaped. Children die with the launcher: ``PR_SET_PDEATHSIG`` (Linux), a parent-PID check in their
loop, and the hub's liveliness token.

Example (the role factories are illustrative; any importable ``module:callable`` returning a
Role works, and every keyword argument must be picklable)::

    result = run_processes(
        "run-1",
        [RoleSpec("mypkg.world:make_world", {"finish_at": 5000}), RoleSpec("mypkg.agents:make_agent", {"index": 1})],
        links=LinksSpec("coloco.bus.links:ProfileLinks", {"profile": load_profile("deploy/net/lossy.yaml")}),
        recorder=RecorderSpec("coloco.bus.mcap_log:RunLog", {"path": "runs/run-1/log.mcap", "metadata": {}}),
        max_ticks=10_000,
        timeouts=Timeouts(tick_s=10.0, run_s=3600.0),
    )
    print(result.report())
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib
import multiprocessing
import multiprocessing.connection
import multiprocessing.resource_tracker
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Collection, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from types import FrameType
from typing import Any

from coloco.bus.conductor import DEFAULT_RECORDER_LAG, Conductor
from coloco.bus.memory import MemoryBus
from coloco.bus.result import INTERRUPTED_AT_STARTUP, RunFailure, RunResult
from coloco.bus.zenoh_bus import DEFAULT_TIMEOUTS, Timeouts, serve_recorder, serve_role
from coloco.bus.zenoh_config import (
    ZenohEndpoints,
    client_config,
    mesh_endpoints,
    open_hub,
    open_session,
    peer_config,
    wait_for_peers,
)
from coloco.proctitle import set_title
from coloco.signals import held_sigint

_SPAWN = multiprocessing.get_context("spawn")
_PR_SET_PDEATHSIG = 1


@dataclass(frozen=True)
class FactorySpec:
    """How a child builds an object: ``factory`` is ``"package.module:callable"``, called with ``kwargs``."""

    factory: str
    kwargs: Mapping[str, Any] = field(default_factory=dict)

    def build(self) -> Any:
        module_name, sep, attr = self.factory.partition(":")
        if not sep or not module_name or not attr:
            raise ValueError(f"factory {self.factory!r} is not of the form 'module:callable'")
        target: Any = importlib.import_module(module_name)
        for part in attr.split("."):
            target = getattr(target, part)
        return target(**dict(self.kwargs))


class RoleSpec(FactorySpec):
    """Builds a :class:`~coloco.bus.role.Role`."""


class LinksSpec(FactorySpec):
    """Builds a :class:`~coloco.bus.role.LinkModel` (built in every child: it is pure)."""


class RecorderSpec(FactorySpec):
    """Builds a :class:`~coloco.bus.role.Recorder` (in the recorder process)."""


IDEAL_LINKS = LinksSpec("coloco.bus.role:IdealLinks")


@dataclass(frozen=True)
class _ChildArgs:
    run_id: str
    index: int
    kind: str  # "role" | "recorder"
    spec: FactorySpec
    links: FactorySpec
    connect: tuple[str, ...]
    overrides: Mapping[str, Any]
    timeouts: Timeouts
    parent_pid: int
    listen: str = ""  # its own endpoint in a mesh ("": a client of the hub)
    peers: int = 0  # other role processes it connects to directly in a mesh


def die_with_parent(parent_pid: int) -> None:
    """Ask Linux to SIGTERM this process when its parent dies (no-op elsewhere)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):
        return
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os.kill(os.getpid(), signal.SIGTERM)


def _title_name(kind: str, spec: FactorySpec, index: int) -> str:
    """What a child is called in ``ps`` before its participant is built: ``recorder``, the role name its
    spec gives (``name``), else ``role#<launch index>``."""
    if kind == "recorder":
        return "recorder"
    name = spec.kwargs.get("name")
    return name if isinstance(name, str) and name else f"{kind}#{index}"


_unwind_on_sigterm = False
"""False while a child builds its participant: a SIGTERM then exits at once (:func:`os._exit`). Building
imports modules, and a ``SystemExit`` raised inside one of importlib's weakref callbacks is printed as
"Exception ignored" and lost; the launcher completes a recorder's log that was left open
(:func:`~coloco.deploy.run.launch.keep_metadata_log`). True once built: SIGTERM unwinds, closing the role,
the recorder's log and the session."""


def _terminate(signum: int, frame: FrameType | None) -> None:
    if not _unwind_on_sigterm:
        os._exit(128 + signum)
    raise SystemExit(128 + signum)


@contextlib.contextmanager
def spawning() -> Iterator[list[bool]]:
    """Inside: SIGINT is blocked in this thread, so that a child spawned here starts with it blocked
    (the mask survives fork and exec) and sees no Ctrl-C until :func:`_child_main` ignores it — in a
    terminal, Ctrl-C reaches the whole process group, children included, and a Python still starting
    would print a KeyboardInterrupt traceback. In the main thread a Ctrl-C is also held back: the
    yielded list gets True (:func:`~coloco.signals.held_sigint`), and nothing is raised (the caller
    stops the run instead)."""
    with held_sigint() as held:
        # The resource tracker, which multiprocessing starts on the first spawn, unblocks SIGINT after
        # starting (it ignores SIGINT itself): start it before SIGINT is blocked here.
        multiprocessing.resource_tracker.ensure_running()
        old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            yield held
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)  # a pending Ctrl-C is held now


def _child_main(args: _ChildArgs, errors: multiprocessing.connection.Connection) -> None:
    """Entry point of a spawned child: build the participant, serve it, close the session.

    The child starts with SIGINT blocked (:func:`spawning`); it ignores SIGINT from here on: the
    launcher handles Ctrl-C and stops the run in order. SIGTERM (from the launcher, or the kernel
    when the launcher dies) unwinds: the role, the recorder's log and the session get closed.
    """
    global _unwind_on_sigterm
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # discards a Ctrl-C pending since the spawn
    signal.signal(signal.SIGTERM, _terminate)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    die_with_parent(args.parent_pid)
    set_title(_title_name(args.kind, args.spec, args.index), args.run_id)  # `ps` tells the children apart
    built = None
    try:
        try:
            links = args.links.build()
            built = args.spec.build()
            if args.kind == "role":  # its own name, now that it is built
                set_title(str(getattr(built, "name", "")) or _title_name(args.kind, args.spec, args.index),
                          args.run_id)
        except Exception as exc:  # report why, then exit: the launcher names this child in its report
            errors.send(f"{args.spec.factory}: {type(exc).__name__}: {exc}")
            errors.close()
            sys.exit(3)
        errors.close()
        _unwind_on_sigterm = True
        if args.listen:
            session = open_session(peer_config(args.listen, args.connect, args.overrides))
        else:
            session = open_session(client_config(args.connect, args.overrides))
        try:
            if args.listen:
                wait_for_peers(session, args.peers, args.timeouts.startup_s)
            serve = serve_recorder if args.kind == "recorder" else serve_role
            code = serve(session, args.run_id, built, links, args.timeouts, args.index, args.parent_pid,
                         mesh_peers=args.peers)
        finally:
            session.close()
    finally:
        if args.kind == "recorder" and built is not None:
            built.close()  # idempotent: closes the log of a recorder stopped before it served (SIGTERM)
    sys.exit(code)


class ProcessRun:
    """One run over Zenoh processes: :meth:`start`, then :meth:`wait`; :meth:`close` always (or ``with``).

    Args:
        run_id: the run (its keys live under ``coloco/<run_id>/``).
        roles: one spec per role process.
        links: the link model spec (default: ideal links).
        recorder: the recorder spec, or None for no log.
        max_ticks: tick limit.
        timeouts: wall-clock limits.
        endpoints: hub endpoints (default: a free port on 127.0.0.1).
        recorder_lag: most ticks a role may run beyond the recorder's acknowledgement (bounds its backlog).
        progress: called with the ticks done after every tick (in the conductor's thread).
        remote: launch indices served from other hosts (:func:`serve_remote`), not spawned here; the
            conductor waits for their hello and watches them by their liveliness token and the barrier.
        remote_setups: role name → what ``coloco serve`` asks for (:func:`~coloco.deploy.run.remote.role_setup`),
            answered on the hub session while the run lasts (:class:`~coloco.deploy.run.remote.SetupResponder`).
    """

    def __init__(
        self,
        run_id: str,
        roles: Sequence[FactorySpec],
        links: FactorySpec | None = None,
        recorder: FactorySpec | None = None,
        max_ticks: int = 1000,
        timeouts: Timeouts = DEFAULT_TIMEOUTS,
        endpoints: ZenohEndpoints | None = None,
        recorder_lag: int = DEFAULT_RECORDER_LAG,
        progress: Callable[[int], None] | None = None,
        remote: Collection[int] = (),
        remote_setups: Mapping[str, Mapping[str, Any]] | None = None,
    ):
        self.run_id = run_id
        self.remote_setups = dict(remote_setups or {})
        self._responder: Any = None
        self.progress = progress
        self.remote = frozenset(remote)
        self.role_specs = list(roles)
        self.links = links or IDEAL_LINKS
        self.recorder_spec = recorder
        self.max_ticks = max_ticks
        self.timeouts = timeouts
        self.endpoints = endpoints or ZenohEndpoints()
        self.recorder_lag = recorder_lag
        self.processes: dict[int, multiprocessing.process.BaseProcess] = {}
        self.hub_endpoints: tuple[str, ...] = ()
        #: Per launch index, the loopback endpoint its peer session listens on (empty: a star of clients).
        self.mesh: dict[int, str] = {}
        self.conductor: Conductor | None = None
        self._session: Any = None
        self._watcher: threading.Thread | None = None
        self._stop_watch: multiprocessing.connection.Connection | None = None
        self._closed = False
        self._reap = threading.Lock()

    @property
    def specs(self) -> list[tuple[str, FactorySpec]]:
        """(kind, spec) by launch index: roles first, the recorder last."""
        out = [("role", s) for s in self.role_specs]
        if self.recorder_spec is not None:
            out.append(("recorder", self.recorder_spec))
        return out

    @property
    def pids(self) -> dict[int, int]:
        """PID per launch index of every started child."""
        return {i: p.pid for i, p in self.processes.items() if p.pid is not None}

    def _describe(self, index: int) -> str:
        """A participant before it joined: its role name when its spec gives one, else its kind, index and factory."""
        kind, spec = self.specs[index]
        name = spec.kwargs.get("name") if kind == "role" else None
        if isinstance(name, str) and name:
            return name
        return f"{kind} process #{index} ({spec.factory})"

    def start(self) -> None:
        """Open the hub, start the conductor, spawn the children (the recorder first).

        A Ctrl-C meanwhile is held back until every child is spawned and watched, then stops the run
        through the conductor (:meth:`wait` reports it as interrupted during start-up)."""
        with spawning() as held:
            self._start()
        if held[0]:
            if self.conductor is None:
                raise KeyboardInterrupt
            self.conductor.interrupt()

    def _start(self) -> None:
        self._session, listen = open_hub(self.endpoints)
        self.hub_endpoints = listen
        if self.remote_setups:
            from coloco.deploy.run.remote import SetupResponder

            self._responder = SetupResponder(self._session, self.run_id, self.remote_setups)
        specs = self.specs
        self.conductor = Conductor(self._session, self.run_id, len(specs), self.max_ticks, self.timeouts,
                                   self.recorder_lag, self._describe, self.progress, remote=self.remote)
        connect = self.endpoints.role_connect(listen)
        overrides = self.endpoints.client_session_overrides()
        readers: dict[int, multiprocessing.connection.Connection] = {}
        order = sorted(range(len(specs)), key=lambda i: specs[i][0] != "recorder")  # recorder first
        local = [i for i in order if i not in self.remote]
        if self.endpoints.meshed(bool(self.remote)) and len(local) > 1:
            self.mesh = dict(zip(local, mesh_endpoints(len(local)), strict=True))
        for i in order:
            if i in self.remote:
                continue  # served from another host (serve_remote); the conductor waits for its hello
            kind, spec = specs[i]
            reader, writer = _SPAWN.Pipe(duplex=False)
            # in a mesh each role connects to the hub and to every other role (whichever starts later)
            others = tuple(ep for j, ep in self.mesh.items() if j != i)
            args = _ChildArgs(self.run_id, i, kind, spec, self.links, (*connect, *others), overrides, self.timeouts,
                              os.getpid(), self.mesh.get(i, ""), len(others))  # fmt: skip
            proc = _SPAWN.Process(target=_child_main, args=(args, writer), name=f"coloco-{kind}-{i}", daemon=True)
            proc.start()
            writer.close()
            self.processes[i] = proc
            readers[i] = reader
        stop_reader, self._stop_watch = _SPAWN.Pipe(duplex=False)
        self._watcher = threading.Thread(target=self._watch, args=(readers, stop_reader), daemon=True,
                                         name="coloco-watcher")
        self._watcher.start()

    def _watch(self, readers: dict[int, multiprocessing.connection.Connection],
               stop: multiprocessing.connection.Connection) -> None:
        """Post child exits and start-up errors to the conductor until every child exited."""
        assert self.conductor is not None
        sentinels = {p.sentinel: i for i, p in self.processes.items()}
        pipes = {r: i for i, r in readers.items()}
        while sentinels:
            ready = multiprocessing.connection.wait([stop, *pipes, *sentinels])
            if stop in ready:
                break
            for obj in ready:
                if obj in pipes:
                    index = pipes[obj]
                    try:
                        self.conductor.post_error(index, obj.recv())
                    except (EOFError, OSError):
                        del pipes[obj]
                        obj.close()
                elif obj in sentinels:
                    index = sentinels.pop(obj)
                    proc = self.processes[index]
                    with self._reap:
                        proc.join()  # its sentinel is ready: it is exiting; a WNOHANG poll could still miss it
                        code = proc.exitcode
                    self.conductor.post_exit(index, code)
        for r in pipes:
            r.close()
        stop.close()

    def wait(self) -> RunResult:
        """Run the conductor to the end, then stop and reap every child; the run's result."""
        if self.conductor is None:
            raise RuntimeError("start() first")
        try:
            result = self.conductor.run()
        finally:
            self.close()
        return result

    def _exited(self, proc: multiprocessing.process.BaseProcess) -> bool:
        with self._reap:  # one reaper at a time: a lost waitpid race would make a reaped PID look alive
            return proc.exitcode is not None

    def _await_exit(self, timeout: float, procs: Sequence[multiprocessing.process.BaseProcess] | None = None) -> None:
        """Wait (without reaping) until every child (of ``procs``) has exited or ``timeout`` s passed."""
        deadline = time.monotonic() + timeout
        pending = [p.sentinel for p in (self.processes.values() if procs is None else procs)]
        while pending:
            left = deadline - time.monotonic()
            if left <= 0:
                return
            ready = multiprocessing.connection.wait(pending, left)
            pending = [s for s in pending if s not in ready]

    def _silent(self) -> set[int]:
        """Launch indices whose participant the conductor declared gone without a bye (e.g. a frozen process
        whose session lease expired)."""
        conductor = self.conductor
        if conductor is None:
            return set()
        out = set()
        for index, name in list(conductor.by_index.items()):
            member = conductor.members.get(name)
            if member is not None and member.gone and member.bye is None and index in self.processes:
                out.add(index)
        return out

    def close(self) -> None:
        """Stop every child still running (SIGTERM, then SIGKILL), reap all, close the hub. Idempotent."""
        if self._closed:
            return
        self._closed = True
        procs = [p for i, p in sorted(self.processes.items(), key=lambda kv: self.specs[kv[0]][0] == "recorder")]
        joined = set(self.conductor.by_index) if self.conductor is not None else set()
        silent = self._silent() | (set(self.processes) - joined)
        # Frozen, cut off, or still starting when the run stopped: it will never say bye, so do not wait
        # for it to leave (a recorder stopped so closes the log it opened).
        for i in silent:
            if not self._exited(self.processes[i]):
                self.processes[i].terminate()
        others = [p for i, p in self.processes.items() if i not in silent]
        self._await_exit(self.timeouts.shutdown_s, others)  # they exit by themselves after their bye
        for p in procs:  # roles first, the recorder last: it closes its log on SIGTERM
            if not self._exited(p):
                p.terminate()
        self._await_exit(self.timeouts.kill_grace_s)
        with self._reap:
            for p in procs:
                if p.exitcode is None:
                    p.kill()
            for p in procs:
                p.join()
        if self._stop_watch is not None:
            with contextlib.suppress(OSError):  # the watcher may have ended already
                self._stop_watch.send(None)
            self._stop_watch.close()
        if self._watcher is not None:
            self._watcher.join(5.0)
        if self.conductor is not None:
            self.conductor.close()
        if self._responder is not None:
            self._responder.close()
        if self._session is not None:
            self._session.close()
            self._session = None

    def __enter__(self) -> ProcessRun:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def serve_remote(run_id: str, index: int, spec: FactorySpec, links: FactorySpec, endpoints: ZenohEndpoints,
                 timeouts: Timeouts = DEFAULT_TIMEOUTS, kind: str = "role") -> int:  # fmt: skip
    """Serve launch index ``index`` of run ``run_id`` from this host, for a launcher that lists it in
    ``ProcessRun(remote=...)``: build it from ``spec``, connect to ``endpoints.client_connect`` with the
    role-side overrides, run until the run ends. Returns 0 (clean) or 1 (failed or gave up).

    ``links`` must be the launcher's link model spec (the model is pure: every participant computes
    the same fates). With no launcher process to watch, it leaves when the hub's liveliness token
    vanishes or the conductor falls silent (``timeouts``).
    """
    if not endpoints.client_connect:
        raise ValueError("serve_remote needs endpoints.client_connect: the hub's address as seen from this host")
    set_title(_title_name(kind, spec, index), run_id)
    built, link_model = spec.build(), links.build()
    if kind == "role":
        set_title(str(getattr(built, "name", "")) or _title_name(kind, spec, index), run_id)
    session = open_session(client_config(endpoints.client_connect, endpoints.client_session_overrides()))
    try:
        serve = serve_recorder if kind == "recorder" else serve_role
        return serve(session, run_id, built, link_model, timeouts, index, None)
    finally:
        session.close()


def run_processes(
    run_id: str,
    roles: Sequence[FactorySpec],
    links: FactorySpec | None = None,
    recorder: FactorySpec | None = None,
    max_ticks: int = 1000,
    timeouts: Timeouts = DEFAULT_TIMEOUTS,
    endpoints: ZenohEndpoints | None = None,
    recorder_lag: int = DEFAULT_RECORDER_LAG,
    progress: Callable[[int], None] | None = None,
    remote: Collection[int] = (),
    remote_setups: Mapping[str, Mapping[str, Any]] | None = None,
) -> RunResult:
    """Run the roles, one process each (but ``remote``'s, served from elsewhere), in lockstep over Zenoh; the
    run's result (never raises on a failed run). ``progress(ticks_done)`` is called in this process after every
    tick."""
    with ProcessRun(run_id, roles, links, recorder, max_ticks, timeouts, endpoints, recorder_lag, progress, remote,
                    remote_setups) as run:
        try:
            run.start()
        except KeyboardInterrupt:  # before the hub was up: no process to stop yet
            return RunResult(run_id, failure=RunFailure("", 0, f"{INTERRUPTED_AT_STARTUP} (no process started)"))
        return run.wait()


def run_in_process(
    run_id: str,
    roles: Sequence[FactorySpec],
    links: FactorySpec | None = None,
    recorder: FactorySpec | None = None,
    max_ticks: int = 1000,
) -> RunResult:
    """The same run from the same specs, every role in this process over the in-memory bus."""
    built = [spec.build() for spec in roles]
    log = recorder.build() if recorder is not None else None
    return MemoryBus(run_id, built, (links or IDEAL_LINKS).build(), log).run(max_ticks)
