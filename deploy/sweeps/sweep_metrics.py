# SPDX-License-Identifier: Apache-2.0
"""Figures of merit of one reduced-order run that the run summary does not have.

- **Arrival time** (s): the first time from which every agent's COM stays within the scenario's
  ``tolerance_m`` of its target (horizontal distance, world frame) until the end of the run;
  ``None`` if the run does not end within it.
- **COM tracking error RMS** (m): root mean square over every tick and agent of the horizontal
  distance between the COM and the gait's COM reference line (``AgentGait.com_reference``: at
  rest at the start until the end of the start domain, then constant velocity to the target at
  the beginning of the stop domain, then at rest). It is the reference the supervisory MPC tracks,
  so it measures the whole loop; the nominal LIP sway of an ideal run gives a floor of a few mm.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from coloco.deploy import assemble
from coloco.deploy.config.scenario import Scenario

Array = NDArray[np.float64]


def com_reference(scenario: Scenario, t: Array) -> Array:
    """Reference COM positions (len(t), N, 2) at times ``t`` (s), m, world frame."""
    out = np.empty((len(t), scenario.n_agents, 2))
    for i, agent in enumerate(assemble.team(scenario).agents):
        out[:, i] = agent.com_references(t)[0]
    return out


def arrival_time_s(positions: Array, targets: Array, tolerance_m: float, dt: float) -> float | None:
    """First time (s) from which every agent stays within ``tolerance_m`` of its target; None if never.

    ``positions`` (T + 1, N, 2) are the COMs at ticks 0 … T (tick = ``dt`` s), ``targets`` (N, 2).
    """
    dist = np.linalg.norm(positions - targets[None], axis=-1)
    inside = np.all(dist <= tolerance_m, axis=1)  # NaN compares False
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float((outside[-1] + 1) * dt) if outside.size else 0.0


def tracking_rms_m(scenario: Scenario, positions: Array, dt: float) -> float:
    """RMS distance (m) of the COMs ``positions`` (T + 1, N, 2) from the reference line."""
    t = np.arange(len(positions)) * dt
    err = np.linalg.norm(positions - com_reference(scenario, t), axis=-1)
    return float(np.sqrt(np.mean(err**2))) if np.all(np.isfinite(err)) else float("inf")


def read_positions(trajectory_csv: Path, n_agents: int, final_com: list[list[float]] | None) -> Array:
    """COM positions (T + 1, N, 2) from ``trajectory.csv`` (ticks 0 … T − 1) and the final COMs."""
    with trajectory_csv.open() as fh:
        head = next(csv.reader(fh))
    cols = [head.index(f"r{i + 1}_{c}") for i in range(n_agents) for c in "xy"]
    data = np.loadtxt(trajectory_csv, delimiter=",", skiprows=1, usecols=cols, ndmin=2)
    rows = [data.reshape(len(data), n_agents, 2)]
    if final_com is not None:
        rows.append(np.asarray(final_com, float).reshape(1, n_agents, 2))
    return np.concatenate(rows)


def position_metrics(scenario: Scenario, positions: Array, tolerance_m: float, dt: float = 1e-3) -> dict[str, Any]:
    """``arrival_s`` (with ``tolerance_m``) and ``tracking_rms_m`` of the COMs ``positions`` (T + 1, N, 2)."""
    return {
        "arrival_s": arrival_time_s(positions, assemble.team(scenario).targets(), tolerance_m, dt),
        "tracking_rms_m": tracking_rms_m(scenario, positions, dt),
    }


def run_metrics(scenario: Scenario, trajectory_csv: Path, summary: dict[str, Any], dt: float = 1e-3) -> dict[str, Any]:
    """``arrival_s`` and ``tracking_rms_m`` of a finished run: full-order summaries carry them already
    (:func:`coloco.deploy.run.launch.launch`); otherwise from ``trajectory.csv`` (None where there is none)."""
    if "arrival_s" in summary and "tracking_rms_m" in summary:
        return {"arrival_s": summary["arrival_s"], "tracking_rms_m": summary["tracking_rms_m"]}
    if not trajectory_csv.exists():
        return {"arrival_s": None, "tracking_rms_m": None}
    positions = read_positions(trajectory_csv, scenario.n_agents, summary.get("final_com"))
    return position_metrics(scenario, positions, scenario.tolerance_m, dt)
