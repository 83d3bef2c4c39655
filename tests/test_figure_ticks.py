# SPDX-License-Identifier: Apache-2.0
"""Study figures' log-x tick labels (the grid's values as written, blank where they would collide) and headings
(wrapped to the figure, never cut off by its edges)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from coloco.deploy.sweeps.sweep_report import figure_heading, spaced_labels  # (selects the Agg backend)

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


def test_a_long_heading_on_a_narrow_figure_wraps_inside_it_and_above_the_axes() -> None:
    """comms-distributed's one-column delay figure (5.2 in wide) cut its title and note at both edges."""
    title = "comms-distributed: paper-n2 versus one-way delay on the agent links (jitter std 20 %)"
    note = "success rate: bars = 95 % Wilson interval; hollow = fewer than 5 runs (n per point: points.csv)"
    fig, ax = plt.subplots(figsize=(5.2, 9.5))
    heading, top = figure_heading(title, note, 5.2, 9.5)
    assert heading.replace("\n", " ") == f"{title} {note}" and heading.count("\n") >= 3
    text = fig.suptitle(heading, fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, top))
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    box, frame = text.get_window_extent(renderer), fig.bbox
    assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and box.y1 <= frame.y1
    assert ax.get_window_extent(renderer).y1 < box.y0  # the axes start below the heading's last line
    plt.close(fig)
    wide_heading, wide_top = figure_heading(title, note, 13.6, 9.5)
    assert wide_heading.count("\n") == 1 and abs(wide_top - 0.95) < 0.005  # one line each, as before
