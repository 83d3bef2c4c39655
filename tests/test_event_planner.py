# SPDX-License-Identifier: Apache-2.0
"""The planner's stale-state predictors (``comms.predict_model``) against closed forms."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from coloco.deploy.assemble import make_event_planner
from coloco.deploy.config.scenario import load_scenario, parse_scenario
from coloco.errors import ConfigError
from coloco.supervisor.event_planner import MAX_ACC_SPAN_S, EventPlanner

ROOT = Path(__file__).resolve().parents[1]
FULL_N2 = ROOT / "deploy/scenarios/full-n2.yaml"


def planner(**comms) -> EventPlanner:
    data = yaml.safe_load(FULL_N2.read_text())
    data["comms"] = {**data.get("comms", {}), **comms}
    return make_event_planner(parse_scenario(data, str(FULL_N2)))


def moving(t: float, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x(t) = x0 + v0 t + a t² / 2 for both agents (N = 2, x-y)."""
    x0, v0 = np.array([[0.0, 0.0], [0.0, 1.0]]), np.array([[0.2, 0.01], [0.18, -0.02]])
    return x0 + v0 * t + 0.5 * a * t * t, v0 + a * t


def test_constant_acceleration_is_exact_on_a_uniformly_accelerated_com() -> None:
    p, a = planner(predict_model="const_acc"), np.array([[0.5, -0.3], [1.2, 0.4]])
    for t in (0.259, 0.269, 0.279):  # reports every 10 ms; the last one 21 ms before the domain start
        com, vel = moving(t, a)
        for i in range(2):
            p.observe(i, t, com[i], vel[i])
    want_com, want_vel = moving(0.3, a)
    com, vel = p.predict_to(0.3)
    np.testing.assert_allclose(com, want_com, atol=1e-12)
    np.testing.assert_allclose(vel, want_vel, atol=1e-12)
    lip_com, _ = planner(predict_model="lip").predict_to(0.3)  # nothing observed: at rest at the starts
    np.testing.assert_allclose(lip_com, [[0.0, 0.0], [0.0, 1.0]], atol=1e-12)


def test_states_too_far_apart_give_no_acceleration_and_a_repeat_changes_nothing() -> None:
    p, a = planner(predict_model="const_acc"), np.array([[0.5, -0.3], [1.2, 0.4]])
    t0, t1 = 0.2, 0.2 + MAX_ACC_SPAN_S + 0.01  # a lost report or two too many
    for t in (t0, t1, t1):  # the newest one arrives twice (a duplicate)
        com, vel = moving(t, a)
        for i in range(2):
            p.observe(i, t, com[i], vel[i])
    com1, vel1 = moving(t1, a)
    com, vel = p.predict_to(0.3)
    np.testing.assert_allclose(com, com1 + vel1 * (0.3 - t1), atol=1e-12)  # constant velocity
    np.testing.assert_allclose(vel, vel1, atol=1e-12)


def test_the_scenario_chooses_the_predictor() -> None:
    assert make_event_planner(load_scenario(FULL_N2)).predict_model == "lip"
    assert planner(predict_model="const_acc").predict_model == "const_acc"
    with pytest.raises(ConfigError) as err:
        planner(predict_model="kalman")
    assert err.value.field == "comms.predict_model"
