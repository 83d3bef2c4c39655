# SPDX-License-Identifier: Apache-2.0
"""The ``coloco`` command: one entry point, one sub-command per job.

Each sub-command lives in its own module exposing ``register(subparsers)``, which adds an
argparse parser whose ``func`` default takes the parsed arguments and returns the exit status.
A :class:`~coloco.errors.ConfigError` becomes a one-line message and exit status 2; a Ctrl-C that
the command does not handle itself, the line ``coloco COMMAND: interrupted`` and exit status 130.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from coloco import __version__
from coloco.errors import ConfigError
from coloco.signals import held_sigint

#: Modules that register sub-commands, in the order ``--help`` lists them.
COMMAND_MODULES: tuple[str, ...] = (
    "coloco.deploy.cmd_reduced",
    "coloco.deploy.cmd_launch",
    "coloco.deploy.cmd_replay",
    "coloco.deploy.cmd_full",
    "coloco.deploy.cmd_plot",
    "coloco.deploy.cmd_render",
    "coloco.deploy.cmd_log",
    "coloco.deploy.cmd_view",
    "coloco.deploy.cmd_sweep",
    "coloco.deploy.cmd_study",
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered sub-command."""
    parser = argparse.ArgumentParser(
        prog="coloco",
        description="Co-simulation of cooperative legged locomotion (supervisory MPC + distributed controllers).",
    )
    parser.add_argument("--version", action="version", version=f"coloco {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    name = "coloco"
    try:
        with held_sigint() as held:  # importing every sub-command takes a while: not cut in the middle
            parser = build_parser()
        if held[0]:
            raise KeyboardInterrupt
        args = parser.parse_args(argv)
        name = f"coloco {args.command}"
        return int(args.func(args))
    except ConfigError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{name}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
