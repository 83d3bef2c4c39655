# SPDX-License-Identifier: Apache-2.0
"""The row layout of an agent's stacked task arrays (22 rows; :mod:`coloco.agents.dynamics` fills them):
COM (3), torso angular velocity (3), end effector (3), wrist joint (1), feet fl, fr, rl, rr (3 each)."""

from __future__ import annotations

#: Rows of the stacked task arrays: COM (3), torso angular velocity (3), end effector (3),
#: wrist joint (1), feet fl, fr, rl, rr (3 each).
ROW_COM = slice(0, 3)


ROW_TORSO = slice(3, 6)


ROW_EE = slice(6, 9)


ROW_WRIST = 9


N_TASK_ROWS = 22


def foot_rows(foot: int) -> slice:
    """Rows of foot ``foot`` (0 … 3, canonical leg order) in the stacked task arrays."""
    return slice(10 + 3 * foot, 13 + 3 * foot)
