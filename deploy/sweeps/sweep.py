# SPDX-License-Identifier: Apache-2.0
"""``coloco sweep``: every run of a sweep spec on an executor, resumable, with one results table.

:func:`run_sweep` expands the spec (grid points × seeds), skips the runs whose folder already holds
their finished summary, runs the others seed by seed (:func:`seed_major`), at most
``executor.capacity`` at a time, and turns every run — finished, skipped, failed or crashed — into
one row. A run that fails is a row with its error; a worker that dies makes the runs it was
running re-run one at a time, and the one that dies again alone is a row with status ``crash``.
Nothing a run does ends the sweep; Ctrl-C (KeyboardInterrupt) does, returning the rows finished so
far with ``interrupted`` set.
"""

from __future__ import annotations

import concurrent.futures as cf
import sys
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from coloco.deploy.sweeps.sweep_executors import Executor
from coloco.deploy.sweeps.sweep_grid import expand
from coloco.deploy.sweeps.sweep_run import code_commit, finished_summary
from coloco.deploy.sweeps.sweep_select import Selection, selected_keys, start_order
from coloco.deploy.sweeps.sweep_spec import RunSpec, SweepSpec


@dataclass
class SweepResult:
    """The rows (one per grid point × seed, in grid order) and what happened to the runs."""

    rows: list[dict[str, Any]]
    executed: int = 0
    skipped: int = 0
    failed: int = 0
    crashed: int = 0
    wall_s: float = 0.0
    commit: str = "unknown"
    runs: list[RunSpec] = field(default_factory=list)
    not_selected: int = 0  # unfinished runs that ``select`` left out: not run, no row
    interrupted: bool = False  # stopped by Ctrl-C (or SIGTERM): ``rows`` holds the runs finished until then


def current_commit() -> str:
    """``git rev-parse HEAD`` of the coloco source tree (``+dirty`` if modified), or ``unknown``."""
    return code_commit()


def shown_path(path: str) -> str:
    """``path`` relative to the working directory if it lies below it (as the run folders are), else as is:
    a committed table then names files of the checkout, not of the machine that ran it."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return path


def row(spec: RunSpec, result: dict[str, Any], resumed: bool = False) -> dict[str, Any]:
    """One results row of run ``spec`` from the worker's result (or a resumed summary)."""
    out: dict[str, Any] = {
        "key": spec.key, "label": spec.label, "point": spec.point.label, "block": spec.point.block,
        "axes": spec.point.labels(), "values": {p: v.value for p, v in spec.point.choices}, "seed": spec.seed,
        "status": result["status"], "resumed": resumed, "scenario_file": shown_path(spec.scenario_file),
        "scenario_name": spec.scenario.get("name", ""), "folder": spec.run_dir, "commit": spec.commit,
        "error": result.get("error", ""), "wall_s": result.get("wall_s"),
    }  # fmt: skip
    summary = result.get("summary")
    if summary is None:
        return out
    sweep = summary.get("sweep", {})
    errors = summary.get("final_error_m") or []
    links = summary.get("links") or []
    wireless = [ln for ln in links if "simhost" not in (ln.get("from"), ln.get("to"))]
    roles = summary.get("roles") or {}
    age = (roles.get("supervisor") or {}).get("state_age_ms") or {}
    agents = [v for k, v in roles.items() if k.startswith("agent/") and isinstance(v, dict)]
    uncovered = [v.get("uncovered_samples", 0) for v in agents]
    out.update({
        "converged": bool(summary.get("converged")),
        "outcome": summary.get("outcome", ""),
        "tolerance_m": summary.get("tolerance_m"),
        "max_final_error_m": max(errors) if errors else None,
        "arrival_s": sweep.get("arrival_s"),
        "tracking_rms_m": sweep.get("tracking_rms_m"),
        "qp_failures": summary.get("qp_failures"),
        "sent": sum(ln.get("sent", 0) for ln in wireless),
        "dropped": sum(ln.get("dropped", 0) for ln in links),
        "wireless_delay_p50_ms": _median_delay(wireless),
        "cop_clipped_ticks": (roles.get("simhost") or {}).get("cop_clipped_ticks"),
        "state_age_max_ms": age.get("max"),
        "uncovered_samples_max": max(uncovered, default=None),
        "commit": sweep.get("commit", spec.commit),
        "wall_s": sweep.get("wall_s", out["wall_s"]),
        **_coupling_columns(summary),
    })
    return out


