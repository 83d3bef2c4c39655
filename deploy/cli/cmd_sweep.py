# SPDX-License-Identifier: Apache-2.0
"""``coloco sweep SPEC [--jobs N] [--out DIR] [--dry-run]``: a grid of co-simulation runs (docs/SWEEPS.md)."""

from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
import io
import json
import shlex
import signal
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from coloco.deploy.sweeps.study_report import machine
from coloco.deploy.sweeps.sweep import SweepResult, current_commit, run_sweep
from coloco.deploy.sweeps.sweep_executors import EXECUTORS, Executor, ExecutorUnavailableError, make_executor
from coloco.deploy.sweeps.sweep_grid import expand
from coloco.deploy.sweeps.sweep_report import unique_runs, worker_seconds, write_report, write_results_csv
from coloco.deploy.sweeps.sweep_run import finished_summary
from coloco.deploy.sweeps.sweep_select import ORDERS, Selection, SelectionError, parse_only
from coloco.deploy.sweeps.sweep_spec import SweepSpec, load_spec
from coloco.outputs import check_out_dir

#: Shortest wall time between two refreshes of results.csv while the sweep runs, s.
REFRESH_S = 5.0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a grid of co-simulation runs in parallel (resumable), write a results table and figures",
        description="Expand the sweep spec (grid points × seeds), run every run that OUT/runs/<key>/ does not "
        "already hold, and write OUT/results.csv, points.csv, results.md and figures. A failing run is a row "
        "with its error. Exit status 0 if no run failed, 1 if some did, 2 on a bad spec.",
    )
    p.add_argument("spec", type=Path, help="sweep spec YAML file")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: sweeps/<spec name>)")
    p.add_argument("--dry-run", action="store_true", help="list the runs and what would be done; run nothing")
    p.add_argument("--only", action="append", default=[], metavar="KEY=LABEL[,LABEL…]",
                   help="start only the runs whose axis KEY (or 'block', 'seed') has one of these labels; "
                   "repeatable (every key must match); finished runs outside it are still reported")
    p.add_argument("--order", choices=ORDERS, default="seed",
                   help="start seed by seed (default: a cut-off sweep holds whole seeds) or grid point by grid "
                   "point (all seeds of a point first: it holds whole points)")  # fmt: skip
    add_run_options(p, "runs")
    p.set_defaults(func=main)


def add_run_options(p: argparse.ArgumentParser, noun: str) -> None:
    """--jobs, --executor, --address, --force, --no-figures and --quiet (``noun``: runs or trials)."""
    p.add_argument("--jobs", "-j", type=int, default=None, help=f"{noun} at a time (default: CPU cores)")
    p.add_argument("--executor", choices=EXECUTORS, default="local",
                   help=f"where {noun} execute: local process pool (default), inline (this process), "
                   "or dask (needs its package; docs/SWEEPS.md)")  # fmt: skip
    p.add_argument("--address", default=None, help="cluster address for --executor dask")
    p.add_argument("--force", action="store_true", help=f"re-run {noun} that are already finished")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress lines")


def main(args: argparse.Namespace) -> int:
    spec = load_spec(args.spec)
    if args.jobs is not None and args.jobs < 1:
        print(f"coloco sweep: error: --jobs must be ≥ 1, got {args.jobs}", file=sys.stderr)
        return 2
    out = args.out or Path("sweeps") / spec.name
    try:
        select = parse_only(args.only, spec, expand(spec, out))
    except SelectionError as exc:
        print(f"coloco sweep: error: {exc}", file=sys.stderr)
        return 2
    if args.dry_run:
        print(dry_run(spec, out, select))
        return 0
    check_out_dir(out)
    executor = start(args, out)
    if executor is None:
        return 2
    log = io.StringIO() if args.quiet else sys.stderr
    if not args.quiet:
        print(f"coloco sweep {spec.name}: {args.executor} executor, {executor.capacity} at a time, into {out}/",
              file=sys.stderr, flush=True)  # fmt: skip
    last = [0.0]

    def refresh(rows: list[dict[str, Any]]) -> None:
        if time.monotonic() - last[0] >= REFRESH_S:
            last[0] = time.monotonic()
            write_results_csv(out / "results.csv", spec, rows)

    with stoppable(executor):
        result = run_sweep(spec, out, executor, force=args.force, log=log, on_rows=refresh, select=select,
                           order=args.order)  # fmt: skip
        if result.interrupted:
            print(f"coloco sweep {spec.name}: interrupted; waiting for the runs in flight to end (their folders "
                  "are resumed next time), then writing the tables of the finished runs", file=sys.stderr, flush=True)
    info = _info(args, spec, out, result, executor.capacity)
    figures = write_report(out, spec, result.rows, info, figures=not args.no_figures)
    (out / "sweep.json").write_text(json.dumps(info, indent=2) + "\n")
    print(f"{spec.name}: {len(result.rows)} rows; {result.executed} runs executed, {result.skipped} already done, "
          f"{result.failed} failed, {result.crashed} crashed; {info['wall']} wall"
          + (f"; {result.not_selected} unfinished runs not selected by --only" if select else ""))  # fmt: skip
    print(f"  wrote {out}/results.csv, points.csv, results.md" + (f" and {len(figures)} figures" if figures else ""))
    if result.interrupted:
        print(f"  INTERRUPTED: {info['finished_runs']} of {info['total_runs']} runs finished; the same command resumes")
        return 130
    return 0 if result.failed + result.crashed == 0 else 1


