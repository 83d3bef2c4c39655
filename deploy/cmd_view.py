# SPDX-License-Identifier: Apache-2.0
"""``coloco view LOG [--port P] [--host H] [--speed S]``: serve a finished run's 3-D scene to Foxglove.

Foxglove connects to ``ws://HOST:PORT`` ("Open connection" → "Foxglove WebSocket"); the server
listens on 127.0.0.1 unless told otherwise and plays the run in simulated time until Ctrl-C.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "view",
        help="serve a run's 3-D scene over Foxglove's WebSocket protocol (open ws://127.0.0.1:PORT in Foxglove)",
        description="Build the run's scene in Foxglove's schemas (robots, bars, terrain, COM paths, plans, supports, "
        "targets, link delays, events) and play it over Foxglove's WebSocket protocol in simulated time, again and "
        "again, until Ctrl-C. Load deploy/foxglove/layout.json in Foxglove for the panels.",
    )
    p.add_argument("log", type=Path, help="MCAP log of a coloco run")
    p.add_argument("--port", type=int, default=8765, help="TCP port (default 8765; 0 = any free port)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--speed", type=float, default=1.0,
                   help="simulated seconds per wall second (default 1; 0 = as fast as possible)")
    p.add_argument("--passes", type=int, default=0, help="play the run this many times, then exit (default 0: "
                   "until Ctrl-C)")
    p.add_argument("--scene-hz", type=float, default=50.0, help="3-D scene rate, simulated Hz (default 50)")
    p.add_argument("--series-hz", type=float, default=1000.0, help="numeric series rate, simulated Hz (default 1000)")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from coloco.deploy.foxglove.view import ViewOptions, open_viewer
    from coloco.errors import ConfigError

    if args.speed < 0 or args.passes < 0 or not 0 <= args.port <= 65535:
        raise ConfigError("coloco view", "--speed/--passes/--port", "speed and passes must be ≥ 0, port in 0–65535")
    options = ViewOptions(host=args.host, port=args.port, speed=args.speed, passes=args.passes,
                          scene_hz=args.scene_hz, series_hz=args.series_hz)
    try:
        viewer = open_viewer(args.log, options)
    except ValueError as exc:
        raise ConfigError(str(args.log), "", str(exc)) from None
    except RuntimeError as exc:  # the SDK's server could not start (e.g. the port is taken)
        raise ConfigError("coloco view", "--host/--port", f"cannot serve on {args.host}:{args.port}: {exc}") from None
    url = f"ws://{args.host}:{viewer.port}"
    print(f"serving {args.log} on {url}")
    print(f"open it in Foxglove: Open connection → Foxglove WebSocket → {url}; layout: deploy/foxglove/layout.json")
    print("Ctrl-C to stop", flush=True)
    try:
        viewer.play()
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
    finally:
        viewer.close()
    return 0
