# SPDX-License-Identifier: Apache-2.0
"""The reduced-order study (paper Sec. 5, Fig. 5): every shipped reduced-order scenario with the
supervisory MPC and the individual-MPC baseline, over the in-memory bus with ideal links.

Writes ``OUT/results.md`` (``## Summary``: one row per scenario and controller; ``## Figures``:
the supervisory runs' x-y paths), ``OUT/<scenario>/paths.png`` and ``OUT/study.json``
(``coloco study reduced``; ``--quick`` runs two of the scenarios).
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any, TextIO

from coloco.deploy.config.scenario import load_scenario
from coloco.deploy.records.plots import plot_paths
from coloco.deploy.records.trajectory import summarize
from coloco.deploy.run.reduced import run_reduced_bus
from coloco.deploy.sweeps.study_report import machine_text, study_info, write_info
from coloco.deploy.sweeps.sweep_report import markdown_table
from coloco.deploy.sweeps.sweep_run import code_commit

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
#: The study's scenarios (deploy/scenarios/<name>.yaml), and the quick variant's.
NAMES = ("paper-n2", "paper-n3", "coupled-phase-n2", "coupled-steps-n3", "coupled-n4")
QUICK_NAMES = ("paper-n2", "coupled-phase-n2")
CONTROLLERS = ("supervisory", "individual")
#: A final error above this (m) is reported as diverged.
DIVERGED_M = 1.0


def _row(name: str, controller: str, summary: dict[str, Any]) -> list[str]:
    err = max(summary["final_error_m"])
    if err >= DIVERGED_M:
        return [name, controller, "no", f"diverged ({summary['outcome']})", "", "", str(summary["qp_failures"])]
    return [name, controller, "yes" if summary["converged"] else "no", f"{err * 1e3:.1f}",
            f"{summary['max_constraint_drift']:.1e}", f"{summary['max_abs_multiplier']:.1f}",
            str(summary["qp_failures"])]  # fmt: skip


def run_reduced_study(out: Path, command: str, quick: bool = False, figures: bool = True,
                      log: TextIO | None = None) -> dict[str, Any]:  # fmt: skip
    """Run the study into ``out``; returns its ``study.json`` record."""
    wall0 = time.monotonic()
    out.mkdir(parents=True, exist_ok=True)
    names = QUICK_NAMES if quick else NAMES
    rows, figs = [], []
    for name in names:
        scenario = load_scenario(SCENARIOS / f"{name}.yaml")
        for controller in CONTROLLERS:
            s = dataclasses.replace(scenario, controller=controller)
            record = run_reduced_bus(s)
            summary = summarize(s, record)
            rows.append(_row(name, controller, summary))
            if log is not None:
                print(f"{name} {controller}: {' | '.join(rows[-1][2:])}", file=log, flush=True)
            if figures and controller == "supervisory":
                (out / name).mkdir(exist_ok=True)
                plot_paths(s, record, out / name)
                figs.append(f"{name}/paths.png")
    info = study_info("reduced" + ("-quick" if quick else ""), "reduced", command, [code_commit()],
                      time.monotonic() - wall0, trials=len(rows), quick=quick)  # fmt: skip
    text = [
        "# Study `reduced`", "",
        "Every shipped reduced-order scenario: the launch roles over the in-memory bus with ideal links",
        "(`coloco reduced`), 1 ms RK4 plant, the supervisory MPC and the individual-MPC baseline.", "",
        f"- command: `{command}`; commit `{info['commits'][0]}`; written {info['date']}",
        f"- machine: {machine_text(info['machine'])}; {len(rows)} runs, {info['wall_s']:.0f} s wall", "",
        "## Summary", "",
        *markdown_table(["scenario", "controller", "converged (≤ 1 cm)", "max final error (mm)",
                         "max constraint drift (m²)", "max abs λ (N/m)", "QP failures"], rows),
    ]  # fmt: skip
    if figs:
        text += ["", "## Figures", "", *(f"![{Path(f).parent}]({f})" for f in figs)]
    (out / "results.md").write_text("\n".join(text) + "\n")
    write_info(out, info)
    return info
