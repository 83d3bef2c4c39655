# SPDX-License-Identifier: Apache-2.0
"""The one-process full-order loop: layout and world placement, scenario keys, a short walk of two agents."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coloco.deploy.assemble import robot_foot_layout, world_config
from coloco.deploy.config.scenario import parse_scenario
from coloco.deploy.run.fullorder import JOINT_GROUPS, run_fullorder
from coloco.errors import ConfigError
from coloco.models.lip import InterconnectedLIP
from coloco.models.robot import RobotDescription, RobotParams
from coloco.simhost.pybullet_world import PyBulletWorld

DESC = RobotDescription()


def scenario(**extra: object):
    data = {
        "name": "full-test",
        "world": "pybullet",
        "agents": [{"start": [0.0, 0.0]}, {"start": [0.0, 1.0]}],
        "step": [0.05, 0.0],
        "domains": 8,
        "bars": {"mass_kg": 0.5},
    }
    data.update(extra)
    return parse_scenario(data)


def test_foot_layout_is_the_robots_nominal_stance() -> None:
    layout = robot_foot_layout(DESC)
    P = RobotParams()
    # feet stand under the hip-pitch axes: x = ±hip_x, y = ±(hip_y + thigh_offset) from the torso centre
    assert math.isclose(layout.half_length, P.hip_x, abs_tol=1e-9)
    assert math.isclose(layout.half_width, P.hip_y + P.thigh_offset, abs_tol=1e-9)


def test_world_places_each_com_on_its_start() -> None:
    sc = scenario(agents=[{"start": [0.1, -0.2]}, {"start": [0.1, 0.8]}])
    with PyBulletWorld(world_config(sc, DESC)) as world:
        for i, agent in enumerate(sc.agents):
            q, _ = world.state(i)
            np.testing.assert_allclose(DESC.center_of_mass(q)[:2], agent.start, atol=1e-9)
        assert len(world.bars) == 1 and math.isclose(world.bars[0].mass, 0.5)


def test_planner_state_projection_removes_link_rates_only() -> None:
    model = InterconnectedLIP(3)
    rng = np.random.default_rng(5)
    r = np.array([0.2, 1.0, 0.0, 0.0, -0.5, -1.0]) + rng.normal(scale=0.01, size=6)
    rd = rng.normal(scale=0.05, size=6)
    x = np.concatenate([r, rd])
    p = model.project_velocities(x)
    np.testing.assert_array_equal(p[:6], r)  # positions untouched
    _, rates = model.constraint_residuals(p)
    np.testing.assert_allclose(rates, 0.0, atol=1e-12)  # e_kᵀ ė_k = 0 on every link
    np.testing.assert_allclose(p[6:].reshape(3, 2).mean(axis=0), rd.reshape(3, 2).mean(axis=0), atol=1e-12)
    # minimal: the change is orthogonal to every velocity that already satisfies the links
    J = model.constraint_jacobian(r)
    null = np.linalg.svd(J)[2][J.shape[0] :]
    np.testing.assert_allclose(null @ (p[6:] - rd), 0.0, atol=1e-12)
    np.testing.assert_allclose(model.project_velocities(p), p, atol=1e-12)  # idempotent


def test_full_order_keys_are_validated() -> None:
    with pytest.raises(ConfigError, match=r"bars\.mass_kg"):
        scenario(bars={"mass_kg": -1.0})
    with pytest.raises(ConfigError, match=r"wbc\.com"):
        scenario(wbc={"com": [400.0, -1.0]})
    with pytest.raises(ConfigError, match=r"terrain\.kind"):
        scenario(terrain={"kind": "hills"})
    with pytest.raises(ConfigError, match=r"robot\.gear_ratio"):
        scenario(robot={"gear_ratio": 0.0})
    sc = scenario(terrain={"kind": "steps", "heights_cm": [-1.0, 1.0], "seed": 3}, robot={"gear_ratio": 20.0})
    assert sc.terrain.heights_cm == (-1.0, 1.0) and sc.robot.gear_ratio == 20.0


@pytest.mark.slow
def test_two_agents_with_a_bar_walk_eight_domains() -> None:
    result = run_fullorder(scenario())
    s = result.summary
    assert s["outcome"] == "completed" and s["fell"] == [False, False]
    # 8 domains advance 5 steps of 5 cm: every agent ends near its target
    np.testing.assert_allclose(s["targets_m"], [[0.25, 0.0], [0.25, 1.0]])
    assert max(s["final_error_m"]) < 0.02
    assert min(s["progress_m"]) > 0.2
    assert s["success"]
    assert s["qp_failures"] == 0 and s["plan_failures"] == 0
    assert set(s["peak_torque_nm"]) == set(JOINT_GROUPS)
    assert s["peak_torque_nm"]["knee"] <= 87.5 + 1e-6
    assert max(s["com_rms_error_m"]) < 0.01
    rec = result.record
    assert rec.ticks == 8 * 320 and rec.tau.shape == (8 * 320, 2, 16)
    # the QP carries each robot's weight on average (the bar adds ±2.5 N to each)
    fz = rec.forces[:, :, :, 2].sum(axis=2).mean(axis=0)
    np.testing.assert_allclose(fz, DESC.total_mass * 9.81, rtol=0.02)
    for key in ("agent_tick_ms", "event_ms"):
        assert set(s[key]) >= {"median", "p99"} and s[key]["count"] > 0
    assert s["rtf"] > 0
    # the coupling figures, one per bar: the RMS force lies below the peak, the link barely drifts
    assert len(s["rms_bar_force_n"]) == len(s["link_drift_max_m"]) == len(s["link_drift_final_m"]) == 1
    assert 0 < s["rms_bar_force_n"][0] <= s["peak_bar_force_n"]
    assert abs(s["link_drift_final_m"][0]) <= s["link_drift_max_m"][0] < 0.05


@pytest.mark.slow
def test_locked_arm_holds_the_end_effector_in_the_torso_frame_while_walking() -> None:
    """``wbc.arm: locked`` welds each end effector to its torso: while two robots walk with a 4.5 kg bar,
    the end effector stays within 2 mm of its initial point in the torso frame."""
    held: list[np.ndarray] = []

    def observe(world: PyBulletWorld, tick: int) -> None:
        held.append(np.array([world.ee_in_torso(i) for i in range(world.n_robots)]))

    result = run_fullorder(scenario(domains=6, bars={"mass_kg": 4.5}, wbc={"arm": "locked"}), observe=observe)
    assert result.summary["outcome"] == "completed"
    path = np.array(held)  # (T, N, 3)
    assert len(path) == 6 * 320
    drift = np.linalg.norm(path - path[0], axis=-1).max()
    assert drift < 2e-3, f"end effector moved {drift * 1e3:.2f} mm in the torso frame"
