# SPDX-License-Identifier: Apache-2.0
"""``coloco launch SCENARIO [--net PROFILE] [--out DIR]``: the co-simulation, one process per role."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from coloco.deploy.run.launch import LaunchOptions, launch
from coloco.stats import median_p99


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "launch",
        help="run a scenario as a co-simulation (processes over Zenoh, or in-process)",
        description="Start every role of the scenario (simhost, supervisor, agents, recorder), run it in "
        "lockstep with the network profile's emulated links, and write runs/<run_id>/ (log.mcap, "
        "summary.json, trajectory.csv, plots). Exit status 0 if the run converged, 1 if not, 2 on bad input, "
        "130 if interrupted (Ctrl-C): the processes are stopped in order and the log is closed, also during "
        "start-up.",
    )
    p.add_argument("scenario", type=Path, help="scenario YAML file")
    p.add_argument("--net", type=Path, default=None, help="network profile YAML (overrides the scenario's)")
    p.add_argument("--out", type=Path, default=None, help="write the run into this folder itself")
    p.add_argument("--runs-dir", type=Path, default=Path("runs"), help="parent of runs/<run_id>/ (default: runs)")
    p.add_argument("--seed", type=int, default=None, help="override the network profile's seed")
    p.add_argument("--in-process", action="store_true", help="all roles in this process (in-memory bus)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="print only the summary")
    p.add_argument("--live", type=int, nargs="?", const=8765, default=None, metavar="PORT",
                   help="serve the run's 3-D scene while it runs over Foxglove's WebSocket protocol on "
                   "ws://127.0.0.1:PORT (default port 8765; 0 = any free port); the run never waits for it")
    p.add_argument("--live-host", default="127.0.0.1",
                   help="address the live view listens on (default 127.0.0.1: this machine only)")
    p.add_argument("--listen", default=None, metavar="ENDPOINT",
                   help="where the run's Zenoh hub listens, e.g. tcp/127.0.0.1:7447 (default: a free port on "
                   "127.0.0.1); roles on other hosts connect there")
    p.add_argument("--remote", action="append", default=[], metavar="ROLE",
                   help="a role served from another host with `coloco serve ROLE --connect … --run RUN_ID` instead "
                   "of started here (repeatable; needs --listen)")
    p.add_argument("--remote-timeout", type=float, default=120.0, metavar="S",
                   help="how long to wait for the remote roles once the local ones have joined, s (default 120)")
    p.add_argument("--zenoh-config", type=Path, default=None, metavar="HUB.yaml",
                   help="hub-side Zenoh settings file (deploy/multihost/hub-*.yaml: listen endpoints, TLS, ACL); "
                   "--listen overrides its listen/endpoints")
    p.add_argument("--run-id", default=None, help="the run id (default: <scenario name>-<UTC time>-<random>)")
    p.set_defaults(func=main)


def _endpoints(args: argparse.Namespace) -> Any:
    """The hub's endpoints from --zenoh-config and --listen (None: coloco's loopback default)."""
    if args.zenoh_config is None and args.listen is None:
        return None
    import dataclasses

    from coloco.bus.zenoh_config import ZenohEndpoints
    from coloco.bus.zenoh_files import endpoints_from_files
    from coloco.errors import ConfigError

    endpoints = endpoints_from_files(hub=args.zenoh_config) if args.zenoh_config else ZenohEndpoints()
    if args.listen is not None:
        proto, _, address = args.listen.partition("/")
        host, _, port = address.rpartition(":")
        if not proto or not host or not port.isdigit():
            raise ConfigError("coloco launch", "--listen", f"{args.listen!r}: expected PROTOCOL/HOST:PORT, e.g. "
                              "tcp/127.0.0.1:7447")  # fmt: skip
        endpoints = dataclasses.replace(endpoints, hub_listen=(args.listen,))
    return endpoints


def _live_options(args: argparse.Namespace) -> Any:
    if args.live is None:
        return None
    from coloco.deploy.foxglove.live import LiveOptions
    from coloco.errors import ConfigError

    if not 0 <= args.live <= 65535:
        raise ConfigError("coloco launch", "--live", f"port must be in 0–65535, got {args.live}")
    return LiveOptions(host=args.live_host, port=args.live)


def main(args: argparse.Namespace) -> int:
    options = LaunchOptions(
        transport="memory" if args.in_process else "processes",
        out=args.out,
        runs_dir=args.runs_dir,
        net=args.net,
        seed=args.seed,
        plots=not args.no_plots,
        live=_live_options(args),
        endpoints=_endpoints(args),
        remote=tuple(args.remote),
        remote_timeout_s=args.remote_timeout,
        run_id=args.run_id,
    )

    tty = sys.stderr.isatty()
    last_line = [0.0]

    def progress(msg: str) -> None:
        if not msg.startswith(("\r", "\n")):
            print(msg, file=sys.stderr, flush=True)
        elif tty:  # the simulated-time progress line, rewritten in place
            print(msg, end="", file=sys.stderr, flush=True)
        elif msg.startswith("\r") and time.monotonic() - last_line[0] >= 10.0:  # logs: a line every 10 s
            last_line[0] = time.monotonic()
            print(msg[1:], file=sys.stderr, flush=True)

    summary, out = launch(args.scenario, options, None if args.quiet else progress)
    if summary.get("interrupted") == "start-up":  # nothing ran: one line, no figures to show
        print(f"coloco launch: {summary['failure']['reason']}; every process stopped; wrote {out}/: "
              f"{', '.join(sorted(p.name for p in out.iterdir()))}", file=sys.stderr)  # fmt: skip
        return 130
    print(format_launch_summary(summary, out))
    if summary.get("interrupted"):
        print(f"coloco launch: interrupted by the user at tick {summary['ticks']}; every process stopped",
              file=sys.stderr)  # fmt: skip
        return 130
    return 0 if summary.get("converged") else 1


def _fullorder_lines(s: dict[str, Any]) -> list[str]:
    errs = ", ".join(f"{e * 1000:.1f}" for e in s["final_error_m"])
    fell = [i + 1 for i, f in enumerate(s["fell"]) if f]
    peaks = ", ".join(f"{k} {v:.1f}" for k, v in s["peak_torque_nm"].items())
    tick = s["agent_tick_ms"]
    ev = s["event_ms"]
    return [
        f"  {'SUCCESS' if s['success'] else 'FAILURE'}: final error per agent (mm) {errs} (tolerance "
        f"{s['tolerance_m'] * 1000:.0f} mm); fell: {fell or 'none'}",
        f"  peak torques (N·m): {peaks}; peak ‖δ‖ {s['peak_delta_norm']:.3g}; COM RMS error (mm) "
        + ", ".join(f"{e * 1000:.1f}" for e in s["com_rms_error_m"]),
        f"  agent tick {median_p99(tick)} ms median / p99; MPC event {median_p99(ev)} ms; "
        f"{s['qp_failures']} QP fallbacks, {s['plan_failures']} plan failures",
    ]  # fmt: skip


def format_launch_summary(s: dict[str, Any], out: Path) -> str:
    """The run's verdict, its figures and its per-link traffic."""
    lines = []
    verdict = "CONVERGED" if s.get("converged") else "NOT CONVERGED"
    lines.append(f"{s['run_id']}: {verdict}; outcome {s.get('outcome', '?')}; {s['ticks']} ticks "
                 f"({s['ticks'] * 1e-3:.2f} s simulated) in {s['wall_s']:.1f} s wall, "
                 f"RTF {s['rtf'] or 0:.2f}")  # fmt: skip
    if "failure" in s:
        f = s["failure"]
        lines.append(f"  FAILED: role {f['role'] or '?'} at tick {f['tick']}: {f['reason']}")
    if "peak_torque_nm" in s:
        lines += _fullorder_lines(s)
    elif "final_error_m" in s:
        errs = ", ".join(f"{e * 1000:.1f}" for e in s["final_error_m"])
        lines.append(f"  final error per agent (mm): {errs}; max constraint drift {s['max_constraint_drift']:.1e} m²; "
                     f"max COP violation {s['max_cop_violation_m']:.1e} m; {s['qp_failures']} QP failures")  # fmt: skip
        ev = s["event_ms"]
        if ev["count"]:
            lines.append(f"  MPC event {median_p99(ev)} ms median / p99 over {ev['count']} events")
    if s.get("links"):
        lines.append(f"  {'link':<34} {'sent':>7} {'deliv':>7} {'drop':>6} {'dup':>5}   delay ms min/p50/p99/max")
        for ln in s["links"]:
            d = ln["delay_ms"]
            delay = "/".join("-" if d[k] is None else f"{d[k]:g}" for k in ("min", "p50", "p99", "max"))
            name = f"{ln['from']} → {ln['to']} {ln['key']}"
            lines.append(f"  {name:<34} {ln['sent']:>7} {ln['delivered']:>7} {ln['dropped']:>6} "
                         f"{ln.get('duplicated', 0):>5}   {delay}")  # fmt: skip
    if s.get("rejected"):
        lines.append(f"  rejected payloads: {s['rejected']}")
    if "live" in s:
        lv = s["live"]
        lines.append(f"  live view {lv['url']}: {lv.get('forwarded', '?')} entries forwarded, "
                     f"{lv.get('dropped', '?')} dropped (queue full), {lv.get('emitted', '?')} Foxglove messages, "
                     f"{lv.get('cpu_s', '?')} s CPU")
    if not s.get("log_readable", True):
        lines.append(f"  log unreadable: {s.get('log_error')}")
    files = sorted(p.name for p in out.iterdir()) if out.is_dir() else []
    lines.append(f"  wrote {out}/: {', '.join(files)}")
    return "\n".join(lines)
