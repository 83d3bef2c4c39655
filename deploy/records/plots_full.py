# SPDX-License-Identifier: Apache-2.0
"""Figures of full-order runs after the paper's Figs. 6–8: virtual constraints y_x, y_y, y_z,
joint torques, ‖δ‖ per agent, and the COM paths."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from coloco.deploy import assemble
from coloco.deploy.config.scenario import Scenario
from coloco.deploy.run.fullorder import FullOrderRecord

#: Front-left leg torques shown in the paper's Figs. 6–7 (canonical joint indices) and their labels.
FL_JOINTS = ((0, "rFHip (hip roll)"), (1, "pFHip (hip pitch)"), (2, "FKnee (knee)"))


def plot_fullorder(scenario: Scenario, record: FullOrderRecord, out_dir: Path) -> list[Path]:
    """Write ``outputs.png``, ``torques.png``, ``delta.png`` and ``com_paths.png`` into ``out_dir``."""
    n = scenario.n_agents
    T = record.ticks
    t = np.arange(T) * record.dt
    written: list[Path] = []

    def save(fig, name: str) -> None:
        fig.tight_layout()
        written.append(out_dir / name)
        fig.savefig(written[-1], dpi=110)
        plt.close(fig)

    fig, axes = plt.subplots(n, 1, figsize=(9, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for i in range(n):
        ax = axes[i, 0]
        for c, label in enumerate(("y_x", "y_y", "y_z")):
            ax.plot(t, record.y[:T, i, c] * 1000, lw=0.9, label=label)
        ax.set_ylabel(f"agent {i + 1} (mm)")
        ax.axhline(0, color="k", lw=0.5)
    axes[0, 0].legend(ncol=3, fontsize=8)
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle(f"{scenario.name}: COM virtual constraints y = h0(q) − hd(t) (Fig. 6a/c)")
    save(fig, "outputs.png")

    fig, axes = plt.subplots(n, 1, figsize=(9, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for i in range(n):
        ax = axes[i, 0]
        for j, label in FL_JOINTS:
            ax.plot(t, record.tau[:T, i, j], lw=0.8, label=label)
        ax.set_ylabel(f"agent {i + 1} (N·m)")
    limit = scenario.robot.gear_ratio * scenario.robot.motor_torque_limit
    for ax in axes[:, 0]:
        ax.axhline(limit, color="r", lw=0.5, ls="--")
        ax.axhline(-limit, color="r", lw=0.5, ls="--")
    axes[0, 0].legend(ncol=3, fontsize=8)
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle(f"{scenario.name}: front-left leg joint torques, after the gearbox (dashed: limit) (Fig. 6b/d)")
    save(fig, "torques.png")

    fig, axes = plt.subplots(n, 1, figsize=(9, 1.6 * n + 0.6), sharex=True, squeeze=False)
    for i in range(n):
        axes[i, 0].semilogy(t, np.maximum(record.delta_norm[:T, i], 1e-12), lw=0.8)
        axes[i, 0].set_ylabel(f"‖δ‖ agent {i + 1}")
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle(f"{scenario.name}: two-norm of the defect δ (Fig. 8)")
    save(fig, "delta.png")

    fig, ax = plt.subplots(figsize=(8, 2.2 + 1.1 * n))
    targets = assemble.team(scenario).targets()
    for i in range(n):
        line = ax.plot(record.com[:T, i, 0], record.com[:T, i, 1], lw=1.5, label=f"COM {i + 1}")[0]
        ax.plot(record.com_ref[:T, i, 0], record.com_ref[:T, i, 1], lw=0.8, ls="--", color=line.get_color())
        ax.plot(*targets[i], "x", ms=9, mew=2, color="k")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)
    ax.set_title(f"{scenario.name}: measured (solid) and desired (dashed) COM paths, x = target")
    save(fig, "com_paths.png")
    return written
