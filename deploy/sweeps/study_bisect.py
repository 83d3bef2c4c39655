# SPDX-License-Identifier: Apache-2.0
"""``coloco study`` of kind bisect: per case, the largest value of the variable that succeeds.

:class:`Bisection` is the search on the grid lo + k · resolution, assuming success is monotone in
the value (it succeeds up to some threshold, fails above): try ``hi`` (success → "≥ hi", done),
then ``lo`` (failure → "< lo", done), then halve the bracket [largest success, smallest failure]
until the two are one resolution apart — 2 + ⌈log2(steps)⌉ trials at most.

:func:`run_study` runs the cases' bisections side by side on a sweep executor
(:mod:`coloco.deploy.sweeps.sweep_executors`; the worker is :func:`~coloco.deploy.sweeps.sweep_run.execute_run`
unless the executor was given another): at most ``executor.capacity`` trials at a time, the
trials of one case one after the other. Each trial is a sweep run with its own folder
``runs/<key>/``; a folder that already holds the trial's finished summary is reused (resume), and
cases that need the same trial (same key) share one run. A trial that raises, or whose worker
dies twice (it is re-run alone once), counts as a failure and is marked with its status.
"""

from __future__ import annotations

import concurrent.futures as cf
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from coloco.deploy.sweeps.study_spec import BisectSpec, Case, trial_run
from coloco.deploy.sweeps.sweep import current_commit
from coloco.deploy.sweeps.sweep_executors import Executor
from coloco.deploy.sweeps.sweep_run import finished_summary
from coloco.deploy.sweeps.sweep_spec import RunSpec


class Bisection:
    """The search for the largest succeeding value in [lo, hi], on the grid lo + k · resolution.

    ``next_value()`` is the next value to try (None when done); ``record(value, success)`` its outcome.
    """

    def __init__(self, lo: float, hi: float, resolution: float):
        self.lo, self.resolution = lo, resolution
        self.steps = round((hi - lo) / resolution)
        self.good: int | None = None  # largest grid index that succeeded
        self.bad: int | None = None  # smallest grid index that failed
        self.tried: list[tuple[float, bool]] = []

    def value(self, k: int) -> float:
        """The grid value of index ``k`` (rounded to 9 decimals: 0.1 · 3 is 0.3)."""
        return round(self.lo + k * self.resolution, 9)

    def _next_index(self) -> int | None:
        if self.bad is None and self.good is None:
            return self.steps  # hi first
        if self.good == self.steps:
            return None  # ≥ hi
        if self.good is None:
            return 0 if self.bad != 0 else None  # then lo; < lo once lo failed
        if self.bad is None or self.bad - self.good <= 1:
            return None
        return (self.good + self.bad) // 2

    def next_value(self) -> float | None:
        k = self._next_index()
        return None if k is None else self.value(k)

    def record(self, value: float, success: bool) -> None:
        k = round((value - self.lo) / self.resolution)
        self.tried.append((value, success))
        if success:
            self.good = k if self.good is None else max(self.good, k)
        else:
            self.bad = k if self.bad is None else min(self.bad, k)

    @property
    def done(self) -> bool:
        return self._next_index() is None

    @property
    def verdict(self) -> str:
        """``≥ hi`` (hi succeeded), ``< lo`` (lo failed), ``bracketed`` or ``running``."""
        if not self.done:
            return "running"
        if self.good == self.steps:
            return "≥ hi"
        return "< lo" if self.good is None else "bracketed"

    @property
    def carried(self) -> float | None:
        """The largest value that succeeded (None if none did)."""
        return None if self.good is None else self.value(self.good)

    @property
    def failing(self) -> float | None:
        """The smallest value that failed (None if none did)."""
        return None if self.bad is None else self.value(self.bad)


@dataclass
class StudyResult:
    """Every trial (in the order they finished), each case's bisection, and what happened."""

    trials: list[dict[str, Any]]
    bisections: dict[str, Bisection]
    executed: int = 0
    resumed: int = 0
    failed: int = 0
    wall_s: float = 0.0
    commit: str = "unknown"
    shared: int = 0
    runs: dict[str, RunSpec] = field(default_factory=dict)
    interrupted: bool = False  # stopped by Ctrl-C (or SIGTERM): the cases not done are still "running"


