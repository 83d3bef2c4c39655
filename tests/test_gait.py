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


def test_a_turn_bends_footholds_target_and_reference_as_computed_by_hand() -> None:
    # m_d = 7: foothold indices 1 … 4 land in domains 2 … 5; from domain 4 on the step is (0, 0.02).
    g = AgentGait((0.0, 0.0), (0.03, 0.0), GaitSchedule(7), turns=((4, (0.0, 0.02)),))
    np.testing.assert_allclose(g.knots(), [[0, 0], [0.03, 0], [0.06, 0], [0.06, 0.02], [0.06, 0.04]], atol=1e-15)
    np.testing.assert_allclose(g.target, [0.06, 0.04], atol=1e-15)
    # domain 5 (phase 0): FR+RL stand on index 3, FL swings from index 2 to index 4
    lift, touch = g.feet(5)
    np.testing.assert_allclose(lift[0], [0.36, 0.15], atol=1e-15)
    np.testing.assert_allclose(touch[0], [0.36, 0.19], atol=1e-15)
    np.testing.assert_allclose(lift[1], [0.36, -0.13], atol=1e-15)
    # the reference passes index σ = 2.5 (between the corner and the next knot) at t1 + 2.5/4 (t2 − t1)
    t1, t2 = 0.32, 6 * 0.32
    p, v = g.com_references(np.array([0.0, t1 + 0.25 * (t2 - t1), t1 + 0.625 * (t2 - t1), 3.0]))
    np.testing.assert_allclose(p, [[0, 0], [0.03, 0], [0.06, 0.01], [0.06, 0.04]], atol=1e-15)
    np.testing.assert_allclose(v, [[0, 0], [0.03 * 4 / 1.6, 0], [0, 0.02 * 4 / 1.6], [0, 0]], atol=1e-15)
    np.testing.assert_allclose(g.com_reference(t1 + 0.625 * (t2 - t1))[0], [0.06, 0.01], atol=1e-15)


def test_without_turns_the_references_are_the_straight_line_bit_for_bit() -> None:
    g = AgentGait((0.1, -0.2), (0.03, 0.01), GaitSchedule(9))
    t = np.linspace(0.0, 3.5, 57)
    p0, p1, t1, t2 = g.reference_line()
    s = np.clip((t - t1) / (t2 - t1), 0.0, 1.0)
    p, v = g.com_references(t)
    assert np.array_equal(p, p0 + s[:, None] * (p1 - p0))
    assert np.array_equal(v[(t > t1) & (t < t2)][0], (p1 - p0) / (t2 - t1))
    same = AgentGait((0.1, -0.2), (0.03, 0.01), GaitSchedule(9), turns=((5, (0.03, 0.01)),))
    np.testing.assert_allclose(same.com_references(t)[0], p, atol=1e-15)
    np.testing.assert_allclose(same.foothold(2, 6), g.foothold(2, 6), atol=1e-15)


@pytest.mark.parametrize("turns", [((2, (0.0, 0.1)),), ((6, (0.0, 0.1)),), ((4, (0, 0)), (4, (0, 1)))])
def test_turns_outside_the_trot_steps_or_out_of_order_are_refused(turns) -> None:
    with pytest.raises(ValueError, match="turn domains"):
        AgentGait((0.0, 0.0), (0.03, 0.0), GaitSchedule(7), turns=turns)
