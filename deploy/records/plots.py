# SPDX-License-Identifier: Apache-2.0
"""Figures of reduced-order runs, after the paper's Fig. 5: COM and COP paths per agent."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from coloco.deploy import assemble
from coloco.deploy.config.scenario import Scenario
from coloco.simhost.lip_record import ReducedRecord


def plot_paths(scenario: Scenario, record: ReducedRecord, out_dir: Path) -> list[Path]:
    """Write ``paths.png`` (all agents in the x–y plane) and ``com_cop.png`` (x(t), y(t) per agent)."""
    X, U, _ = record.arrays()
    n = scenario.n_agents
    team = assemble.team(scenario)
    t = np.arange(len(U)) * record.dt
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    written = []

    fig, ax = plt.subplots(figsize=(8, 2.2 + 1.2 * n))
    for i, agent in enumerate(team.agents):
        c = colors[i % len(colors)]
        for d in range(1, scenario.domains + 1):
            V, active = agent.support(d)
            ax.plot(*V[active].T, "s", ms=2.5, color=c, alpha=0.25)
        ax.plot(U[:, 2 * i], U[:, 2 * i + 1], ".", ms=2, color=c, alpha=0.5, label=f"COP {i + 1}")
        ax.plot(X[:, 2 * i], X[:, 2 * i + 1], "-", lw=1.6, color=c, label=f"COM {i + 1}")
        ax.plot(*agent.target, "x", ms=9, mew=2, color="k")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{scenario.name}: COM and COP paths (x = target, squares = footholds)")
    ax.legend(ncol=min(n, 4) * 2, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18))
    fig.tight_layout()
    written.append(out_dir / "paths.png")
    fig.savefig(written[-1], dpi=130)
    plt.close(fig)

    fig, axes = plt.subplots(n, 2, figsize=(10, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for i in range(n):
        for c, name in enumerate("xy"):
            ax = axes[i, c]
            ax.plot(t, U[:, 2 * i + c], lw=0.8, color="tab:orange", label="COP")
            ax.plot(t, X[1:, 2 * i + c], lw=1.4, color="tab:blue", label="COM")
            ax.axhline(team.agents[i].target[c], color="k", lw=0.6, ls="--")
            ax.set_ylabel(f"agent {i + 1}: {name} (m)")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"{scenario.name}: COM and COP of every agent (dashed: target)")
    fig.tight_layout()
    written.append(out_dir / "com_cop.png")
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)
    return written