def _coupling_columns(summary: dict[str, Any]) -> dict[str, float | None]:
    """A full-order run's coupling and effort (None for reduced order): peak bar force, the largest
    per-edge RMS bar force and link drift (docs/CONTROLLER.md "Coupling figures"), the peak leg torque."""
    if "peak_bar_force_n" not in summary:
        return {"peak_bar_force_n": None, "rms_bar_force_max_n": None, "link_drift_max_m": None,
                "peak_leg_torque_nm": None}  # fmt: skip
    torque = summary.get("peak_torque_nm") or {}
    legs = [torque[j] for j in ("hip_roll", "hip_pitch", "knee") if j in torque]
    return {
        "peak_bar_force_n": summary.get("peak_bar_force_n"),
        "rms_bar_force_max_n": max(summary.get("rms_bar_force_n") or [], default=None),
        "link_drift_max_m": max(summary.get("link_drift_max_m") or [], default=None),
        "peak_leg_torque_nm": max(legs, default=None),
    }


def _median_delay(links: list[dict[str, Any]]) -> float | None:
    values = [ln["delay_ms"]["p50"] for ln in links if (ln.get("delay_ms") or {}).get("p50") is not None]
    return max(values) if values else None


class Progress:
    """One line per finished run on ``stream``: done/total, failures, skipped, elapsed, ETA."""

    def __init__(self, total: int, to_run: int, stream: TextIO | None = None):
        self.total, self.to_run = total, to_run
        self.stream = stream if stream is not None else sys.stderr
        self.done = self.executed = self.failed = self.instant = 0
        self.t0 = time.monotonic()

    def skipped(self, rows: int, runs: int) -> None:
        self.done += rows
        if rows:
            self._say(f"{rows} rows ({runs} runs) already finished in the output folder: skipped")

    def finished(self, rows: list[dict[str, Any]]) -> None:
        self.done += len(rows)
        self.executed += 1
        r = rows[0]
        self.instant += not r.get("wall_s")  # nothing ran (invalid grid point): no time to extrapolate
        if r["status"] != "ok":
            self.failed += 1
            verdict = f"{r['status'].upper()}: {r['error']}"
        else:
            verdict = "converged" if r.get("converged") else f"not converged ({r.get('outcome', '')})"
        elapsed = time.monotonic() - self.t0
        left = self.to_run - self.executed
        timed = self.executed - self.instant
        eta = elapsed / timed * left if timed else 0.0
        self._say(f"[{self.done:>{len(str(self.total))}}/{self.total}] {self.failed} failed · "
                  f"{_clock(elapsed)} elapsed · ETA {_clock(eta)} · {r['key']} {r['label']}: {verdict}")  # fmt: skip

    def _say(self, text: str) -> None:
        print(text, file=self.stream, flush=True)


def _clock(seconds: float) -> str:
    m, s = divmod(round(seconds), 60)
    h, m = divmod(m, 60)
    return f"{h}h{m:02d}m{s:02d}s" if h else f"{m}m{s:02d}s"


def seed_major(runs: Iterable[RunSpec], seeds: Sequence[int]) -> list[RunSpec]:
    """``runs`` in the order they should start: seed by seed, each seed's grid points in grid order.

    A sweep cut off part-way (or grown by more seeds) then holds whole seeds: every grid point has
    the same number of finished runs, so its rates compare like with like.
    """
    return start_order(list(runs), seeds, "seed")


