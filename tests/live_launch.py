# SPDX-License-Identifier: Apache-2.0
"""``coloco.deploy.run.launch.launch`` in a thread, with its :class:`ProcessRun` in reach: PIDs, role names
and the conductor's tick while the run is live, so a test (or benchmark) can act on it.

While :func:`capturing` is active, ``launch``'s call of ``run_processes`` goes through a stand-in
that builds the same :class:`ProcessRun` (with the caller's timeouts and, optionally, changed role
specs) and hands it to the :class:`LiveLaunch` of the calling thread; launches of other threads
are untouched.

    with capturing():
        live = LiveLaunch(SHORT, LaunchOptions(out=tmp, plots=False)).start()
        live.wait_tick(300)
        os.kill(live.pid_of("agent/1"), signal.SIGKILL)
        summary, out = live.join()
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import coloco.deploy.run.launch as launch_module
from coloco.bus.result import RunResult
from coloco.bus.zenoh_bus import Timeouts
from coloco.deploy.run.launch import LaunchOptions, launch
from coloco.deploy.run.processes import FactorySpec, ProcessRun

#: Tight but safe limits for tests on a loaded 2-core machine: a frozen process is found by the
#: Zenoh lease (3 s) long before ``tick_s``; a frozen child is killed ``kill_grace_s`` after the end.
TEST_TIMEOUTS = Timeouts(startup_s=90.0, tick_s=20.0, shutdown_s=10.0, kill_grace_s=1.0)

SpecsTransform = Callable[[list[FactorySpec]], list[FactorySpec]]

_live: dict[threading.Thread, LiveLaunch] = {}
_lock = threading.Lock()


def _run_processes(run_id: str, roles: Sequence[FactorySpec], links: FactorySpec | None = None,
                   recorder: FactorySpec | None = None, max_ticks: int = 1000, timeouts: Timeouts | None = None,
                   endpoints: Any = None, recorder_lag: int = 4, **extra: Any) -> RunResult:  # fmt: skip
    with _lock:
        live = _live.get(threading.current_thread())
    specs = list(roles)
    chosen = timeouts
    if live is not None:
        specs = live.transform(specs)
        chosen = live.timeouts
    run = ProcessRun(run_id, specs, links, recorder, max_ticks, chosen or TEST_TIMEOUTS, endpoints, recorder_lag,
                     **extra)
    with run:
        try:
            run.start()
        finally:
            if live is not None:
                live.run = run
                live.started.set()
        result = run.wait()
    if live is not None:
        live.run_ended = time.monotonic()
        live.result = result
    return result


@contextlib.contextmanager
def capturing() -> Iterator[None]:
    """Route ``launch``'s process runs through :class:`LiveLaunch` objects for the duration."""
    original = launch_module.run_processes
    launch_module.run_processes = _run_processes  # type: ignore[assignment]
    try:
        yield
    finally:
        launch_module.run_processes = original


class LiveLaunch:
    """One ``launch(scenario, options)`` (processes) in a thread; call :meth:`start`, then :meth:`join`."""

    def __init__(self, scenario: Path, options: LaunchOptions, timeouts: Timeouts = TEST_TIMEOUTS,
                 transform: SpecsTransform | None = None):  # fmt: skip
        self.scenario = scenario
        self.options = options
        self.timeouts = timeouts
        self.transform: SpecsTransform = transform or (lambda specs: specs)
        self.run: ProcessRun | None = None
        self.started = threading.Event()
        self.run_ended: float | None = None  # time.monotonic() when the process run's wait returned
        self.result: RunResult | None = None  # the process run's result (per-participant rejections, …)
        self.outcome: tuple[dict[str, Any], Path] | None = None
        self.error: BaseException | None = None
        self.pids_seen: dict[int, int] = {}
        self.thread = threading.Thread(target=self._main, daemon=True, name="live-launch")

    def _main(self) -> None:
        try:
            self.outcome = launch(self.scenario, self.options)
        except BaseException as exc:  # reported by join()
            self.error = exc
        finally:
            self.started.set()
            with _lock:
                _live.pop(self.thread, None)

    def start(self) -> LiveLaunch:
        with _lock:
            _live[self.thread] = self
        self.thread.start()
        return self

    def _run(self, timeout: float) -> ProcessRun:
        assert self.started.wait(timeout), "the process run did not start"
        if self.run is None:
            raise AssertionError(f"launch ended before its process run started: {self.error!r}")
        return self.run

    @property
    def pids(self) -> dict[int, int]:
        """PID by launch index (roles in scenario order, the recorder last); every PID ever seen."""
        if self.run is not None:
            self.pids_seen.update(self.run.pids)
        return dict(self.pids_seen)

    def names(self) -> dict[int, str]:
        """Role name by launch index (the recorder is ``_recorder``)."""
        run = self._run(60.0)
        return {i: spec.kwargs.get("name", "_recorder") if kind == "role" else "_recorder"
                for i, (kind, spec) in enumerate(run.specs)}  # fmt: skip

    def pid_of(self, name: str) -> int:
        index = {n: i for i, n in self.names().items()}[name]
        return self.pids[index]

    @property
    def tick(self) -> int:
        """The conductor's current tick (0 until the run ticks)."""
        run = self.run
        return run.conductor.tick if run is not None and run.conductor is not None else 0

    def wait_tick(self, tick: int, timeout: float = 120.0) -> int:
        """Wait until the conductor reaches ``tick``; returns the tick reached."""
        self._run(timeout)
        deadline = time.monotonic() + timeout
        while self.tick < tick:
            if not self.thread.is_alive():
                raise AssertionError(f"the run ended before tick {tick}: {self.error or self.outcome}")
            assert time.monotonic() < deadline, f"tick {tick} not reached within {timeout} s (at {self.tick})"
            time.sleep(0.005)
        self.pids  # noqa: B018 - remember every PID while they run
        return self.tick

    def join(self, timeout: float = 120.0) -> tuple[dict[str, Any], Path]:
        """The launch's (summary, run folder); fails if it did not end within ``timeout`` s."""
        self.thread.join(timeout)
        assert not self.thread.is_alive(), f"the launch did not end within {timeout} s"
        self.pids  # noqa: B018
        if self.error is not None:
            raise self.error
        assert self.outcome is not None
        return self.outcome

    def abandon(self) -> None:
        """Clean-up after a failed test: stop every child, wait for the thread."""
        if self.run is not None:
            self.pids  # noqa: B018
            self.run.close()
        self.thread.join(60.0)
