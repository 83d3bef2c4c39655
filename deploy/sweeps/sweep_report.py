# SPDX-License-Identifier: Apache-2.0
"""A sweep's results: ``results.csv`` (one row per run), ``points.csv`` (per grid point over seeds),
``results.md`` (both tables and the figures) and the figures (PNG, matplotlib Agg).

Per grid point: ``success`` = fraction of its runs that converged (a failed or crashed run counts as
not converged); final error mean / max over the runs that ran; arrival time mean over the runs that
arrived; COM tracking RMS mean over the runs that ran. Errors in mm, times in s.
"""

from __future__ import annotations

import csv
import math
import statistics
import textwrap
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch
from matplotlib.ticker import FuncFormatter, NullLocator

from coloco.deploy.sweeps.sweep_spec import FigureSpec, SweepSpec, default_figures

#: Per-run columns after the axis columns, in order.
RUN_COLUMNS = (
    "seed", "status", "converged", "max_final_error_m", "arrival_s", "tracking_rms_m", "qp_failures", "sent",
    "dropped", "wireless_delay_p50_ms", "cop_clipped_ticks", "state_age_max_ms", "uncovered_samples_max",
    "peak_bar_force_n", "rms_bar_force_max_n", "link_drift_max_m", "peak_leg_torque_nm", "outcome",
    "scenario_name", "scenario_file", "commit", "wall_s", "resumed", "error", "folder",
)  # fmt: skip
#: Per-point columns after the axis columns, in order.
POINT_COLUMNS = (
    "runs", "failed", "success_rate", "success_ci_low", "success_ci_high", "final_error_mean_m", "final_error_max_m",
    "arrived", "arrival_mean_s", "tracking_rms_mean_m", "dropped_mean", "peak_bar_force_mean_n",
    "rms_bar_force_mean_n", "link_drift_mean_m", "peak_leg_torque_mean_nm",
)  # fmt: skip
#: Metrics of the figures: (aggregate column, axis title, scale, log y).
FIGURE_METRICS = (
    ("success_rate", "success rate", 1.0, False),
    ("final_error_mean_m", "final error, mean (mm)", 1e3, True),
    ("arrival_mean_s", "arrival time, mean (s)", 1.0, False),
    ("tracking_rms_mean_m", "COM tracking RMS, mean (mm)", 1e3, True),
)


