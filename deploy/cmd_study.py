# SPDX-License-Identifier: Apache-2.0
"""``coloco study SPEC.yaml | reduced | report``: the paper's studies, one command each (docs/STUDIES.md).

- ``coloco study SPEC.yaml [--jobs N] [--out DIR] [--quick] [--dry-run] [--force] [--quiet] [--no-figures]``:
  a bisect study (:mod:`coloco.deploy.study_bisect`) into ``studies/<name>/`` (``--quick``: the
  spec's quick variant, into ``<out>-quick``).
- ``coloco study reduced [--out DIR] [--quick]``: the reduced-order study (:mod:`coloco.deploy.study_reduced`).
- ``coloco study report [--out docs/RESULTS.md] [--registry deploy/studies/report.yaml]``: regenerate
  docs/RESULTS.md from the output folders (:mod:`coloco.deploy.results_doc`).
"""

from __future__ import annotations

import argparse
import io
import shlex
import sys
from pathlib import Path

from coloco.deploy.cmd_sweep import add_run_options, start, stoppable
from coloco.deploy.study_bisect import Bisection, run_study, summary_text
from coloco.deploy.study_spec import BisectSpec, load_study, trial_run
from coloco.deploy.sweep import current_commit
from coloco.deploy.sweep_run import finished_summary
from coloco.outputs import check_out_dir, check_out_file

#: Registry of docs/RESULTS.md's sections.
REGISTRY = Path("deploy/studies/report.yaml")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "study",
        help="run one of the paper's studies (bisect spec, 'reduced'), or 'report' to regenerate docs/RESULTS.md",
        description="coloco study SPEC.yaml: bisect every case of the spec (largest value that succeeds), trials "
        "in OUT/runs/<key>/ (resumable), tables and a figure in OUT (default studies/<name>/). "
        "coloco study reduced: the reduced-order study. coloco study report: write docs/RESULTS.md from the "
        "studies' and sweeps' output folders. Exit status 0, 1 if a trial failed to run, 2 on a bad spec.",
    )
    p.add_argument("spec", help="bisect spec YAML file, or 'reduced', or 'report'")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default studies/<name>; with report: the Markdown file, default "
                   "docs/RESULTS.md)")  # fmt: skip
    p.add_argument("--quick", action="store_true", help="the spec's quick: variant, into <out>-quick")
    p.add_argument("--dry-run", action="store_true", help="list the cases and their first trials; run nothing")
    p.add_argument("--registry", type=Path, default=REGISTRY, help="with report: the section registry")
    add_run_options(p, "trials")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    if args.jobs is not None and args.jobs < 1:
        print(f"coloco study: error: --jobs must be ≥ 1, got {args.jobs}", file=sys.stderr)
        return 2
    if args.spec == "report" and not Path(args.spec).exists():
        from coloco.deploy.results_doc import write_results_doc

        path = write_results_doc(args.registry, check_out_file(args.out or Path("docs/RESULTS.md")))
        print(f"wrote {path}")
        return 0
    if args.spec == "reduced" and not Path(args.spec).exists():
        from coloco.deploy.study_reduced import run_reduced_study

        out = check_out_dir(_out(args, "reduced"))
        command = ["coloco", "study", "reduced"] + (["--quick"] if args.quick else []) + _out_arg(args)
        info = run_reduced_study(out, shlex.join(command), quick=args.quick, figures=not args.no_figures,
                                 log=io.StringIO() if args.quiet else sys.stderr)  # fmt: skip
        print(f"reduced: {info['trials']} runs, {info['wall_s']:.0f} s wall; wrote {out}/results.md")
        return 0
    spec = load_study(args.spec, quick=args.quick)
    out = _out(args, spec.name.removesuffix("-quick"))
    if args.dry_run:
        print(dry_run(spec, out))
        return 0
    check_out_dir(out)
    executor = start(args, out)
    if executor is None:
        return 2
    if not args.quiet:
        print(f"coloco study {spec.name}: {len(spec.cases)} cases, {executor.capacity} trials at a time, into {out}/",
              file=sys.stderr, flush=True)  # fmt: skip
    with stoppable(executor):
        result = run_study(spec, out, executor, force=args.force, log=io.StringIO() if args.quiet else None)
        if result.interrupted:
            print(f"coloco study {spec.name}: interrupted; waiting for the trials in flight to end (their folders "
                  "are resumed next time), then writing what finished", file=sys.stderr, flush=True)  # fmt: skip
    from coloco.deploy.study_report import write_study

    command = ["coloco", "study", str(args.spec)] + (["--quick"] if args.quick else []) + _out_arg(args)
    if args.jobs is not None:
        command += ["--jobs", str(args.jobs)]
    write_study(out, spec, result, shlex.join(command), figures=not args.no_figures)
    unit = f" {spec.unit}" if spec.unit else ""
    for case in spec.cases:
        print(f"  {case.label}: {summary_text(result.bisections[case.label], unit)}")
    print(f"{spec.name}: {len(result.trials)} trials ({result.executed} run, {result.resumed} reused, "
          f"{result.failed} failed to run); {result.wall_s:.0f} s wall; wrote {out}/results.md")  # fmt: skip
    if result.interrupted:
        print("  INTERRUPTED: the cases marked 'running' are not done; the same command resumes them")
        return 130
    return 0 if result.failed == 0 else 1


def _out(args: argparse.Namespace, name: str) -> Path:
    out = args.out or Path("studies") / name
    return out.with_name(out.name + "-quick") if args.quick else out


def _out_arg(args: argparse.Namespace) -> list[str]:
    return ["--out", str(args.out)] if args.out is not None else []


def dry_run(spec: BisectSpec, out: Path) -> str:
    """Per case: its scenario, the bracket, the most trials it can take, and whether its first trial is done."""
    commit = current_commit()
    unit = f" {spec.unit}" if spec.unit else ""
    most = 2 + max(1, spec.steps - 1).bit_length()
    lines = [f"{spec.name}: bisection of {spec.variable_label} in [{spec.lo:g}, {spec.hi:g}]{unit} to "
             f"{spec.resolution:g}{unit}, ≤ {most} trials per case, into {out}/"]  # fmt: skip
    for case in spec.cases:
        first = Bisection(spec.lo, spec.case_hi(case), spec.resolution).next_value()
        run = trial_run(spec, case, first if first is not None else spec.case_hi(case), out, commit)
        state = f"invalid: {run.error}" if run.error else ("done" if finished_summary(run) else "to run")
        lines.append(f"  {case.label}: {Path(case.scenario).name} {dict(case.overrides) or ''} — first trial "
                     f"{spec.variable} = {spec.case_hi(case):g}{unit} ({run.key}) [{state}]")  # fmt: skip
    return "\n".join(lines)
