# SPDX-License-Identifier: Apache-2.0
"""The summary statistics of timings and errors, and how the run summaries print them."""

from __future__ import annotations

import math

import numpy as np

from coloco.stats import median_p99, summary_stats


def test_summary_stats_of_known_values() -> None:
    s = summary_stats(list(range(1, 101)))  # 1 … 100
    assert s == {"median": 50.5, "p99": 99.01, "max": 100.0, "count": 100}


def test_nan_means_not_measured_and_is_left_out() -> None:
    assert summary_stats([1.0, math.nan, 3.0, math.inf]) == summary_stats([1.0, 3.0])
    assert summary_stats(np.array([[2.0, np.nan], [4.0, 6.0]]))["count"] == 3  # any shape, flattened


def test_nothing_measured_is_none_and_prints_as_dashes() -> None:
    for empty in ([], [math.nan], np.zeros(0)):
        s = summary_stats(empty)
        assert s == {"median": None, "p99": None, "max": None, "count": 0}
        assert median_p99(s) == "- / -"
    assert median_p99(summary_stats([0.25, 0.5]), ".2f") == "0.38 / 0.50"
