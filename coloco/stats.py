# SPDX-License-Identifier: Apache-2.0
"""The summary statistics coloco reports for timings and errors, and how they print."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np


def summary_stats(values: Sequence[float] | np.ndarray) -> dict[str, float | int | None]:
    """``{median, p99, max, count}`` of the finite ``values`` (NaN marks "not measured", e.g. a
    failed solve); the three figures are None when there are none."""
    v = np.asarray(values, float).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"median": None, "p99": None, "max": None, "count": 0}
    return {"median": float(np.median(v)), "p99": float(np.percentile(v, 99)), "max": float(v.max()),
            "count": int(v.size)}  # fmt: skip


def median_p99(stats: Mapping[str, Any], spec: str = ".3f") -> str:
    """``"<median> / <p99>"`` of :func:`summary_stats` output, ``"- / -"`` when nothing was measured."""
    return " / ".join("-" if stats.get(k) is None else format(stats[k], spec) for k in ("median", "p99"))