def cell(value: Any) -> str:
    """A value as table text: empty for None, true/false, floats to 6 significant digits."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def write_results_csv(path: Path, spec: SweepSpec, rows: list[dict[str, Any]]) -> None:
    """One row per run: key, label, every axis (its label), then :data:`RUN_COLUMNS`."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["key", "label", *spec.axes, *RUN_COLUMNS])
        for r in rows:
            w.writerow([r["key"], r["label"], *(r["axes"].get(a, "") for a in spec.axes),
                        *(cell(r.get(c)) for c in RUN_COLUMNS)])  # fmt: skip


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float | None, float | None]:
    """The Wilson score interval of a success rate (95 % for the default z): (low, high), or
    (None, None) for no runs. Unlike the normal approximation it stays inside [0, 1] and is not
    empty at 0 % or 100 % (10 of 10 successes: 0.72 … 1)."""
    if n == 0:
        return None, None
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def aggregate(rows: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """The :data:`POINT_COLUMNS` of a group of runs."""
    rows = list(rows)
    ran = [r for r in rows if r["status"] == "ok"]
    errors = [r["max_final_error_m"] for r in ran if r.get("max_final_error_m") is not None]
    arrivals = [r["arrival_s"] for r in ran if r.get("arrival_s") is not None]
    tracking = [r["tracking_rms_m"] for r in ran if r.get("tracking_rms_m") is not None]
    dropped = [r["dropped"] for r in ran if r.get("dropped") is not None]

    def present(column: str) -> list[float]:
        return [r[column] for r in ran if r.get(column) is not None]

    def mean(v: list[float]) -> float | None:
        return statistics.fmean(v) if v else None

    successes = sum(bool(r.get("converged")) for r in rows)
    low, high = wilson_interval(successes, len(rows))
    return {
        "runs": len(rows),
        "failed": len(rows) - len(ran),
        "success_rate": successes / len(rows) if rows else None,
        "success_ci_low": low,
        "success_ci_high": high,
        "final_error_mean_m": mean(errors),
        "final_error_max_m": max(errors) if errors else None,
        "arrived": len(arrivals),
        "arrival_mean_s": mean(arrivals),
        "tracking_rms_mean_m": mean(tracking),
        "dropped_mean": mean(dropped),
        "peak_bar_force_mean_n": mean(present("peak_bar_force_n")),
        "rms_bar_force_mean_n": mean(present("rms_bar_force_max_n")),
        "link_drift_mean_m": mean(present("link_drift_max_m")),
        "peak_leg_torque_mean_nm": mean(present("peak_leg_torque_nm")),
    }


def points(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per grid point (in grid order): its label, axes and :func:`aggregate` over its seeds."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(r["point"], []).append(r)
    return [{"point": p, "axes": g[0]["axes"], **aggregate(g)} for p, g in groups.items()]


def pooled(rows: list[dict[str, Any]], keep: tuple[str, ...]) -> list[dict[str, Any]]:
    """Per combination of the ``keep`` axes' labels (in order of appearance; "" where a block lacks the axis):
    :func:`aggregate` over every other axis and seed, each run once."""
    groups: dict[tuple[str, ...], list[dict[str, Any]]] = {}
    for r in unique_runs(rows):
        groups.setdefault(tuple(r["axes"].get(a, "") for a in keep), []).append(r)
    return [{"axes": dict(zip(keep, k, strict=True)), **aggregate(g)} for k, g in groups.items()]


def pooled_markdown(rows: list[dict[str, Any]], pools: tuple[tuple[str, ...], ...]) -> list[str]:
    """One table per pool: runs, success with its Wilson interval, final error, bar forces, peak leg torque."""
    text: list[str] = []
    for keep in pools:
        text += [f"Kept: {', '.join(keep)} (pooled over the other axes and the seeds)", ""]
        text += markdown_table(
            [*keep, "runs", "success (95 % CI)", "final err. mean / max (mm)", "peak bar force (N)",
             "RMS bar force (N)", "link drift (mm)", "peak leg torque (N·m)"],
            ([*(p["axes"][a] for a in keep), str(p["runs"]) + (f" ({p['failed']} failed)" if p["failed"] else ""),
              _success(p), f"{_mm(p['final_error_mean_m'])} / {_mm(p['final_error_max_m'])}",
              _num(p["peak_bar_force_mean_n"], ".1f"), _num(p["rms_bar_force_mean_n"], ".1f"),
              _mm(p["link_drift_mean_m"]), _num(p["peak_leg_torque_mean_nm"], ".1f")]
             for p in pooled(rows, keep)),
        )  # fmt: skip
        text.append("")
    return text


def write_points_csv(path: Path, spec: SweepSpec, table: list[dict[str, Any]]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["point", *spec.axes, *POINT_COLUMNS])
        for p in table:
            w.writerow([p["point"], *(p["axes"].get(a, "") for a in spec.axes), *(cell(p[c]) for c in POINT_COLUMNS)])


# -- figures -------------------------------------------------------------------------------------
def write_figures(out: Path, spec: SweepSpec, rows: list[dict[str, Any]]) -> list[Path]:
    """Every figure of the spec (or one per numeric axis); returns the files written."""
    written = []
    for fig_spec in default_figures(spec):
        plot = plot_outcomes if fig_spec.kind == "outcomes" else plot_figure
        path = plot(out, spec, fig_spec, rows)
        if path is not None:
            written.append(path)
    return written


def plot_figure(out: Path, spec: SweepSpec, fig_spec: FigureSpec, rows: list[dict[str, Any]]) -> Path | None:
    """Success rate, final error, arrival time and COM tracking RMS versus ``fig_spec.x``.

    Uses the runs whose grid block has the x axis (and is in ``blocks``, if given); one column per
    value of ``columns``, one line per combination of ``lines`` (default: every other axis that
    varies among these runs); axes in neither are pooled. None if fewer than two values of the x axis ran (a
    column of markers over one x says no more than the table).
    """
    x = fig_spec.x
    use = [r for r in rows if x in r["values"] and (not fig_spec.blocks or r["block"] in fig_spec.blocks)]
    if len({float(r["values"][x]) for r in use}) < 2:
        return None
    col_axis = fig_spec.columns
    line_axes = list(fig_spec.lines) or [
        a for a in spec.axes if a not in (x, col_axis) and len({r["axes"].get(a, "") for r in use}) > 1
    ]
    columns = _ordered(r["axes"].get(col_axis, "") for r in use) if col_axis else [""]
    groups: dict[tuple[str, tuple[str, ...], float], list[dict[str, Any]]] = {}
    for r in use:
        key = (r["axes"].get(col_axis, "") if col_axis else "", tuple(r["axes"].get(a, "–") for a in line_axes),
               float(r["values"][x]))  # fmt: skip
        groups.setdefault(key, []).append(r)
    lines = _ordered(k[1] for k in groups)
    fullest = max(len(g) for g in groups.values())  # runs of the best-covered marker: fewer are drawn hollow
    fig, axes = plt.subplots(len(FIGURE_METRICS), len(columns), figsize=(4.2 * len(columns) + 1.0, 9.5),
                             squeeze=False, sharex=True)  # fmt: skip
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    styles = ["-", "--", ":", "-."]
    tolerance = next((r.get("tolerance_m") for r in use if r.get("tolerance_m")), None)
    for c, col in enumerate(columns):
        for li, line in enumerate(lines):
            xs = sorted(k[2] for k in groups if k[0] == col and k[1] == line)
            if not xs:
                continue
            stats = [aggregate(groups[(col, line, xv)]) for xv in xs]
            style = {"color": colors[li % len(colors)], "ls": styles[(li // len(colors)) % len(styles)],
                     "marker": "o", "ms": 3.5, "lw": 1.4}  # fmt: skip
            for m, (metric, _title, scale, _log) in enumerate(FIGURE_METRICS):
                ys = [math.nan if s[metric] is None else s[metric] * scale for s in stats]
                axes[m, c].plot(xs, ys, label=", ".join(line) or "all", **style)
            _success_marks(axes[0, c], xs, stats, fullest, style["color"])
        for m, (_metric, title, _scale, log) in enumerate(FIGURE_METRICS):
            ax = axes[m, c]
            ax.grid(True, alpha=0.3)
            if log:
                ax.set_yscale("log")
                _plain_log_labels(ax)
            if fig_spec.log_x:
                xs_all = sorted({k[2] for k in groups})
                positive = [v for v in xs_all if v > 0]
                ax.set_xscale("symlog", linthresh=min(positive) if positive else 1.0)
                ax.set_xticks(xs_all)  # the grid's values, labelled as written where the labels do not collide
                width_in = ax.get_position().width * fig.get_figwidth()
                labels = spaced_labels(xs_all, ax.xaxis.get_transform().transform(np.asarray(xs_all, float)),
                                       width_in)  # fmt: skip
                shown = dict(zip(xs_all, labels, strict=True))
                ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _pos, shown=shown: shown.get(v, f"{v:g}")))
                ax.xaxis.set_minor_locator(NullLocator())
            if c == 0:
                ax.set_ylabel(title, fontsize=8)
            if m == 0:
                ax.set_ylim(-0.05, 1.05)
                if col_axis:
                    ax.set_title(f"{col_axis} = {col}", fontsize=9)
            if m == 1 and tolerance:
                ax.axhline(tolerance * 1e3, color="k", lw=0.8, ls="--", alpha=0.6)
        axes[-1, c].set_xlabel(x)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    entry_in = 0.7 + 0.065 * max((len(lab) for lab in labels), default=0)  # legend entry width, inches
    ncol = max(1, min(len(labels), int(fig.get_figwidth() / entry_in)))
    fig.legend(handles, labels, loc="lower center", ncol=ncol, fontsize=8, title=", ".join(line_axes) or None,
               title_fontsize=8)  # fmt: skip
    note = (f"success rate: bars = 95 % Wilson interval; hollow = fewer than {fullest} runs (n per point: "
            "points.csv)" if fullest > 1 else "")  # fmt: skip
    heading, top = figure_heading(fig_spec.title or f"{spec.name}: versus {x}", note, fig.get_figwidth(),
                                  fig.get_figheight())  # fmt: skip
    fig.suptitle(heading, fontsize=10)
    legend_rows = math.ceil(len(labels) / ncol) if labels else 0
    fig.tight_layout(rect=(0, 0.03 + 0.025 * legend_rows, 1, top))
    path = out / f"{fig_spec.name or 'fig-' + x.replace('.', '_')}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def figure_heading(title: str, note: str, width_in: float, height_in: float) -> tuple[str, float]:
    """A figure's 10 pt heading, title then note, each wrapped to the figure's width (≈ 12 characters per inch),
    and the top of the axes' area (figure fraction) that leaves room for its lines (≈ 0.19 in each)."""
    width_chars = max(20, int(width_in * 12))
    lines = textwrap.wrap(title, width_chars) + (textwrap.wrap(note, width_chars) if note else [])
    top = 1.0 - (0.1 + 0.19 * len(lines)) / height_in
    return "\n".join(lines), top


def _success_marks(ax: Any, xs: list[float], stats: list[dict[str, Any]], fullest: int, color: str) -> None:
    """On the success-rate panel: each marker's 95 % Wilson interval (over more than one run) as a bar, and
    a hollow marker where it stands for fewer runs than ``fullest`` — a rate over 1 run is not one over 5."""
    for xv, st in zip(xs, stats, strict=True):
        if st["success_rate"] is None:
            continue
        if st["runs"] > 1:
            ax.plot([xv, xv], [st["success_ci_low"], st["success_ci_high"]], color=color, lw=0.9, alpha=0.45)
        if st["runs"] < fullest:
            ax.plot([xv], [st["success_rate"]], marker="o", ms=5.5, mfc="white", mec=color, ls="none")


#: Outcome classes of :func:`outcome_class`, in legend order, with their colours.
OUTCOME_COLORS = {"success": "#2ca02c", "off target": "#ff7f0e", "fell or diverged": "#d62728",
                  "error": "#7f7f7f"}  # fmt: skip


def outcome_class(row: dict[str, Any]) -> str:
    """A run's outcome as one of :data:`OUTCOME_COLORS`: it converged; it completed off target; it fell
    (full order) or diverged (reduced order); or it did not run (error, crash)."""
    if row["status"] != "ok":
        return "error"
    if row.get("converged"):
        return "success"
    outcome = str(row.get("outcome", ""))
    return "fell or diverged" if outcome.startswith(("fell", "diverged")) else "off target"


def plot_outcomes(out: Path, spec: SweepSpec, fig_spec: FigureSpec, rows: list[dict[str, Any]]) -> Path | None:
    """One row of cells per grid point (its success count on the right), one column per seed, each
    cell coloured by :func:`outcome_class`. None if no run is in the figure's blocks."""
    use = [r for r in rows if not fig_spec.blocks or r["block"] in fig_spec.blocks]
    if not use:
        return None
    points_ = _ordered(r["point"] for r in use)
    seeds = _ordered(r["seed"] for r in use)
    classes = list(OUTCOME_COLORS)
    grid = np.full((len(points_), len(seeds)), np.nan)
    for r in use:
        grid[points_.index(r["point"]), seeds.index(r["seed"])] = classes.index(outcome_class(r))
    labels = {r["point"]: ", ".join(f"{a}={v}" for a, v in r["axes"].items()) for r in use}
    width = min(16.0, 3.0 + 0.14 * len(seeds))
    fig, ax = plt.subplots(figsize=(width, 1.2 + 0.32 * len(points_)))
    cmap = ListedColormap(list(OUTCOME_COLORS.values()))
    ax.pcolormesh(np.arange(len(seeds) + 1) - 0.5, np.arange(len(points_) + 1) - 0.5, np.ma.masked_invalid(grid),
                  cmap=cmap, vmin=-0.5, vmax=len(classes) - 0.5, edgecolors="white", linewidth=0.5)  # fmt: skip
    ax.invert_yaxis()  # the first grid point on top
    ax.set_yticks(range(len(points_)), [labels[p] for p in points_], fontsize=8)
    step = max(1, len(seeds) // 25)
    ax.set_xticks(range(0, len(seeds), step), [str(s) for s in seeds[::step]], fontsize=7)
    ax.set_xlabel("seed")
    for i, p in enumerate(points_):
        mine = [r for r in use if r["point"] == p]
        ok = sum(outcome_class(r) == "success" for r in mine)
        ax.text(len(seeds) - 0.5 + 0.3, i, f"{ok}/{len(mine)}", va="center", fontsize=8)
    handles = [Patch(color=c, label=k) for k, c in OUTCOME_COLORS.items()]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.3 if len(points_) < 6 else -0.15),
              ncol=len(handles), fontsize=8, frameon=False)  # fmt: skip
    ax.set_title(fig_spec.title or f"{spec.name}: outcome of every run", fontsize=10)
    path = out / f"{fig_spec.name or 'fig-outcomes'}.png"
    fig.savefig(path, dpi=110, bbox_inches="tight")  # the labels, counts and legend sit outside the axes
    plt.close(fig)
    return path


def spaced_labels(values: list[float], positions: Any, width_in: float, char_in: float = 0.08,
                  pad_in: float = 0.1) -> list[str]:  # fmt: skip
    """Tick labels for ``values`` at axis ``positions`` (any monotonic scale) on an axis ``width_in`` inches wide:
    each value as written, blank where it would come closer to the last label shown than half their widths
    (``char_in`` inches per character) plus ``pad_in`` (the first is always shown; on a log axis 200, 300 and
    400 crowd each other)."""
    pos = [float(p) for p in positions]
    per_unit = max(width_in, 0.1) / ((max(pos) - min(pos)) or 1.0)  # inches per unit of the scale
    out: list[str] = []
    last_at, last_len = -math.inf, 0
    for v, p in zip(values, pos, strict=True):
        text = f"{v:g}"
        if (p - last_at) * per_unit >= (last_len + len(text)) / 2 * char_in + pad_in:
            out.append(text)
            last_at, last_len = p, len(text)
        else:
            out.append("")
    return out


def _plain_log_labels(ax: Any) -> None:
    """Log-axis labels as 0.5, 2, 10 (not 5 × 10⁻¹); minor ticks labelled only within one decade."""
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:.3g}"))

    def minor(v: float, _pos: int) -> str:
        low, high = ax.get_ylim()
        return f"{v:.3g}" if low > 0 and high / low < 10 else ""

    ax.yaxis.set_minor_formatter(FuncFormatter(minor))


