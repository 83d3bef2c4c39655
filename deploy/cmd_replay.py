# SPDX-License-Identifier: Apache-2.0
"""``coloco replay LOG --component NAME [--exact]``: re-run one component on its recorded inputs."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from coloco.deploy.replay import ReplayResult, replay


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "replay",
        help="feed a component its recorded inputs and compare its outputs with the log",
        description="Build a fresh instance of the component from the scenario in the log, drive it with "
        "exactly the deliveries the log recorded for it, and compare every message it publishes with the "
        "recorded one: each field within the bound its message type states (docs/LOGS.md), wall-clock "
        "timing fields excepted. Prints the first mismatch and every field's largest deviation over the "
        "whole replay. Exit status 0 if all match, 1 if the behaviour changed.",
    )
    p.add_argument("log", type=Path, help="MCAP log of a coloco run")
    p.add_argument("--component", required=True, help="role name: supervisor, agent/<i> or simhost")
    p.add_argument("--exact", action="store_true",
                   help="require equal values, solver iteration counts included (same machine and builds)")  # fmt: skip
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    r = replay(args.log, args.component, exact=args.exact)
    print(f"{r.component}: {r.ticks} ticks replayed, {r.inputs} inputs fed, {r.outputs_compared} outputs "
          f"compared{' (exact)' if args.exact else ''}: {r.verdict}")  # fmt: skip
    for line in deviation_lines(r):
        print(line)
    return 0 if r.ok else 1


def deviation_lines(r: ReplayResult) -> list[str]:
    """One line per field that deviated at all (largest deviation, bound, verdict, where), then a count."""
    rows = r.ledger.table()
    moved = [row for row in rows if row.max_abs > 0.0 or row.exceeded]
    lines = []
    for row in moved:
        bound = "—" if math.isinf(row.tolerance) else f"{row.tolerance:g} {row.unit}"
        lines.append(f"  {row.type}.{row.field}: largest deviation {row.max_abs:.3g} {row.unit} "
                     f"(bound {bound}): {row.verdict}; at {row.at}")  # fmt: skip
    if rows:
        lines.append(f"  {len(rows) - len(moved)} of {len(rows)} fields identical")
    return lines