def trial_record(run: RunSpec, outcome: dict[str, Any], order: int, resumed: bool) -> dict[str, Any]:
    """One results entry of trial ``run`` (its ``order``-th in its case) from the worker's outcome.

    ``success`` = the launch summary's ``success`` (full order: no fall, every final COM within
    tolerance), else its ``converged``; a trial that did not run (status error/crash) is not a success.
    """
    summary = outcome.get("summary") or {}
    sweep = summary.get("sweep") or {}
    ok = outcome.get("status") == "ok"
    errors = summary.get("final_error_m") or []
    return {
        "case": run.extra["case"], "value": run.extra["value"], "order": order, "key": run.key,
        "status": outcome.get("status", "error"),
        "success": ok and bool(summary.get("success", summary.get("converged", False))),
        "fell": any(summary.get("fell") or []),
        "fall_reasons": [f"agent {i + 1}: {r}" for i, r in enumerate(summary.get("fall_reasons") or []) if r],
        "outcome": summary.get("outcome", ""), "final_error_m": errors,
        "max_final_error_m": max(errors) if errors else None, "peak_torque_nm": summary.get("peak_torque_nm") or {},
        "sim_s": summary.get("sim_s"), "wall_s": sweep.get("wall_s", outcome.get("wall_s")), "seed": run.seed,
        "commit": sweep.get("commit", run.commit), "resumed": resumed, "error": outcome.get("error", ""),
        "folder": run.run_dir,
    }  # fmt: skip


def describe(trial: dict[str, Any]) -> str:
    """A trial's outcome in words: ``success``, ``fell at 5.5 s (reason)``, ``off target (…)``, ``ERROR: …``."""
    if trial["status"] != "ok":
        return f"{trial['status'].upper()}: {trial['error']}"
    if trial["success"]:
        return "success"
    if trial["fell"]:
        reasons = "; ".join(trial["fall_reasons"])
        at = f" at {trial['sim_s']:.1f} s" if trial.get("sim_s") is not None else ""
        return f"fell{at}" + (f" ({reasons})" if reasons else "")
    err = trial.get("max_final_error_m")
    return "off target" + (f" ({err * 1e3:.0f} mm)" if err is not None else "") + (
        f", {trial['outcome']}" if trial.get("outcome") not in ("", None, "completed") else "")  # fmt: skip


class _Progress:
    def __init__(self, spec: BisectSpec, stream: TextIO | None):
        self.stream = stream if stream is not None else sys.stderr
        self.unit = f" {spec.unit}" if spec.unit else ""
        self.variable = spec.variable
        self.cases = len(spec.cases)
        self.most = len(spec.cases) * (2 + max(1, spec.steps - 1).bit_length())
        self.done_trials = self.done_cases = 0
        self.t0 = time.monotonic()

    def started(self, case: str, value: float, note: str = "") -> None:
        self._say(f"{case}: {self.variable} = {value:g}{self.unit} {note or 'started'}")

    def finished(self, trial: dict[str, Any], case_done: Bisection | None) -> None:
        self.done_trials += 1
        text = (f"[{self.done_trials}/≤{self.most} trials] {trial['case']}: {self.variable} = "
                f"{trial['value']:g}{self.unit}: {describe(trial)}")  # fmt: skip
        if trial.get("wall_s") is not None and not trial["resumed"]:
            text += f" ({trial['wall_s']:.0f} s wall)"
        if case_done is not None:
            self.done_cases += 1
            text += f" — case done ({self.done_cases}/{self.cases}): {summary_text(case_done, self.unit)}"
        self._say(text + f" · {time.monotonic() - self.t0:.0f} s elapsed")

    def _say(self, text: str) -> None:
        print(text, file=self.stream, flush=True)


def summary_text(b: Bisection, unit: str = "") -> str:
    """``23 kg (fails at 24 kg)``, ``≥ 70 kg``, ``< 0 kg``; a bisection cut off: ``running: …``."""
    if b.verdict == "running":
        known = [f"carried {b.carried:g}{unit}" if b.carried is not None else "",
                 f"fails at {b.failing:g}{unit}" if b.failing is not None else ""]  # fmt: skip
        return "running: " + (", ".join(k for k in known if k) or "nothing finished")
    if b.verdict == "≥ hi":
        return f"≥ {b.carried:g}{unit}"
    if b.verdict == "< lo":
        return f"< {b.failing:g}{unit}"
    return f"{b.carried:g}{unit} (fails at {b.failing:g}{unit})"