@contextlib.contextmanager
def stoppable(executor: Executor) -> Iterator[None]:
    """Inside: SIGTERM raises KeyboardInterrupt as Ctrl-C does (the sweep or study stops and writes what
    finished). On leaving: the executor is shut down, waiting for the runs in flight unless a second
    Ctrl-C says not to."""
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        with contextlib.suppress(KeyboardInterrupt):
            executor.shutdown()


def _interrupt(signum: int, _frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def start(args: argparse.Namespace, out: Path) -> Executor | None:
    """The executor that ``--executor``, ``--jobs`` and ``--address`` ask for, with ``out`` created and
    holding a copy of the spec; None (after one line on stderr) if that executor is unavailable."""
    try:
        executor = make_executor(args.executor, args.jobs, args.address)
    except ExecutorUnavailableError as exc:
        print(f"coloco {args.command}: error: {exc}", file=sys.stderr)
        return None
    out.mkdir(parents=True, exist_ok=True)
    (out / "spec.yaml").write_text(Path(args.spec).read_text())
    return executor


def _info(args: argparse.Namespace, spec: SweepSpec, out: Path, result: SweepResult, capacity: int) -> dict[str, Any]:
    """sweep.json: the invocation (command, commit, date, counts, wall time, machine), the commits the
    runs were made with, their worker time and ``rerun_s`` = worker time / ``capacity``, the wall
    time a rerun from scratch would take at this capacity (a resumed invocation's own wall time says
    nothing about that)."""
    runs = unique_runs(result.rows)
    worker_s = worker_seconds(result.rows)
    commits = list(dict.fromkeys(str(r["commit"]) for r in runs if r.get("status") == "ok" and r.get("commit")))
    command = ["coloco", "sweep", str(args.spec)]
    if args.jobs is not None:
        command += ["--jobs", str(args.jobs)]
    if args.out is not None:
        command += ["--out", str(args.out)]
    if args.executor != "local":
        command += ["--executor", args.executor]
    selection = [f"--only {item}" for item in args.only] + (["--order point"] if args.order == "point" else [])
    return {
        "spec": str(args.spec), "name": spec.name, "command": shlex.join(command), "commit": result.commit,
        "date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"), "executed": result.executed,
        "skipped": result.skipped, "failed": result.failed, "crashed": result.crashed, "rows": len(result.rows),
        "wall_s": result.wall_s, "wall": f"{result.wall_s:.0f} s", "out": str(out), "machine": machine(),
        "commits": commits or [result.commit], "worker_s": worker_s, "rerun_s": worker_s / max(capacity, 1),
        "interrupted": result.interrupted, "finished_runs": len(runs), "total_runs": len({r.key for r in result.runs}),
        "selection": " ".join(selection), "not_selected": result.not_selected,
    }  # fmt: skip


def dry_run(spec: SweepSpec, out: Path, select: Selection | None = None) -> str:
    """What the sweep would do: one line per row (key, state, label) and the counts; with ``select``
    (``--only``), the unfinished runs it leaves out read ``not selected``."""
    runs = expand(spec, out, current_commit())
    chosen = {r.key for r in runs if select is None or not select or select.row_matches(r)}
    seen: dict[str, str] = {}
    lines, counts = [], {"run": 0, "done": 0, "invalid": 0, "same as": 0, "not selected": 0}
    for r in runs:
        if r.key in seen:
            state = f"same as {seen[r.key]}"
            counts["same as"] += 1
        elif r.error is not None:
            state = f"invalid: {r.error}"
            counts["invalid"] += 1
        elif finished_summary(r) is not None:
            state = "done"
            counts["done"] += 1
        elif r.key not in chosen:
            state = "not selected"
            counts["not selected"] += 1
        else:
            state = "to run"
            counts["run"] += 1
        seen.setdefault(r.key, r.label)
        lines.append(f"{r.key}  {r.label}  [{state}]")
    lines.append(f"{spec.name}: {len(runs)} rows = {len(runs) // len(spec.seeds)} grid points × {len(spec.seeds)} "
                 f"seeds; {counts['run']} to run, {counts['done']} already done in {out}/, {counts['invalid']} "
                 f"invalid, {counts['same as']} identical to an earlier row (run once)"
                 + (f", {counts['not selected']} not selected by --only" if select else ""))  # fmt: skip
    return "\n".join(lines)
