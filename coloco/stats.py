# SPDX-License-Identifier: Apache-2.0
"""The summary statistics coloco reports for timings and errors."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def summary_stats(values: Sequence[float]) -> dict[str, float | int | None]:
    """``{median, p99, max, count}`` of ``values``; the three figures are None when there are none."""
    if len(values) == 0:
        return {"median": None, "p99": None, "max": None, "count": 0}
    v = np.asarray(values, float)
    return {"median": float(np.median(v)), "p99": float(np.percentile(v, 99)), "max": float(v.max()), "count": len(v)}
