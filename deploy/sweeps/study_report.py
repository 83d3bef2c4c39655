# SPDX-License-Identifier: Apache-2.0
"""A study's outputs: ``study.json`` (what ran: command, commits, machine, wall time, counts) and, for a
bisect study, ``results.json`` (every trial and case), ``results.csv`` (one row per trial),
``results.md`` (a summary table per case beside the paper's value, the figure, the trial list) and
``fig-<name>.png`` (per case, the trials along the variable axis, the paper's value marked).

``results.md`` has the headings ``## Summary``, ``## Figures`` and ``## Trials``, which
:mod:`coloco.deploy.sweeps.results_doc` embeds in docs/RESULTS.md.
"""

from __future__ import annotations

import contextlib
import csv
import datetime as _dt
import json
import math
import os
import platform
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from coloco.deploy.sweeps.study_bisect import Bisection, StudyResult, describe
from coloco.deploy.sweeps.study_spec import BisectSpec, Case
from coloco.deploy.sweeps.sweep_report import cell, markdown_table

#: Per-trial columns of results.csv, in order.
TRIAL_COLUMNS = (
    "case", "order", "value", "status", "success", "fell", "fall_reasons", "max_final_error_m", "peak_knee_nm",
    "peak_hip_pitch_nm", "sim_s", "wall_s", "seed", "commit", "resumed", "key", "error", "folder",
)  # fmt: skip


def machine() -> dict[str, Any]:
    """This machine: CPU count, platform, machine type, Python version."""
    return {"cpus": os.cpu_count(), "platform": platform.platform(), "machine": platform.machine(),
            "python": platform.python_version()}  # fmt: skip


def machine_text(m: dict[str, Any] | None) -> str:
    """``2 CPUs, Linux-6.1-x86_64, Python 3.11.9`` (``not recorded`` for None)."""
    if not m:
        return "not recorded"
    return f"{m.get('cpus')} CPUs, {m.get('platform')}, Python {m.get('python')}"


def study_info(name: str, kind: str, command: str, commits: list[str], wall_s: float, **counts: Any) -> dict[str, Any]:
    """The ``study.json`` record: name, kind, the exact command, commits of the runs, date, machine, wall time."""
    return {
        "name": name, "kind": kind, "command": command, "commits": sorted(set(commits)),
        "date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"), "machine": machine(),
        "wall_s": wall_s, **counts,
    }  # fmt: skip


def write_info(out: Path, info: dict[str, Any]) -> None:
    """Write ``study.json``; ``wall_s_total`` adds this invocation's wall time to the earlier ones that
    ran part of the same study (an invocation that reused no trial starts the count afresh)."""
    entry = {k: info.get(k) for k in ("date", "command", "wall_s", "executed", "resumed")}
    history = [entry]
    if info.get("resumed"):
        with contextlib.suppress(OSError, ValueError, AttributeError):
            history = list(json.loads((out / "study.json").read_text()).get("history", [])) + history
    info = {**info, "history": history, "wall_s_total": sum(float(h.get("wall_s") or 0.0) for h in history)}
    (out / "study.json").write_text(json.dumps(info, indent=2) + "\n")


def case_summary(spec: BisectSpec, case: Case, b: Bisection) -> dict[str, Any]:
    """The results of one case: verdict, largest value carried, smallest failing, the paper's value and ratio."""
    paper = case.paper
    value = paper.value if paper is not None else None
    ratio = b.carried / value if b.carried is not None and value else None
    return {
        "case": case.label, "scenario": Path(case.scenario).name, "overrides": dict(case.overrides),
        "verdict": b.verdict, "carried": b.carried, "failing": b.failing, "trials": len(b.tried),
        "paper_value": value, "paper_text": paper.text if paper else "", "paper_source": paper.source if paper else "",
        "ratio_to_paper": ratio,
    }  # fmt: skip


def _num(v: float | None, unit: str = "") -> str:
    return "" if v is None else f"{v:g}{unit}"


