# SPDX-License-Identifier: Apache-2.0
"""The whole-body QP controller (paper Eq. 19): model terms, hand-checkable QPs, PyBullet standing.

Independent checks: Pinocchio terms against finite differences; the QP's solution against a
direct KKT solve of the paper's (τ, F, δ) form when no inequality is active; momentum balance
(ΣF = m g for a static COM); left/right symmetry; friction and torque bounds when they bind;
the documented rank deficiency of a diagonal trot stance; a standing robot in PyBullet.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pinocchio as pin
import pytest

from coloco.agents.controller_settings import WbcSettings
from coloco.agents.dynamics import AgentDynamics
from coloco.agents.references import DomainReference, MeasuredPose, ReferenceGenerator
from coloco.agents.task_rows import ROW_COM, foot_rows
from coloco.agents.wbc import EndEffectorLoadEstimator, WholeBodyController
from coloco.deploy.assemble import robot_foot_layout
from coloco.models.gait import AgentGait, GaitSchedule
from coloco.models.robot import RobotDescription
from coloco.simhost.pybullet_world import PyBulletWorld
from coloco.simhost.world_config import WorldConfig

DESC = RobotDescription()
G = 9.81
MG = DESC.total_mass * G
T_DOMAIN = 0.32
LAYOUT = robot_foot_layout(DESC)


def make_reference(dyn: AgentDynamics, domain: int = 1, com_shift: tuple[float, float] = (0.0, 0.0),
                   t0: float = 0.0, step: tuple[float, float] = (0.05, 0.0)) -> DomainReference:  # fmt: skip
    """A reference from the current pose: the COM planned to move by ``com_shift`` (m) over the domain."""
    com = dyn.com.copy()
    gait = AgentGait((float(com[0]), float(com[1])), step, GaitSchedule(10), LAYOUT)
    gen = ReferenceGenerator(DESC, gait)
    pose = MeasuredPose(com, dyn.com_velocity.copy(), dyn.feet().copy())
    times = np.linspace(0.0, T_DOMAIN, 5)
    s = times / T_DOMAIN
    smooth = s * s * (3 - 2 * s)
    pos = com[:2] + np.outer(smooth, com_shift)
    vel = np.outer(6 * s * (1 - s) / T_DOMAIN, com_shift)
    return gen.build(domain, t0, times, pos, vel, pose)


@pytest.fixture
def static_controller() -> tuple[WholeBodyController, np.ndarray, np.ndarray]:
    ctl = WholeBodyController(DESC)
    q, v = DESC.nominal_configuration(), np.zeros(DESC.nv)
    ctl.dynamics.update(q, v)
    return ctl, q, v


# -- model terms --------------------------------------------------------------------------------
def test_jacobians_and_drifts_match_finite_differences() -> None:
    dyn = AgentDynamics(DESC)
    rng = np.random.default_rng(3)
    q = DESC.nominal_configuration()
    q[7:] += rng.normal(scale=0.1, size=16)
    v = rng.normal(scale=0.3, size=DESC.nv)
    h = 1e-6
    dyn.update(q, v)
    pos0, J0, drift, vel = dyn.position.copy(), dyn.J.copy(), dyn.drift.copy(), dyn.velocity.copy()
    dyn.update(pin.integrate(dyn.model, q, v * h), v)
    pos1, J1 = dyn.position.copy(), dyn.J.copy()
    rows = np.r_[0:3, 6:22]  # position rows (the torso rows carry no position)
    np.testing.assert_allclose((pos1 - pos0)[rows] / h, vel[rows], atol=1e-5)
    # J̇ q̇ = d/dt (J) q̇ at q̈ = 0
    np.testing.assert_allclose(((J1 - J0) @ v / h)[rows], drift[rows], atol=1e-4)
    assert math.isclose(dyn.mass, DESC.total_mass, rel_tol=1e-12)


def test_inverse_mass_matrix_and_bias() -> None:
    dyn = AgentDynamics(DESC)
    q = DESC.nominal_configuration()
    dyn.update(q, np.zeros(DESC.nv))
    M = pin.crba(dyn.model, dyn.data, q)
    M = np.triu(M) + np.triu(M, 1).T
    np.testing.assert_allclose(dyn.Minv @ M, np.eye(DESC.nv), atol=1e-9)
    # at rest H is gravity alone: its base-force part is the weight along world z (base frame = world here)
    np.testing.assert_allclose(dyn.h[:3], [0.0, 0.0, MG], rtol=1e-12, atol=1e-9)


# -- the QP by hand -----------------------------------------------------------------------------
def test_static_pose_forces_sum_to_the_weight_and_are_symmetric(static_controller) -> None:
    ctl, q, v = static_controller
    diag = ctl.step(q, v, 0.0, make_reference(ctl.dynamics))
    assert diag.status == "PIQP_SOLVED" and not diag.fallback
    F = diag.forces
    np.testing.assert_allclose(F.sum(axis=0), [0.0, 0.0, MG], atol=1e-3 * MG)
    # left/right mirror: fl ↔ fr, rl ↔ rr with y negated
    mirror = np.array([1.0, -1.0, 1.0])
    np.testing.assert_allclose(F[1], F[0] * mirror, atol=0.05)
    np.testing.assert_allclose(F[3], F[2] * mirror, atol=0.05)
    tau = diag.tau
    for front, right in ((0, 3), (6, 9)):  # hip roll flips sign, hip pitch and knee equal
        np.testing.assert_allclose(tau[right : right + 3], tau[front : front + 3] * [-1, 1, 1], atol=0.05)
    assert diag.delta_norm < 1e-3
    assert diag.contact_residual < 1e-6
    # the legs carry the weight: front + rear vertical forces split by the COM's position between them
    com_x = ctl.dynamics.com[0]
    feet = ctl.dynamics.feet()
    moment = float(np.sum(F[:, 2] * (feet[:, 0] - com_x)))
    assert abs(moment) < 1e-2 * MG * 0.34


def test_solution_matches_a_direct_kkt_solve_of_the_paper_form(static_controller) -> None:
    """With no inequality active, (19) is an equality-constrained least squares in (τ, F, δ)."""
    ctl, q, v = static_controller
    diag = ctl.step(q, v, 0.0, make_reference(ctl.dynamics, com_shift=(0.0, 0.02)))
    qp = ctl.last_problem()
    n, n_y, m = qp.A_y.shape[1], qp.A_y.shape[0], qp.A.shape[0]
    omega = ctl.settings.defect_weight
    # variables z = (x, δ): cost ½ xᵀW x + ω/2 ‖δ‖², s.t. A_y x + δ = −b_y, A x = b
    H = np.diag(np.r_[qp.weights, np.full(n_y, omega)])
    E = np.block([[qp.A_y, np.eye(n_y)], [qp.A, np.zeros((m, n_y))]])
    e = np.r_[-qp.b_y, qp.b]
    K = np.block([[H, E.T], [E, np.zeros((len(e), len(e)))]])
    z = np.linalg.solve(K, np.r_[np.zeros(n + n_y), e])
    x, delta = z[:n], z[n : n + n_y]
    assert np.all(x[:16] > qp.x_l[:16]) and np.all(x[:16] < qp.x_u[:16])  # no torque bound active
    np.testing.assert_allclose(diag.tau, x[:16], atol=2e-3)
    np.testing.assert_allclose(diag.forces.ravel(), x[16:], atol=2e-3)
    np.testing.assert_allclose(diag.delta, delta, atol=1e-6)


def test_friction_pyramid_binds_under_a_large_lateral_demand(static_controller) -> None:
    ctl, q, v = static_controller
    # Ask for a 1.5 g lateral COM acceleration: beyond what μ/√2 ≈ 0.42 allows, so δ must take the rest.
    ref = make_reference(ctl.dynamics)
    q_shift = q.copy()
    q_shift[1] += 1.5 * G / ctl.gains.com[0]  # COM error y such that K_P y = 1.5 g
    diag = ctl.step(q_shift, v, 0.0, ref)
    assert diag.status == "PIQP_SOLVED"
    F = diag.forces
    mu = ctl.settings.friction / math.sqrt(2.0)
    assert np.all(np.abs(F[:, :2]) <= mu * F[:, 2:3] + 1e-6)
    total = F.sum(axis=0)
    assert abs(total[1]) > 0.9 * mu * total[2]  # the pyramid is (nearly) saturated
    assert diag.delta_norm > 1.0


def test_torque_bounds_hold_when_they_bind(static_controller) -> None:
    ctl0, q, v = static_controller
    free = ctl0.step(q, v, 0.0, make_reference(ctl0.dynamics))
    knee = abs(free.tau[2])
    ctl = WholeBodyController(DESC, settings=WbcSettings(torque_scale=0.8 * knee / DESC.torque_limits[2]))
    ctl.dynamics.update(q, v)
    diag = ctl.step(q, v, 0.0, make_reference(ctl.dynamics))
    assert diag.status == "PIQP_SOLVED"
    assert np.all(np.abs(diag.tau) <= ctl.tau_limit + 1e-6)
    assert math.isclose(np.abs(diag.tau[[2, 5, 8, 11]]).max(), ctl.tau_limit[2], rel_tol=1e-3)
    assert diag.delta_norm > free.delta_norm


def test_trot_stance_is_underactuated_by_one_degree(static_controller) -> None:
    ctl, q, v = static_controller
    ref = make_reference(ctl.dynamics, domain=2)
    assert ref.stance == (True, False, False, True)
    diag = ctl.step(q, v, 0.0, ref)
    qp = ctl.last_problem()
    assert diag.status == "PIQP_SOLVED" and qp.A_y.shape == (16, 22) and qp.A.shape == (6, 22)
    s = np.linalg.svd(np.vstack([qp.A_y, qp.A]), compute_uv=False)
    assert s[-1] < 1e-10 * s[0] < s[-2]  # rank 21 of 22
    np.testing.assert_allclose(diag.forces[[1, 2]], 0.0)  # swing feet carry nothing
    np.testing.assert_allclose(diag.forces.sum(axis=0)[2], MG, rtol=5e-3)


def test_failed_solve_falls_back_to_the_last_torque(static_controller) -> None:
    ctl, q, v = static_controller
    ref = make_reference(ctl.dynamics)
    good = ctl.step(q, v, 0.0, ref)
    for ws in ctl._workspaces.values():
        ws.solver.settings.max_iter = 1
    bad = ctl.step(q, v, 0.001, ref)
    assert bad.fallback and bad.status == "PIQP_MAX_ITER_REACHED"
    assert ctl.failures == 1
    np.testing.assert_array_equal(bad.tau, good.tau)
    assert math.isnan(bad.delta_norm)


# -- references -----------------------------------------------------------------------------------
def test_reference_curves() -> None:
    dyn = AgentDynamics(DESC)
    dyn.update(DESC.nominal_configuration(), np.zeros(DESC.nv))
    ref = make_reference(dyn, domain=2, com_shift=(0.03, 0.0), t0=1.0)
    pos0, vel0, _ = (a.copy() for a in ref.evaluate(1.0))
    np.testing.assert_allclose(pos0[ROW_COM], dyn.com, atol=1e-12)
    np.testing.assert_allclose(vel0[ROW_COM], 0.0, atol=1e-12)
    pos1, vel1, acc1 = (a.copy() for a in ref.evaluate(1.0 + T_DOMAIN))
    np.testing.assert_allclose(pos1[:2], dyn.com[:2] + np.array([0.03, 0.0]), atol=1e-3)
    np.testing.assert_allclose(pos1[6:9] - pos1[:3], DESC.nominal_offsets[DESC.ee_frame], atol=1e-12)
    # domain 2: FL + RR stand (held), FR and RL swing from their feet to foothold 1
    for k in (0, 3):
        np.testing.assert_allclose(pos1[foot_rows(k)], dyn.feet()[k], atol=1e-12)
    gait_touch = ReferenceGenerator(DESC, AgentGait((dyn.com[0], dyn.com[1]), (0.05, 0.0), GaitSchedule(10),
                                                    LAYOUT)).gait.feet(2)[1]  # fmt: skip
    for k in (1, 2):
        np.testing.assert_allclose(pos1[foot_rows(k)][:2], gait_touch[k], atol=1e-12)
        assert math.isclose(pos1[foot_rows(k)][2], DESC.foot_radius, abs_tol=1e-3)
        np.testing.assert_allclose(vel1[foot_rows(k)], 0.0, atol=1e-12)
        np.testing.assert_allclose(acc1[foot_rows(k)], 0.0, atol=1e-9)
        mid = ref.evaluate(1.0 + T_DOMAIN / 2)[0][foot_rows(k)][2]
        assert math.isclose(mid, dyn.feet()[k][2] + 0.08, abs_tol=2e-3)


# -- PyBullet -------------------------------------------------------------------------------------
@pytest.fixture
def world() -> Iterator[PyBulletWorld]:
    w = PyBulletWorld(WorldConfig(starts=((0.0, 0.0),)))
    yield w
    w.close()


def stand(world: PyBulletWorld, ticks: int, com_shift: tuple[float, float] = (0.0, 0.0)) -> dict:
    ctl = WholeBodyController(DESC)
    q, v = world.state(0)
    ctl.dynamics.update(q, v)
    com0 = ctl.dynamics.com.copy()
    ref = make_reference(ctl.dynamics, com_shift=com_shift)
    fz, deltas, fallbacks = [], [], 0
    for k in range(ticks):
        diag = ctl.step(q, v, k * 1e-3, ref)
        world.apply_torques(0, diag.tau)
        world.step()
        q, v = world.state(0)
        fz.append(diag.forces[:, 2].sum())
        deltas.append(diag.delta_norm)
        fallbacks += diag.fallback
    ctl.dynamics.update(q, v)
    return {"com0": com0, "com": ctl.dynamics.com.copy(), "q": q, "fz": np.array(fz), "delta": np.array(deltas),
            "fallbacks": fallbacks, "fell": world.fall_reason(0)}  # fmt: skip


def test_standing_robot_holds_its_pose_for_one_second(world: PyBulletWorld) -> None:
    r = stand(world, 1000)
    assert r["fell"] is None and r["fallbacks"] == 0
    np.testing.assert_allclose(r["com"], r["com0"], atol=1e-3)
    np.testing.assert_allclose(r["q"][3:7], [0.0, 0.0, 0.0, 1.0], atol=1e-3)
    np.testing.assert_allclose(r["fz"], MG, rtol=0.01)
    assert r["delta"].max() < 1e-3


def test_standing_robot_tracks_a_3_cm_com_shift(world: PyBulletWorld) -> None:
    r = stand(world, 600, com_shift=(0.0, 0.03))
    assert r["fell"] is None and r["fallbacks"] == 0
    np.testing.assert_allclose(r["com"][:2] - r["com0"][:2], [0.0, 0.03], atol=2e-3)
    assert abs(r["com"][2] - r["com0"][2]) < 2e-3
    np.testing.assert_allclose(r["fz"], MG, rtol=0.01)


def test_load_estimator_recovers_an_end_effector_force() -> None:
    """A force f at the end effector, through the free-flyer forward dynamics q̈ = D⁻¹(Y τ + J_eeᵀ f − H)
    with no contacts: one finite-difference step later the estimate (no filtering) returns f."""
    dyn = AgentDynamics()
    q = dyn.description.nominal_configuration()
    v0 = np.zeros(dyn.nv)
    dyn.update(q, v0)
    rng = np.random.default_rng(3)
    tau = rng.uniform(-2.0, 2.0, dyn.description.n_actuated)
    f = np.array([3.0, -1.5, -2.45])
    generalized = np.r_[np.zeros(6), tau] + dyn.J[6:9].T @ f - dyn.h
    dt = 1e-4
    v1 = v0 + dt * (dyn.Minv @ generalized)
    estimator = EndEffectorLoadEstimator(dyn, filter_time=dt)
    estimator.update(q, v0, 0.0, tau)
    dyn.update(q, v1)
    estimate = estimator.update(q, v1, dt, tau)
    np.testing.assert_allclose(estimate, f, atol=2e-3)


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_load_estimate_pairs_each_interval_with_the_torque_that_acted_over_it(delay: int) -> None:
    """With ``actuation_delay_ticks`` = d, the torque a measured interval is paired with is the one sent
    d + 1 ticks before (zero before any was sent); a robot driven with that delay and an end-effector force
    f gets f back from the estimate (one-tick filter), whatever the delay."""
    settings = WbcSettings(load_filter_time=1e-3, actuation_delay_ticks=delay)
    ctl = WholeBodyController(DESC, settings=settings)
    dyn, dt = ctl.dynamics, 1e-3
    q, v = DESC.nominal_configuration(), np.zeros(DESC.nv)
    dyn.update(q, v)
    ref = make_reference(dyn)
    f = np.array([1.0, -2.0, -4.9])
    sent: list[np.ndarray] = []
    for k in range(8):
        acting = sent[-delay - 1] if len(sent) > delay else np.zeros(DESC.n_actuated)
        np.testing.assert_array_equal(ctl.applied_torque(), acting)
        sent.append(ctl.step(q, v, k * dt, ref).tau.copy())
        acting = sent[-delay - 1] if len(sent) > delay else np.zeros(DESC.n_actuated)
        dyn.update(q, v)  # the world: free-flyer forward dynamics (no contacts), explicit Euler
        generalized = np.r_[np.zeros(6), acting] + dyn.J[6:9].T @ f - dyn.h
        v = v + dt * (dyn.Minv @ generalized)
        q = pin.integrate(dyn.model, q, v * dt)
    assert ctl.load is not None
    np.testing.assert_allclose(ctl.load.force, f, atol=0.05)


def test_ee_relative_output_is_the_offset_from_the_com() -> None:
    """With ``ee_relative_to_com`` the EE rows' error is (p_ee − p_com) − nominal offset: zero in the nominal
    pose even where the COM lags its reference by 5 cm (the world-frame EE error would be 5 cm too)."""
    ctrl = WholeBodyController(DESC, settings=WbcSettings(ee_relative_to_com=True))
    q, v = DESC.nominal_configuration(x=0.3, y=-0.2), np.zeros(DESC.nv)
    ctrl.dynamics.update(q, v)
    ref = make_reference(ctrl.dynamics, com_shift=(0.05, 0.0))
    diag = ctrl.step(q, v, ref.t0 + ref.duration, ref)
    assert abs(diag.y[0] + 0.05) < 1e-9
    assert np.linalg.norm(diag.y[6:9]) < 1e-9
