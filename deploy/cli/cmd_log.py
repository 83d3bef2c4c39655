# SPDX-License-Identifier: Apache-2.0
"""Run-log sub-commands: ``coloco inspect``, ``coloco export``, ``coloco repair``, ``coloco predictions``.

- ``coloco inspect LOG [--json]`` — channels, per-link sent/delivered/dropped/delays, rejections,
  events; says so when the log was not closed (a killed run).
- ``coloco export LOG --format json --out OUT`` — an MCAP with the run's messages as JSON.
- ``coloco export LOG --format foxglove --out OUT`` — the run's 3-D scene, series and events in
  Foxglove's schemas (:mod:`coloco.deploy.foxglove.export`).
- ``coloco repair LOG --out OUT`` — rewrite a truncated log as a closed, indexed MCAP.
- ``coloco predictions LOG [--json]`` — how well the leader's planner knew the team's state at
  each planning event, per predictor (:mod:`coloco.deploy.run.prediction_check`).

Exit status 0 on success (also for a truncated log that could be read), 2 for a missing or
non-MCAP input (via :class:`~coloco.errors.ConfigError`).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from coloco.bus.log_reader import export_json, inspect, repair
from coloco.outputs import check_out_file


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``inspect``, ``export``, ``repair`` and ``predictions`` sub-commands."""
    p = subparsers.add_parser("inspect", help="summarise a run log: channels, link fates and delays, rejections",
                              description="Summarise a run log (complete or truncated).")
    p.add_argument("log", metavar="LOG", type=Path, help="run log (.mcap)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run_inspect)

    p = subparsers.add_parser("export", help="convert a run log for Foxglove: its messages as JSON, or its 3-D scene",
                              description="json: an MCAP whose messages are the run's, as JSON with JSON schemas. "
                                          "foxglove: an MCAP of the run's 3-D scene (foxglove.SceneUpdate, "
                                          "foxglove.FrameTransforms), numeric series and event log (foxglove.Log) "
                                          "that Foxglove opens with the 3-D panel working.")
    p.add_argument("log", metavar="LOG", type=Path, help="run log (.mcap)")
    p.add_argument("--format", choices=["json", "foxglove"], default="json", help="what to write (default json)")
    p.add_argument("--out", metavar="OUT", type=Path, required=True, help="output file (.mcap)")
    p.add_argument("--scene-hz", type=float, default=50.0, help="foxglove: 3-D scene rate, simulated Hz (default 50)")
    p.add_argument("--series-hz", type=float, default=1000.0,
                   help="foxglove: numeric series rate, simulated Hz (default 1000)")
    p.set_defaults(func=run_export)

    p = subparsers.add_parser("repair", help="close a truncated run log (keeps every complete chunk)",
                              description="Rewrite a run log, truncated or not, as a closed, indexed MCAP.")
    p.add_argument("log", metavar="LOG", type=Path, help="run log (.mcap)")
    p.add_argument("--out", metavar="OUT", type=Path, required=True, help="output file (.mcap)")
    p.set_defaults(func=run_repair)

    p = subparsers.add_parser("predictions", help="the leader's stale-state predictions against the robots' states",
                              description="At every planning event of a leader-deployment log: the error of the "
                                          "state the plan started from, and of other predictors from the same "
                                          "held reports, against each agent's own state at the domain start.")
    p.add_argument("log", metavar="LOG", type=Path, help="run log (.mcap)")
    p.add_argument("--json", action="store_true", help="print the statistics as JSON")
    p.add_argument("--max-gap-ms", type=float, default=2.0,
                   help="skip events without an agent report this close before the domain start (default 2)")
    p.set_defaults(func=run_predictions)


def run_predictions(args: argparse.Namespace, out: TextIO | None = None) -> int:
    """``coloco predictions``: the predictor comparison (a table, or JSON with ``--json``)."""
    from coloco.deploy.run.prediction_check import check_predictions, format_check  # the planner stack, on demand

    out = out or sys.stdout
    check = check_predictions(args.log, args.max_gap_ms)  # a missing or non-MCAP log: ConfigError
    if args.json:
        json.dump(check.summary(), out, indent=2)
        out.write("\n")
    else:
        out.write(format_check(check, args.log))
    return 0


def run_inspect(args: argparse.Namespace, out: TextIO | None = None) -> int:
    """``coloco inspect``: print the summary (a table, or JSON with ``--json``)."""
    out = out or sys.stdout
    summary = inspect(args.log)
    if args.json:
        json.dump(summary, out, indent=2)
        out.write("\n")
    else:
        out.write(format_summary(summary))
    return 0


def run_export(args: argparse.Namespace, out: TextIO | None = None) -> int:
    """``coloco export``: write the JSON-encoded copy, or the Foxglove scene."""
    out = out or sys.stdout
    check_out_file(args.out, inputs=[args.log])
    if getattr(args, "format", "json") == "foxglove":
        from coloco.deploy.foxglove.export import export_foxglove  # foxglove-sdk, on demand
        from coloco.errors import ConfigError

        try:
            counts = export_foxglove(args.log, args.out, args.scene_hz, args.series_hz)
        except ValueError as exc:
            raise ConfigError(str(args.log), "--scene-hz/--series-hz", str(exc)) from None
        out.write(f"wrote {args.out}: {counts['messages']} Foxglove messages on {counts['channels']} channels "
                  f"(open it in Foxglove with deploy/foxglove/layout.json)\n")
    else:
        counts = export_json(args.log, args.out)
        out.write(f"wrote {args.out}: {counts['messages']} messages on {counts['channels']} channels as JSON\n")
    if not counts["source_complete"]:
        out.write(f"note: {args.log} was not closed ({counts['stop_reason']}); exported what it holds\n")
    return 0


def run_repair(args: argparse.Namespace, out: TextIO | None = None) -> int:
    """``coloco repair``: write the closed, indexed copy."""
    out = out or sys.stdout
    check_out_file(args.out, inputs=[args.log])
    counts = repair(args.log, args.out)
    state = "was already closed" if counts["source_complete"] else f"was not closed ({counts['stop_reason']})"
    out.write(f"{args.log} {state}; wrote {args.out}: {counts['messages']} messages on "
              f"{counts['channels']} channels, closed and indexed\n")
    if counts["bad_chunks"]:
        out.write(f"warning: skipped {counts['bad_chunks']} damaged chunks\n")
    return 0


def format_summary(s: dict[str, Any]) -> str:
    """The human-readable form of :func:`coloco.bus.log_reader.inspect`'s summary."""
    lines = [f"log {s['path']}"]
    if s["complete"]:
        lines.append("  closed normally")
    else:
        lines.append(f"  log was not closed (truncated after {s['messages']} messages): {s['stop_reason']}")
    run = s["metadata"].get("coloco.run", {})
    facts = [f"run {run.get('run_id', '?')}", f"seed {run.get('seed', '?')}", f"git {run.get('git_commit', '?')[:12]}"]
    if run.get("git_dirty") == "true":
        facts[-1] += " (dirty)"
    facts += [f"{s['messages']} messages", f"{s['chunks']} chunks", f"{s['bytes'] / 1e6:.2f} MB"]
    if s["ticks"]:
        first, last = s["ticks"]["first"], s["ticks"]["last"]
        facts.append(f"ticks {first}–{last} ({(last - first + 1) / 1000:.3f} s simulated)")
    lines.append("  " + ", ".join(facts))
    if s["bad_chunks"]:
        lines.append(f"  warning: {s['bad_chunks']} damaged chunks skipped")

    lines += ["", "channels"]
    lines += _table(["KEY", "MESSAGES", "BYTES/MSG", "TYPES"],
                    [[c["key"], c["messages"], round(c["bytes"] / max(c["messages"], 1)), ", ".join(c["types"])]
                     for c in s["channels"]], right={1, 2})  # fmt: skip
    lines += ["", "links (delays in simulated ms)"]
    rows = []
    for link in s["links"]:
        d = link["delay_ms"] or {}
        rows.append([link["from"], link["to"], link["key"], link["sent"], link["delivered"], link["dropped"],
                     link["duplicated"], *(_num(d.get(k)) for k in ("min", "p50", "p99", "max"))])
    lines += _table(["FROM", "TO", "KEY", "SENT", "DELIVERED", "DROPPED", "DUP", "MIN", "P50", "P99", "MAX"], rows,
                    right=set(range(3, 11)))
    lines += ["", "rejected"]
    rows = [[key, reason, n] for key, reasons in s["rejected"].items() for reason, n in reasons.items()]
    lines += _table(["KEY", "REASON", "COUNT"], rows, right={2})
    lines += ["", "events"]
    rows = [[e.get("tick", ""), e.get("kind", ""), _short(json.dumps(e.get("detail", {}), sort_keys=True))]
            for e in s["events"]]
    lines += _table(["TICK", "KIND", "DETAIL"], rows, right={0})
    return "\n".join(lines) + "\n"


def _table(headers: Sequence[str], rows: Sequence[Sequence[Any]], right: set[int]) -> list[str]:
    if not rows:
        return ["  (none)"]
    cells = [list(map(str, headers)), *([str(c) for c in row] for row in rows)]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    return ["  " + "  ".join(c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths,
            strict=True))).rstrip() for r in cells]


def _num(value: float | int | None) -> str:
    if value is None:
        return "-"
    return str(int(value)) if float(value).is_integer() else f"{value:.2f}"


def _short(text: str, limit: int = 80) -> str:
    return text if len(text) <= limit else text[: limit - 1] + "…"
