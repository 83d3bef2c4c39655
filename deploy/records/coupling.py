# SPDX-License-Identifier: Apache-2.0
"""How strongly a full-order run loads its bars: RMS bar force and link-length drift per edge.

A bar ``k`` joins the agents of edge ``k`` of the team graph (``edges``; by default the path: agents ``k``
and ``k + 1``), as :class:`coloco.simhost.pybullet_world.PyBulletWorld` places them.
Its *link length* is the horizontal (x-y) distance between the two agents' measured model COMs — the
length of the interconnection the LIP network plans with; its *drift* is that length minus its value
at the first tick (m, signed). The bar's own length is held by its constraints and says nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def coupling_metrics(com: Array, bar_forces: Array, edges: Sequence[tuple[int, int]] | None = None) -> dict[str, Any]:
    """Per-edge coupling figures of a run.

    Args:
        com: (T, N, ≥ 2) measured COM per tick and agent, world frame (m); only x-y is used.
        bar_forces: (T, B, 2, 3) force of each bar on its two end effectors per tick (world, N).
        edges: the bars' agent pairs (B pairs of 0-based indices); None: the path (k, k + 1).

    Returns:
        ``rms_bar_force_n`` (B,): sqrt of the mean over ticks and both ends of ‖F‖² (N);
        ``link_drift_max_m`` (B,): max over ticks of |length − initial length| (m);
        ``link_drift_final_m`` (B,): length − initial length at the last tick (m, signed).
        Empty lists when there are no ticks or no bars.
    """
    com = np.asarray(com, float)
    forces = np.asarray(bar_forces, float)
    n_ticks = min(len(com), len(forces))
    n_bars = forces.shape[1] if forces.ndim == 4 else 0
    if n_ticks == 0 or n_bars == 0:
        return {"rms_bar_force_n": [], "link_drift_max_m": [], "link_drift_final_m": []}
    pairs = np.array([(k, k + 1) for k in range(n_bars)] if edges is None else list(edges), int).reshape(-1, 2)
    if len(pairs) != n_bars:
        raise ValueError(f"{n_bars} bars need {n_bars} edges, got {len(pairs)}")
    if pairs.max() >= com.shape[1]:
        raise ValueError(f"the bars' edges name agent {pairs.max() + 1}, the COMs hold {com.shape[1]} agents")
    magnitude_sq = np.sum(forces[:n_ticks] ** 2, axis=-1)  # (T, B, 2)
    rms = np.sqrt(magnitude_sq.mean(axis=(0, 2)))
    xy = com[:n_ticks, :, :2]
    length = np.linalg.norm(xy[:, pairs[:, 1]] - xy[:, pairs[:, 0]], axis=-1)  # (T, B)
    drift = length - length[0]
    return {
        "rms_bar_force_n": rms.tolist(),
        "link_drift_max_m": np.abs(drift).max(axis=0).tolist(),
        "link_drift_final_m": drift[-1].tolist(),
    }
