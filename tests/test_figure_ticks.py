# SPDX-License-Identifier: Apache-2.0
"""Study figures' log-x tick labels: the grid's values as written, blank where they would collide."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from coloco.deploy.sweeps.sweep_report import spaced_labels  # (selects the Agg backend)

DELAYS = [0.0, 10.0, 20.0, 50.0, 100.0, 200.0, 300.0, 400.0, 1000.0]


def _symlog_positions(values: list[float]) -> np.ndarray:
    fig, ax = plt.subplots()
    ax.set_xscale("symlog", linthresh=10.0)
    positions = ax.xaxis.get_transform().transform(np.asarray(values))
    plt.close(fig)
    return positions


def test_crowded_log_ticks_keep_the_first_and_blank_the_ones_that_would_overlap() -> None:
    positions = _symlog_positions(DELAYS)
    labels = spaced_labels(DELAYS, positions, width_in=3.5)
    assert labels[:5] == ["0", "10", "20", "50", "100"]
    assert "" in labels[5:8]  # 200, 300 and 400 are closer than their labels' widths on a 3.5-inch axis
    assert labels[-1] == "1000"
    assert all(lab in ("", f"{v:g}") for v, lab in zip(DELAYS, labels, strict=True))
    assert spaced_labels(DELAYS, positions, width_in=5.0)[5:8] == ["200", "", "400"]


def test_a_wide_axis_labels_every_value() -> None:
    assert spaced_labels(DELAYS, _symlog_positions(DELAYS), width_in=40.0) == [f"{v:g}" for v in DELAYS]


def test_a_single_value_is_labelled() -> None:
    assert spaced_labels([5.0], [1.0], width_in=1.0) == ["5"]
