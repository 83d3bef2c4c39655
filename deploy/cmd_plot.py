# SPDX-License-Identifier: Apache-2.0
"""``coloco plot LOG [--out DIR]``: the paper's figures of a run, drawn from its log alone."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plot",
        help="draw a run's figures from its log (Fig. 5 for reduced order, Figs. 6–8 for full order)",
        description="Reduced-order logs: COM and COP paths per agent (Fig. 5). Full-order logs: the COM "
        "virtual constraints y_x, y_y, y_z, front-left leg torques and ‖δ‖ per agent (Figs. 6–8), and the COM paths.",
    )
    p.add_argument("log", type=Path, help="MCAP log of a coloco run")
    p.add_argument("--out", type=Path, default=None, help="folder for the PNGs (default: beside the log)")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from coloco.bus.log_reader import inspect
    from coloco.deploy.log_record import fullorder_from_log, record_from_log
    from coloco.deploy.plots import plot_paths
    from coloco.deploy.replay import scenario_from_log
    from coloco.outputs import check_out_dir

    out = check_out_dir(args.out or args.log.parent)
    scenario = scenario_from_log(args.log)
    out.mkdir(parents=True, exist_ok=True)
    if scenario.world == "pybullet":
        from coloco.deploy.fullorder import fullorder_scenario, robot_params
        from coloco.deploy.plots_full import plot_fullorder
        from coloco.models.robot import RobotDescription

        full = fullorder_scenario(scenario, RobotDescription(robot_params(scenario)))
        record, _final, _fell, _domains = fullorder_from_log(args.log, full)
        written = plot_fullorder(full, record, out)
    else:
        written = plot_paths(scenario, record_from_log(args.log, scenario), out)
    note = "" if inspect(args.log)["complete"] else " (log not closed: figures up to its last chunk)"
    print(f"wrote {', '.join(str(p) for p in written)}{note}")
    return 0