def unique_runs(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per run key (rows of different grid points can share a run)."""
    return list({r["key"]: r for r in rows}.values())


def worker_seconds(rows: list[dict[str, Any]]) -> float:
    """The worker time (s) of the runs behind ``rows``, each run once, resumed ones included."""
    return sum(float(r.get("wall_s") or 0.0) for r in unique_runs(rows))


def _ordered(items: Iterable[Any]) -> list[Any]:
    return list(dict.fromkeys(items))


# -- markdown ------------------------------------------------------------------------------------
def _success(p: dict[str, Any]) -> str:
    """``"90% (60–98)"``: the success rate and, over more than one run, its 95 % Wilson interval in %."""
    rate = _num(p["success_rate"], ".0%")
    if p["runs"] < 2 or p["success_ci_low"] is None:
        return rate
    return f"{rate} ({100 * p['success_ci_low']:.0f}–{100 * p['success_ci_high']:.0f})"


def _mm(v: float | None) -> str:
    return "" if v is None else f"{v * 1e3:.3g}"


def _num(v: float | None, fmt: str = ".3g") -> str:
    return "" if v is None else format(v, fmt)


def markdown_table(head: list[str], body: Iterable[list[str]]) -> list[str]:
    """A Markdown table: the header row, the rule, one row per body entry (``|`` escaped)."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
    return lines


def write_results_md(path: Path, spec: SweepSpec, rows: list[dict[str, Any]], table: list[dict[str, Any]],
                     figures: list[Path], info: dict[str, Any]) -> None:  # fmt: skip
    """The report: what ran, the per-point table, the figures, the per-run table."""
    axes = list(spec.axes)
    text = [f"# Sweep `{spec.name}`", ""]
    if spec.description:
        text += [spec.description.strip(), ""]
    text += [
        f"- spec: `{info.get('spec', spec.file)}`; command: `{info.get('command', '')}`",
        f"- commit: `{info.get('commit', 'unknown')}`; written {info.get('date', '')}",
        f"- {len(rows)} rows ({len(table)} grid points × {len(spec.seeds)} seeds {list(spec.seeds)}"
        + (f"; {info.get('not_selected')} runs not finished yet, left out of the tables — this invocation started "
           f"only those of `{info.get('selection')}`; the per-point `runs` column gives each point's seed count"
           if info.get("not_selected") else "") + "); "
        f"{info.get('executed', 0)} runs executed, {info.get('skipped', 0)} already done, "
        f"{info.get('failed', 0)} failed, {info.get('crashed', 0)} crashed; {info.get('wall', '')} wall; "
        f"the runs took {worker_seconds(rows):.0f} s of worker time in all",
        *([f"- **interrupted** with {info.get('finished_runs')} of {info.get('total_runs')} runs finished: the "
           "tables hold those; the same command resumes the rest"] if info.get("interrupted") else []),
        "- success = converged (every agent within the scenario's tolerance of its target at the end; in "
        "brackets the 95 % Wilson interval of the rate, in %, over more than one run); "
        "arrival = first time from which all agents stay within it; COM tracking RMS = RMS distance of the "
        "COMs from the reference line (docs/SWEEPS.md)",
        "",
        "## Per grid point (over seeds)",
        "",
    ]
    coupled = any(p.get("peak_bar_force_mean_n") is not None for p in table)  # full order: coupling columns
    coupling_head = ["peak bar force (N)", "RMS bar force (N)", "link drift (mm)", "peak leg torque (N·m)"]
    text += markdown_table(
        [*axes, "runs", "success", "final err. mean / max (mm)", "arrival mean (s)", "tracking RMS (mm)", "dropped",
         *(coupling_head if coupled else [])],
        ([*(p["axes"].get(a, "") for a in axes), str(p["runs"]) + (f" ({p['failed']} failed)" if p["failed"] else ""),
          _success(p), f"{_mm(p['final_error_mean_m'])} / {_mm(p['final_error_max_m'])}",
          _num(p["arrival_mean_s"]) + (f" ({p['arrived']}/{p['runs']})" if p["arrived"] < p["runs"] else ""),
          _mm(p["tracking_rms_mean_m"]), _num(p["dropped_mean"], ".0f"),
          *([_num(p["peak_bar_force_mean_n"], ".1f"), _num(p["rms_bar_force_mean_n"], ".1f"),
             _mm(p["link_drift_mean_m"]), _num(p["peak_leg_torque_mean_nm"], ".1f")] if coupled else [])]
         for p in table),
    )  # fmt: skip
    if spec.pools:
        text += ["", "## Pooled", "", *pooled_markdown(rows, spec.pools)]
    if figures:
        text += ["", "## Figures", ""]
        text += [f"![{f.stem}]({f.name})" for f in figures]
    text += ["", "## Runs", ""]
    text += markdown_table(
        ["key", *axes, "seed", "status", "converged", "final err. (mm)", "arrival (s)", "tracking RMS (mm)",
         "QP fail.", "dropped", "commit", "error"],
        ([f"`{r['key']}`", *(r["axes"].get(a, "") for a in axes), str(r["seed"]), r["status"],
          cell(r.get("converged")), _mm(r.get("max_final_error_m")), _num(r.get("arrival_s")),
          _mm(r.get("tracking_rms_m")), cell(r.get("qp_failures")), cell(r.get("dropped")),
          str(r.get("commit", ""))[:10], r.get("error", "")] for r in rows),
    )  # fmt: skip
    path.write_text("\n".join(text) + "\n")


def write_report(out: Path, spec: SweepSpec, rows: list[dict[str, Any]], info: dict[str, Any],
                 figures: bool = True) -> list[Path]:  # fmt: skip
    """``results.csv``, ``points.csv``, figures (optional) and ``results.md`` in ``out``; returns the figures."""
    out.mkdir(parents=True, exist_ok=True)
    write_results_csv(out / "results.csv", spec, rows)
    table = points(rows)
    write_points_csv(out / "points.csv", spec, table)
    figs = write_figures(out, spec, rows) if figures else []
    write_results_md(out / "results.md", spec, rows, table, figs, info)
    return figs
