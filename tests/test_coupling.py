# SPDX-License-Identifier: Apache-2.0
"""Coupling figures of a full-order summary against a hand-computed case."""

import numpy as np
import pytest

from coloco.deploy.records.coupling import coupling_metrics


def test_rms_force_and_link_drift_by_hand() -> None:
    # Three agents, two bars, three ticks. Agent 0 still, agent 1 moves away along y by 3 mm then back
    # by 1 mm; agent 2 moves with agent 1 except at the last tick, when it moves 4 mm along x.
    com = np.zeros((3, 3, 3))
    com[:, 0, :2] = [0.0, 0.0]
    com[:, 1, :2] = [[0.0, 1.0], [0.0, 1.003], [0.0, 1.002]]
    com[:, 2, :2] = [[0.0, 2.0], [0.0, 2.003], [0.004, 2.002]]
    com[:, :, 2] = [5.0, 6.0, 7.0]  # heights are ignored
    forces = np.zeros((3, 2, 2, 3))
    forces[:, 0, 0] = [[3.0, 4.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]  # |F| = 5, 0, 0
    forces[:, 0, 1] = [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]  # |F| = 1, 1, 1
    forces[:, 1, 0] = [[0.0, 2.0, 0.0]] * 3  # |F| = 2 throughout
    forces[:, 1, 1] = [[2.0, 0.0, 0.0]] * 3
    m = coupling_metrics(com, forces)
    assert m["rms_bar_force_n"] == pytest.approx([np.sqrt((25 + 0 + 0 + 1 + 1 + 1) / 6), 2.0])
    # bar 0: length 1, 1.003, 1.002 → drift 0, 3 mm, 2 mm; bar 1: length 1, 1, sqrt(1 + 0.004²)
    assert m["link_drift_max_m"] == pytest.approx([0.003, np.hypot(1.0, 0.004) - 1.0], abs=1e-12)
    assert m["link_drift_final_m"] == pytest.approx([0.002, np.hypot(1.0, 0.004) - 1.0], abs=1e-12)


def test_shortening_is_negative_and_empty_runs_give_empty_lists() -> None:
    com = np.array([[[0.0, 0.0], [0.0, 1.0]], [[0.0, 0.0], [0.0, 0.99]]])
    m = coupling_metrics(com, np.ones((2, 1, 2, 3)))
    assert m["link_drift_final_m"] == pytest.approx([-0.01])
    assert m["link_drift_max_m"] == pytest.approx([0.01])
    assert m["rms_bar_force_n"] == pytest.approx([np.sqrt(3.0)])
    assert coupling_metrics(com, np.zeros((2, 0, 2, 3)))["rms_bar_force_n"] == []
    assert coupling_metrics(com[:0], np.zeros((0, 1, 2, 3)))["link_drift_max_m"] == []


def test_a_cycle_measures_its_closing_bar_between_the_last_and_the_first_agent() -> None:
    # A triangle 1 m a side; agent 3 moves 1 cm away from agent 1 along their bar (the third edge, (2, 0)).
    start = np.array([[0.0, 0.0], [0.0, 1.0], [np.sqrt(0.75), 0.5]])
    moved = start.copy()
    moved[2] += 0.01 * start[2] / np.linalg.norm(start[2])
    m = coupling_metrics(np.stack([start, moved]), np.ones((2, 3, 2, 3)), [(0, 1), (1, 2), (2, 0)])
    assert m["link_drift_final_m"][2] == pytest.approx(0.01, abs=1e-12)
    assert m["link_drift_final_m"][0] == 0.0
    with pytest.raises(ValueError, match="name agent 4"):  # the default path of 3 bars needs 4 agents
        coupling_metrics(np.stack([start, moved]), np.ones((2, 3, 2, 3)))