def run_sweep(
    spec: SweepSpec,
    out: Path,
    executor: Executor,
    *,
    force: bool = False,
    log: TextIO | None = None,
    on_rows: Callable[[list[dict[str, Any]]], None] | None = None,
    select: Selection | None = None,
    order: str = "seed",
) -> SweepResult:
    """Run the sweep into ``out``; returns every row. ``force`` re-runs finished runs too.

    ``select`` (``--only``, :mod:`coloco.deploy.sweeps.sweep_select`) limits what is started (and what
    ``force`` re-runs): a finished run outside it is still a resumed row, an unfinished one is not run and
    has no row. ``order`` is ``seed`` (:func:`seed_major`) or ``point`` (all seeds of a grid point, grid
    point by grid point).

    Progress goes to ``log`` (default stderr), one line per finished run.

    ``on_rows(rows_so_far)`` is called after each finished run (e.g. to refresh results.csv).
    """
    wall0 = time.monotonic()
    commit = current_commit()
    runs = expand(spec, out, commit)
    by_key: dict[str, list[int]] = {}
    for i, r in enumerate(runs):
        by_key.setdefault(r.key, []).append(i)
    rows: list[dict[str, Any] | None] = [None] * len(runs)
    result = SweepResult(rows=[], commit=commit, runs=runs)
    todo: deque[RunSpec] = deque()
    invalid: list[RunSpec] = []
    chosen = selected_keys(runs, select) if select else {r.key for r in runs}
    left_out = 0  # rows of the runs that ``select`` leaves out and that have not finished
    for indices in by_key.values():
        first = runs[indices[0]]
        picked = first.key in chosen
        done = None if (force and picked) or first.error is not None else finished_summary(first)
        if not picked and done is None:
            result.not_selected += 1
            left_out += len(indices)
        elif first.error is not None:
            invalid.append(first)
        elif done is None:
            todo.append(first)
        else:
            for i in indices:
                rows[i] = row(runs[i], {"status": "ok", "summary": done}, resumed=True)
            result.skipped += 1
    todo = deque(start_order(list(todo), spec.seeds, order))
    progress = Progress(len(runs) - left_out, len(todo) + len(invalid), log)
    progress.skipped(sum(r is not None for r in rows), result.skipped)

    def record(spec: RunSpec, outcome: dict[str, Any], ran: bool = True) -> None:
        new = [row(runs[i], outcome) for i in by_key[spec.key]]
        for i, r in zip(by_key[spec.key], new, strict=True):
            rows[i] = r
        result.executed += ran
        result.failed += outcome["status"] == "error"
        result.crashed += outcome["status"] == "crash"
        progress.finished(new)
        if on_rows is not None:
            on_rows([r for r in rows if r is not None])

    for s in invalid:  # nothing to run: the grid point does not resolve
        record(s, {"key": s.key, "status": "error", "error": s.error, "wall_s": 0.0}, ran=False)
    quarantine: deque[RunSpec] = deque()
    inflight: dict[cf.Future[dict[str, Any]], tuple[RunSpec, bool]] = {}
    try:
        _loop(todo, quarantine, inflight, executor, record)
    except KeyboardInterrupt:  # finished runs are in their folders and rows; the caller reports them
        result.interrupted = True
        for fut in inflight:
            fut.cancel()
    finally:
        result.rows = [r for r in rows if r is not None]
        result.wall_s = time.monotonic() - wall0
    return result


def _loop(todo: deque[RunSpec], quarantine: deque[RunSpec],
          inflight: dict[cf.Future[dict[str, Any]], tuple[RunSpec, bool]], executor: Executor,
          record: Callable[[RunSpec, dict[str, Any]], None]) -> None:  # fmt: skip
    """Keep ``executor.capacity`` runs in flight until none is left; a worker that dies makes its runs
    re-run one at a time (``quarantine``), and the one that dies alone is recorded as a crash."""
    while todo or quarantine or inflight:
        if quarantine:  # after a worker died: its runs one at a time, to find the culprit
            if not inflight:
                s = quarantine.popleft()
                inflight[executor.submit(s)] = (s, True)
        else:
            while todo and len(inflight) < executor.capacity:
                s = todo.popleft()
                inflight[executor.submit(s)] = (s, False)
        finished, _ = cf.wait(list(inflight), return_when=cf.FIRST_COMPLETED)
        broken = False
        for fut in finished:
            s, alone = inflight.pop(fut)
            try:
                outcome = fut.result()
            except BaseException as exc:  # the worker died, not the run (execute_run never raises)
                if isinstance(exc, KeyboardInterrupt):
                    raise
                broken = True
                if alone:
                    record(s, {"key": s.key, "status": "crash", "error": f"worker died: {type(exc).__name__}: "
                               f"{exc}".splitlines()[0]})  # fmt: skip
                else:
                    quarantine.append(s)
                continue
            record(s, outcome)
        if broken:
            executor.recover()