def carried_text(s: dict[str, Any], unit: str) -> str:
    """The case's answer: ``23 kg``, ``≥ 70 kg`` or ``< 0 kg`` (nothing tried succeeded); a case whose
    bisection was cut off: ``≥ 23 kg so far`` (or ``running``)."""
    if s["verdict"] == "running":
        return f"≥ {_num(s['carried'], unit)} so far" if s["carried"] is not None else "running"
    if s["verdict"] == "≥ hi":
        return f"≥ {_num(s['carried'], unit)}"
    if s["verdict"] == "< lo":
        return f"< {_num(s['failing'], unit)}"
    return _num(s["carried"], unit)


def write_csv(path: Path, trials: list[dict[str, Any]]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(TRIAL_COLUMNS)
        for t in trials:
            flat = {**t, "fall_reasons": "; ".join(t["fall_reasons"]),
                    "peak_knee_nm": t["peak_torque_nm"].get("knee"),
                    "peak_hip_pitch_nm": t["peak_torque_nm"].get("hip_pitch")}  # fmt: skip
            w.writerow([cell(flat.get(c)) for c in TRIAL_COLUMNS])


def plot_study(path: Path, spec: BisectSpec, summaries: list[dict[str, Any]], trials: list[dict[str, Any]]) -> Path:
    """One strip per case: its trials along the variable axis (success ●, failure ✕, numbered in
    order), the largest value carried (green dashes) and the paper's value (black dots)."""
    height = 1.5 + 0.75 * len(summaries)  # inches: title, legend and x axis, plus one strip per case
    fig, axes = plt.subplots(len(summaries), 1, figsize=(8.0, height), sharex=True, squeeze=False)
    for ax, s in zip(axes[:, 0], summaries, strict=True):
        mine = [t for t in trials if t["case"] == s["case"]]
        for t in mine:
            style = {"marker": "o", "color": "tab:green"} if t["success"] else {"marker": "x", "color": "tab:red"}
            if t["status"] != "ok":
                style = {"marker": "s", "color": "tab:gray"}
            ax.plot([t["value"]], [0.0], ls="none", ms=7, **style)
            ax.annotate(str(t["order"]), (t["value"], 0.0), xytext=(0, 6), textcoords="offset points", ha="center",
                        fontsize=7)  # fmt: skip
        if s["carried"] is not None:
            ax.axvline(s["carried"], color="tab:green", ls="--", lw=1.0)
        if s["paper_value"] is not None:
            ax.axvline(s["paper_value"], color="k", ls=":", lw=1.4)
        ax.set_yticks([])
        ax.set_ylim(-1.0, 1.0)
        ax.set_ylabel(s["case"], rotation=0, ha="right", va="center", fontsize=8)
        ax.grid(True, axis="x", alpha=0.3)
    axes[-1, 0].set_xlim(spec.lo - 0.03 * (spec.top - spec.lo), spec.top + 0.03 * (spec.top - spec.lo))
    axes[-1, 0].set_xlabel(spec.variable_label)
    handles = [plt.Line2D([], [], ls="none", marker="o", color="tab:green", label="success"),
               plt.Line2D([], [], ls="none", marker="x", color="tab:red", label="failure"),
               plt.Line2D([], [], color="tab:green", ls="--", label="largest carried"),
               plt.Line2D([], [], color="k", ls=":", label="paper")]  # fmt: skip
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(f"{spec.name}: bisection of {spec.variable} (trial numbers in order)", fontsize=9)
    fig.tight_layout(rect=(0, 0.35 / height, 1, 1 - 0.1 / height))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_results_md(path: Path, spec: BisectSpec, summaries: list[dict[str, Any]], trials: list[dict[str, Any]],
                     info: dict[str, Any], figures: list[Path]) -> None:  # fmt: skip
    unit = f" {spec.unit}" if spec.unit else ""
    text = [f"# Study `{spec.name}`", ""]
    if spec.description:
        text += [spec.description.strip(), ""]
    text += [
        f"- command: `{info['command']}`; commit {', '.join(f'`{c}`' for c in info['commits']) or 'unknown'}; "
        f"written {info['date']}",
        f"- machine: {machine_text(info['machine'])}",
        f"- {info['trials']} trials ({info['executed']} run, {info['resumed']} reused from the run folders, "
        f"{info['failed']} failed to run); {info['wall_s']:.0f} s wall; the runs took "
        f"{sum(t.get('wall_s') or 0.0 for t in trials):.0f} s of worker time",
        f"- bisection of {spec.variable_label} in [{spec.lo:g}, {spec.hi:g}] to {spec.resolution:g}{unit}"
        + "".join(f" ({c.label}: up to {c.hi:g})" for c in spec.cases if spec.case_hi(c) != spec.hi) + "; "
        f"overrides {dict(spec.overrides) or 'none'}; seed {spec.seed}; success = the launch summary's `success` "
        "(full order: no fall, every final COM within 5 cm of its target)",
        "",
        "## Summary",
        "",
    ]
    text += markdown_table(
        ["case", "scenario", "overrides", f"largest carried{unit and ' (' + spec.unit + ')'}",
         f"smallest failing{unit and ' (' + spec.unit + ')'}", "paper", "carried / paper", "trials"],
        ([s["case"], s["scenario"], ", ".join(f"{k}: {v}" for k, v in s["overrides"].items()),
          f"**{carried_text(s, unit)}**", _num(s["failing"], unit),
          "; ".join(x for x in (_num(s["paper_value"], unit), s["paper_text"]) if x)
          + (f" ({s['paper_source']})" if s["paper_source"] else ""),
          "" if s["ratio_to_paper"] is None else f"{s['ratio_to_paper']:.2f}", str(s["trials"])] for s in summaries),
    )  # fmt: skip
    if figures:
        text += ["", "## Figures", ""] + [f"![{f.stem}]({f.name})" for f in figures]
    text += ["", "## Trials", ""]
    text += markdown_table(
        ["case", "#", f"{spec.variable}{unit and ' (' + spec.unit + ')'}", "outcome", "max final error (mm)",
         "peak knee / hip pitch (N·m)", "sim (s)", "wall (s)", "key", "commit"],
        ([t["case"], str(t["order"]), f"{t['value']:g}", describe(t),
          "" if t["max_final_error_m"] is None else f"{t['max_final_error_m'] * 1e3:.1f}",
          " / ".join(f"{t['peak_torque_nm'].get(j, math.nan):.1f}" for j in ("knee", "hip_pitch"))
          if t["peak_torque_nm"] else "",
          "" if t["sim_s"] is None else f"{t['sim_s']:.1f}", "" if t["wall_s"] is None else f"{t['wall_s']:.0f}",
          f"`{t['key']}`", str(t["commit"])[:10]] for t in trials),
    )  # fmt: skip
    path.write_text("\n".join(text) + "\n")


def write_study(out: Path, spec: BisectSpec, result: StudyResult, command: str, figures: bool = True) -> dict[str, Any]:
    """Every output of a finished bisect study in ``out``; returns the ``study.json`` record."""
    out.mkdir(parents=True, exist_ok=True)
    trials = sorted(result.trials, key=lambda t: ([c.label for c in spec.cases].index(t["case"]), t["order"]))
    summaries = [case_summary(spec, c, result.bisections[c.label]) for c in spec.cases]
    info = study_info(spec.name, "bisect", command, [str(t["commit"]) for t in trials], result.wall_s,
                      trials=len(trials), executed=result.executed, resumed=result.resumed, failed=result.failed,
                      spec=spec.file, quick=spec.quick)  # fmt: skip
    results = {"study": info, "cases": summaries, "trials": trials}
    (out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    write_csv(out / "results.csv", trials)
    figs = [plot_study(out / f"fig-{spec.name}.png", spec, summaries, trials)] if figures and trials else []
    write_results_md(out / "results.md", spec, summaries, trials, info, figs)
    write_info(out, info)
    return info
