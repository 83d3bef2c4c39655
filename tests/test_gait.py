# SPDX-License-Identifier: Apache-2.0
"""Gait schedule, footholds, support polygons and the COP parametrisation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coloco.models.cop import parametrize_support
from coloco.models.gait import DIAGONALS, AgentGait, FootLayout, GaitSchedule
from coloco.models.support import convex_hull, distance_outside


def test_domain_indicator_is_the_papers_zeta() -> None:
    s = GaitSchedule(n_domains=5, samples_per_domain=4)
    assert [s.domain(k) for k in range(0, 24)] == [1] * 4 + [2] * 4 + [3] * 4 + [4] * 4 + [5] * 8
    assert s.domain_duration == pytest.approx(0.32)
    with pytest.raises(ValueError):
        GaitSchedule(2)


@pytest.mark.parametrize("phase", [0, 1])
def test_stance_sequence_start_trot_stop(phase: int) -> None:
    s = GaitSchedule(n_domains=7, phase=phase)
    assert s.stance(1) == s.stance(7) == (True, True, True, True)
    assert [s.kind(d) for d in range(1, 8)] == ["start"] + ["trot"] * 5 + ["stop"]
    for d in range(2, 7):
        down = [i for i, v in enumerate(s.stance(d)) if v]
        assert tuple(down) == DIAGONALS[(phase + d - 2) % 2]
        assert s.stance(d) != s.stance(d + 1) or d == 6  # diagonals alternate


@given(m=st.integers(3, 30), phase=st.integers(0, 1))
@settings(max_examples=30, deadline=None)
def test_every_swing_lands_where_the_foot_stands_next(m: int, phase: int) -> None:
    s = GaitSchedule(n_domains=m, phase=phase)
    for d in range(1, m):
        for f in range(4):
            _, touch = s.foothold_index(f, d)
            lift_next, _ = s.foothold_index(f, d + 1)
            assert touch == lift_next
            if s.stance(d)[f]:
                assert s.foothold_index(f, d)[0] == touch  # stance feet do not move


def test_body_advances_md_minus_3_steps_and_target_is_stop_centre() -> None:
    agent = AgentGait(start=(0.0, 1.0), step=(0.05, 0.01), schedule=GaitSchedule(20))
    np.testing.assert_allclose(agent.target, [0.85, 1.17])
    V, active = agent.support(20)
    assert active.all()
    np.testing.assert_allclose(V.mean(axis=0), agent.target)
    V1, _ = agent.support(1)
    np.testing.assert_allclose(V1.mean(axis=0), agent.start)


def test_supports_are_rectangles_and_diagonal_segments() -> None:
    layout = FootLayout(0.3, 0.15)
    agent = AgentGait(start=(0.0, 0.0), step=(0.05, 0.0), schedule=GaitSchedule(6), layout=layout)
    V, active = agent.support(3)
    assert active.sum() == 2
    hull = convex_hull(V[active])
    assert len(hull) == 2
    V, active = agent.support(1)
    np.testing.assert_allclose(np.sort(V[:, 0]), [-0.3, -0.3, 0.3, 0.3])
    assert len(convex_hull(V)) == 4


def test_reference_line_is_constant_velocity_between_start_and_stop_domains() -> None:
    sched = GaitSchedule(10)
    agent = AgentGait(start=(0.0, 0.0), step=(0.05, 0.0), schedule=sched)
    T = sched.domain_duration
    p, v = agent.com_reference(0.5 * T)
    np.testing.assert_allclose(p, [0, 0])
    np.testing.assert_allclose(v, [0, 0])
    p, v = agent.com_reference(5 * T)
    np.testing.assert_allclose(v, [0.35 / (8 * T), 0.0])
    np.testing.assert_allclose(p, [0.35 * 4 / 8, 0.0])
    p, v = agent.com_reference(9.5 * T)
    np.testing.assert_allclose(p, agent.target)
    np.testing.assert_allclose(v, 0.0)


@given(yaw=st.floats(-3.1, 3.1), a=st.floats(0.05, 0.5), b=st.floats(0.05, 0.5),
       w=st.tuples(st.floats(-1, 1), st.floats(-1, 1)))  # fmt: skip
@settings(max_examples=50, deadline=None)
def test_cop_parametrisation_spans_exactly_the_support(yaw: float, a: float, b: float, w: tuple) -> None:
    V = FootLayout(a, b).offsets(yaw) + np.array([0.3, -0.2])
    rect = parametrize_support(V, np.ones(4, bool))
    # The four corners are the vertices, any admissible w stays inside.
    for corner, (s1, s2) in zip(V, [(1, 1), (1, -1), (-1, 1), (-1, -1)], strict=True):
        np.testing.assert_allclose(rect.cop([s1, s2]), corner, atol=1e-12)
    assert distance_outside(rect.cop(w), V) < 1e-12
    seg = parametrize_support(V, np.array([True, False, False, True]))
    np.testing.assert_allclose(seg.cop([-1, 0]), V[0], atol=1e-12)
    np.testing.assert_allclose(seg.cop([1, 0]), V[3], atol=1e-12)
    assert seg.upper[1] == seg.lower[1] == 0.0


def test_distance_outside_polygon_segment_point() -> None:
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert distance_outside([0.5, 0.5], square) == 0.0
    assert distance_outside([2.0, 0.5], square) == pytest.approx(1.0)
    assert distance_outside([2.0, 2.0], square) == pytest.approx(np.sqrt(2))
    seg = np.array([[0, 0], [1, 1]], float)
    assert distance_outside([0.5, 0.5], seg) == pytest.approx(0.0, abs=1e-12)
    assert distance_outside([1.0, 0.0], seg) == pytest.approx(np.sqrt(0.5))
    assert distance_outside([3.0, 4.0], np.array([[0.0, 0.0]])) == pytest.approx(5.0)


def test_non_parallelogram_support_is_rejected() -> None:
    V = np.array([[0.3, 0.15], [0.3, -0.15], [-0.3, 0.2], [-0.3, -0.15]])
    with pytest.raises(ValueError, match="parallelogram"):
        parametrize_support(V, np.ones(4, bool))