def run_study(spec: BisectSpec, out: Path, executor: Executor, *, force: bool = False,
              log: TextIO | None = None) -> StudyResult:  # fmt: skip
    """Run every case's bisection into ``out`` (trial folders ``out/runs/<key>``).

    ``force`` re-runs trials whose folder already holds a finished summary. Progress goes to ``log``
    (default stderr): a line per trial started and finished.
    """
    wall0 = time.monotonic()
    commit = current_commit()
    bisections = {c.label: Bisection(spec.lo, spec.case_hi(c), spec.resolution) for c in spec.cases}
    result = StudyResult(trials=[], bisections=bisections, commit=commit)
    progress = _Progress(spec, log)
    outcomes: dict[str, tuple[dict[str, Any], bool]] = {}  # key → (outcome, resumed), this invocation
    waiting: dict[str, list[tuple[Case, RunSpec]]] = {}  # key → the cases waiting for that trial
    ready: deque[RunSpec] = deque()
    retry: deque[RunSpec] = deque()  # trials whose worker died: re-run alone, once
    retried: set[str] = set()
    inflight: dict[cf.Future[dict[str, Any]], RunSpec] = {}
    idle = deque(spec.cases)

    def finish(case: Case, run: RunSpec, outcome: dict[str, Any], resumed: bool) -> None:
        b = bisections[case.label]
        trial = trial_record(run, outcome, len(b.tried) + 1, resumed)
        b.record(trial["value"], trial["success"])
        result.trials.append(trial)
        result.failed += trial["status"] != "ok"
        progress.finished(trial, b if b.done else None)
        if not b.done:
            idle.append(case)

    try:
        while True:
            while idle:  # every case without a trial gets its next one (resumed trials finish at once)
                case = idle.popleft()
                value = bisections[case.label].next_value()
                if value is None:
                    continue
                run = trial_run(spec, case, value, out, commit)
                result.runs[run.key] = run
                if run.key in outcomes:
                    result.shared += 1
                    finish(case, run, *outcomes[run.key])
                elif run.key in waiting:
                    result.shared += 1
                    waiting[run.key].append((case, run))
                    progress.started(case.label, value, f"waits for the same trial of {waiting[run.key][0][0].label}")
                else:
                    done = None if force or run.error is not None else finished_summary(run)
                    if done is not None:
                        outcomes[run.key] = ({"status": "ok", "summary": done}, True)
                        result.resumed += 1
                        finish(case, run, *outcomes[run.key])
                    else:
                        waiting[run.key] = [(case, run)]
                        ready.append(run)
            if retry and not inflight:
                run = retry.popleft()
                inflight[executor.submit(run)] = run
            while not retry and ready and len(inflight) < executor.capacity:
                run = ready.popleft()
                progress.started(run.extra["case"], run.extra["value"])
                inflight[executor.submit(run)] = run
            if not inflight:
                break
            finished, _ = cf.wait(list(inflight), return_when=cf.FIRST_COMPLETED)
            broken = False
            for fut in finished:
                run = inflight.pop(fut)
                try:
                    outcome = fut.result()
                except Exception as exc:  # the worker died, not the trial (execute_run never raises)
                    broken = True
                    if run.key not in retried:
                        retried.add(run.key)
                        retry.append(run)
                        continue
                    outcome = {"status": "crash", "error": f"worker died: {type(exc).__name__}: {exc}".splitlines()[0]}
                outcomes[run.key] = (outcome, False)
                result.executed += 1
                for case, case_run in waiting.pop(run.key):
                    finish(case, case_run, outcome, False)
            if broken:
                executor.recover()
    except KeyboardInterrupt:  # the finished trials are recorded; the caller writes them out
        result.interrupted = True
        for fut in inflight:
            fut.cancel()
    finally:
        result.wall_s = time.monotonic() - wall0
    return result
