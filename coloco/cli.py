# SPDX-License-Identifier: Apache-2.0
"""The ``coloco`` command: one entry point, one sub-command per job.

Each sub-command lives in its own module exposing ``register(subparsers)``, which adds an
argparse parser whose ``func`` default takes the parsed arguments and returns the exit status.
A :class:`~coloco.errors.ConfigError` becomes a one-line message and exit status 2; a Ctrl-C that
the command does not handle itself, the line ``coloco COMMAND: interrupted`` and exit status 130.
"""

from __future__ import annotations

import argparse
import sys
from types import ModuleType

from coloco.blas_threads import single_threaded_blas

single_threaded_blas()  # before any sub-command imports numpy

from coloco import __version__  # noqa: E402
from coloco.errors import ConfigError  # noqa: E402
from coloco.signals import held_sigint  # noqa: E402


def command_modules() -> tuple[ModuleType, ...]:
    """The modules that register sub-commands, in the order ``--help`` lists them. Imported here rather
    than at the top: importing every sub-command takes a while, and :func:`main` holds Ctrl-C meanwhile."""
    from coloco.deploy.cli import (
        cmd_full,
        cmd_launch,
        cmd_log,
        cmd_plot,
        cmd_reduced,
        cmd_render,
        cmd_replay,
        cmd_serve,
        cmd_study,
        cmd_sweep,
        cmd_view,
    )

    return (cmd_reduced, cmd_launch, cmd_serve, cmd_replay, cmd_full, cmd_plot, cmd_render, cmd_log, cmd_view,
            cmd_sweep, cmd_study)  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered sub-command."""
    parser = argparse.ArgumentParser(
        prog="coloco",
        description="Co-simulation of cooperative legged locomotion (supervisory MPC + distributed controllers).",
    )
    parser.add_argument("--version", action="version", version=f"coloco {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in command_modules():
        module.register(sub)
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
