# SPDX-License-Identifier: Apache-2.0
"""``coloco replay LOG --component NAME``: re-run one component on its recorded inputs."""

from __future__ import annotations

import argparse
from pathlib import Path

from coloco.deploy.replay import replay


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "replay",
        help="feed a component its recorded inputs and compare its outputs with the log",
        description="Build a fresh instance of the component from the scenario in the log, drive it with "
        "exactly the deliveries the log recorded for it, and compare every message it publishes with the "
        "recorded one (wall-clock timing fields excepted). Exit status 0 if all match, 1 at the first mismatch.",
    )
    p.add_argument("log", type=Path, help="MCAP log of a coloco run")
    p.add_argument("--component", required=True, help="role name: supervisor, agent/<i> or simhost")
    p.add_argument("--tolerance", type=float, default=0.0, help="absolute tolerance for numbers (default: exact)")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    r = replay(args.log, args.component, args.tolerance)
    head = f"{r.component}: {r.ticks} ticks replayed, {r.inputs} inputs fed, {r.outputs_compared} outputs compared"
    if r.ok:
        print(f"{head}: all match")
        return 0
    print(f"{head}: MISMATCH at {r.mismatch}")
    return 1
