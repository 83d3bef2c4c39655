# SPDX-License-Identifier: Apache-2.0
"""The 22-DOF agent description: URDF generation, PyBullet ↔ Pinocchio agreement, nominal stance.

Three independent kinematics are compared: PyBullet (Featherstone, COM-based base state),
Pinocchio (free flyer at the torso frame) and the numpy forward kinematics of
:mod:`coloco.models.kinematic_tree`, for random states mapped with :mod:`coloco.models.state_map`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from coloco.models.robot import RobotDescription, RobotParams, default_urdf_path, main, robot_urdf, write_urdf
from coloco.models.state_map import (
    BulletBaseState,
    bullet_to_pinocchio,
    name_permutation,
    pinocchio_to_bullet,
    quat_to_matrix,
)

#: A variant whose torso COM is off-centre in all three axes, so p = p_com − R c matters everywhere.
OFFSET_PARAMS = RobotParams(torso_com_offset=(0.04, -0.015, -0.02), gear_ratio=20.0)


@pytest.fixture(scope="module")
def sim() -> BulletClient:
    client = BulletClient(connection_mode=pybullet.DIRECT)
    yield client
    client.disconnect()


@pytest.fixture(scope="module", params=["default", "offset"])
def robot(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> tuple[RobotDescription, Path]:
    if request.param == "default":
        desc = RobotDescription()
        return desc, desc.urdf_path
    desc = RobotDescription(OFFSET_PARAMS)
    return desc, write_urdf(tmp_path_factory.mktemp("urdf") / "offset.urdf", OFFSET_PARAMS)


def _pin_model(path: Path) -> tuple[pin.Model, pin.Data]:
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    return model, model.createData()


def _bullet_joints(sim: BulletClient, body: int) -> tuple[dict[str, int], dict[str, int]]:
    """Joint index by joint name and link index by child-link name (PyBullet file order)."""
    joints, links = {}, {}
    for j in range(sim.getNumJoints(body)):
        info = sim.getJointInfo(body, j)
        joints[info[1].decode()] = j
        links[info[12].decode()] = j
    return joints, links


def _random_state(desc: RobotDescription, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    joints = rng.uniform(desc.lower_limits, desc.upper_limits)
    q = np.concatenate([rng.uniform(-1.0, 1.0, 3) + np.array([0.0, 0.0, 1.0]), quat, joints])
    v = rng.uniform(-2.0, 2.0, desc.nv)
    return q, v


# -- structure --------------------------------------------------------------------------------
def test_dimensions_and_canonical_order() -> None:
    desc = RobotDescription()
    model, _ = _pin_model(desc.urdf_path)
    assert (model.nq, model.nv) == (23, 22) == (desc.nq, desc.nv)
    assert desc.n_actuated == 16
    assert desc.joint_names[:3] == ("fl_hip_roll", "fl_hip_pitch", "fl_knee")
    assert desc.joint_names[9:12] == ("rr_hip_roll", "rr_hip_pitch", "rr_knee")
    # Pinocchio's joint order after the free flyer is the canonical order, each joint one DOF.
    assert tuple(model.names[2:]) == desc.joint_names
    assert [model.joints[k].idx_v for k in range(2, model.njoints)] == list(range(6, 22))
    assert desc.leg_joint_indices("rl") == (6, 7, 8)
    assert desc.arm_joint_indices == (12, 13, 14, 15)
    for frame in (*desc.foot_frames, desc.ee_frame, desc.torso_frame):
        assert model.existFrame(frame), frame


def test_selection_matrix_maps_torques_to_joint_rows() -> None:
    desc = RobotDescription()
    model, _ = _pin_model(desc.urdf_path)
    Y = desc.selection_matrix(list(model.names[2:]))
    np.testing.assert_array_equal(Y, np.vstack([np.zeros((6, 16)), np.eye(16)]))
    tau = np.arange(16.0)
    # A shuffled velocity order puts each torque on its own joint's row.
    shuffled = list(reversed(desc.joint_names))
    gen = desc.selection_matrix(shuffled) @ tau
    assert np.all(gen[:6] == 0.0)
    assert gen[6 + shuffled.index("fl_knee")] == tau[desc.joint_index("fl_knee")]


def test_shipped_urdf_is_the_generated_one() -> None:
    assert default_urdf_path().read_text(encoding="utf-8") == robot_urdf()
    assert main(["--check"]) == 0


def test_urdf_joints_are_limited_revolute_with_zero_damping() -> None:
    root = ET.fromstring(robot_urdf())
    kinds = [j.get("type") for j in root.iter("joint")]
    assert kinds.count("revolute") == 16 and kinds.count("fixed") == 5 and len(kinds) == 21
    for joint in root.iter("joint"):
        if joint.get("type") == "revolute":
            limit = joint.find("limit")
            assert float(limit.get("lower")) < float(limit.get("upper"))
            assert float(joint.find("dynamics").get("damping")) == 0.0


def test_torque_limits_follow_the_gear_ratio() -> None:
    desc = RobotDescription()
    np.testing.assert_allclose(desc.torque_limits[:12], 87.5)
    np.testing.assert_allclose(desc.torque_limits[12:], desc.params.arm_torque_limits)
    geared = RobotDescription(RobotParams(gear_ratio=20.0))
    np.testing.assert_allclose(geared.torque_limits[:12], 100.0)
    model = pin.buildModelFromXML(geared.urdf(), pin.JointModelFreeFlyer())
    np.testing.assert_allclose(model.effortLimit[6:], geared.torque_limits)


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"total_mass": 15.0}, "total_mass"),
        ({"knee_limits": (0.5, -0.5)}, "knee_limits"),
        ({"nominal_com_height": 0.9}, "nominal_com_height"),
        ({"thigh_length": -0.3}, "thigh_length"),
        ({"gear_ratio": float("nan")}, "gear_ratio"),
        ({"nominal_arm_positions": (0.0, 0.0, 3.0, 0.0)}, "nominal_arm_positions"),
    ],
)
def test_bad_params_are_rejected_with_the_field_named(change: dict, words: str) -> None:
    with pytest.raises(ValueError, match=words):
        RobotDescription(RobotParams(**change)).nominal_joint_positions  # noqa: B018


# -- masses -----------------------------------------------------------------------------------
def test_total_mass_is_35_kg_in_all_three_models(sim: BulletClient, robot: tuple[RobotDescription, Path]) -> None:
    desc, path = robot
    assert desc.total_mass == pytest.approx(35.0, abs=1e-12)
    assert desc.params.torso_mass == pytest.approx(15.5, abs=1e-12)
    model, _ = _pin_model(path)
    assert pin.computeTotalMass(model) == pytest.approx(35.0, abs=1e-9)
    body = sim.loadURDF(str(path), flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
    masses = [sim.getDynamicsInfo(body, k)[0] for k in range(-1, sim.getNumJoints(body))]
    sim.removeBody(body)
    assert sum(masses) == pytest.approx(35.0, abs=1e-9)


# -- nominal stance ---------------------------------------------------------------------------
def test_nominal_stance_has_com_at_half_a_metre_and_feet_on_the_ground() -> None:
    desc = RobotDescription()
    P = desc.params
    q = desc.nominal_configuration(x=1.0, y=-2.0)
    model, data = _pin_model(desc.urdf_path)
    pin.framesForwardKinematics(model, data, q)
    com = pin.centerOfMass(model, data, q)
    assert com[2] == pytest.approx(0.5, abs=1e-9)
    np.testing.assert_allclose(desc.center_of_mass(q), com, atol=1e-12)
    feet = np.array([data.oMf[model.getFrameId(f)].translation for f in desc.foot_frames])
    np.testing.assert_allclose(feet[:, 2], P.foot_radius, atol=1e-12)
    contact = np.array([desc.contact_point(f) for f in feet])
    np.testing.assert_allclose(contact[:, 2], 0.0, atol=1e-12)
    # Feet under the hip-pitch axes: (±hip_x, ±(hip_y + thigh_offset)) from the torso origin.
    lateral = P.hip_y + P.thigh_offset
    expected = np.array([[1.0 + P.hip_x, -2.0 + lateral], [1.0 + P.hip_x, -2.0 - lateral],
                         [1.0 - P.hip_x, -2.0 + lateral], [1.0 - P.hip_x, -2.0 - lateral]])  # fmt: skip
    np.testing.assert_allclose(feet[:, :2], expected, atol=1e-12)
    # The COM is over the centre of the feet (the torso COM offset is chosen for that).
    np.testing.assert_allclose(com[:2], feet[:, :2].mean(axis=0), atol=1e-3)
    # Hip pitch ≈ 45°, knee ≈ −90°, as FIELD-NOTES report for a 0.5 m COM.
    hip, knee = desc.nominal_joint_positions[1], desc.nominal_joint_positions[2]
    assert math.degrees(hip) == pytest.approx(45.0, abs=2.0)
    assert knee == pytest.approx(-2.0 * hip, abs=1e-12)
    # The end effector is on the centre line, above the torso, ready for a bar along y.
    ee = data.oMf[model.getFrameId(desc.ee_frame)].translation
    assert ee[1] == pytest.approx(-2.0, abs=1e-12)
    assert ee[2] > q[2] + P.torso_size[2] / 2 + 0.3
    np.testing.assert_allclose(desc.nominal_offsets[desc.ee_frame], ee - com, atol=1e-12)


def test_nominal_stance_is_statically_feasible_within_torque_limits() -> None:
    """Gravity torques with the weight shared equally by four feet stay well inside the limits."""
    desc = RobotDescription()
    model, data = _pin_model(desc.urdf_path)
    q = desc.nominal_configuration()
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    g = pin.computeGeneralizedGravity(model, data, q)
    force = np.array([0.0, 0.0, desc.total_mass * 9.81 / 4])
    contact = np.zeros(model.nv)
    for foot in desc.foot_frames:
        J = pin.getFrameJacobian(model, data, model.getFrameId(foot), pin.LOCAL_WORLD_ALIGNED)[:3]
        contact += J.T @ force
    residual = g - contact  # = Y τ at equilibrium
    assert np.abs(residual[:3]).max() < 1e-9  # forces balance the weight exactly
    tau = residual[6:]
    assert np.all(np.abs(tau) < 0.5 * desc.torque_limits)


# -- PyBullet ↔ Pinocchio ---------------------------------------------------------------------
def test_pybullet_and_pinocchio_agree_on_random_states(sim: BulletClient, robot: tuple[RobotDescription, Path]) -> None:
    desc, path = robot
    c = np.asarray(desc.params.torso_com_offset)
    model, data = _pin_model(path)
    body = sim.loadURDF(str(path), flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
    joint_index, link_index = _bullet_joints(sim, body)
    bullet_order = [joint_index[n] for n in desc.joint_names]
    assert np.array_equal(name_permutation(list(joint_index), desc.joint_names), bullet_order)
    rng = np.random.default_rng(7)
    masses = {link.name: link.mass for link in desc.tree.links}
    for _ in range(5):
        q, v = _random_state(desc, rng)
        base, qj, vj = pinocchio_to_bullet(q, v, c)
        sim.resetBasePositionAndOrientation(body, base.position, base.orientation)
        sim.resetBaseVelocity(body, base.linear_velocity, base.angular_velocity)
        for k, j in enumerate(bullet_order):
            sim.resetJointState(body, j, qj[k], vj[k])
        # Read back and map: the round trip through PyBullet returns the same state.
        pos, orn = sim.getBasePositionAndOrientation(body)
        lin, ang = sim.getBaseVelocity(body)
        states = sim.getJointStates(body, bullet_order)
        q_back, v_back = bullet_to_pinocchio(
            BulletBaseState(np.array(pos), np.array(orn), np.array(lin), np.array(ang)),
            [s[0] for s in states],
            [s[1] for s in states],
            c,
        )
        if np.dot(q_back[3:7], q[3:7]) < 0:
            q_back[3:7] *= -1.0
        np.testing.assert_allclose(q_back, q, atol=1e-9)
        np.testing.assert_allclose(v_back, v, atol=1e-9)

        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        fk = desc.frame_positions(q)
        com_bullet = masses[desc.torso_frame] * np.array(pos)
        vcom_bullet = masses[desc.torso_frame] * np.array(lin)
        for name, k in link_index.items():
            ls = sim.getLinkState(body, k, computeLinkVelocity=1, computeForwardKinematics=1)
            fid = model.getFrameId(name)
            oMf = data.oMf[fid]
            r_com = oMf.rotation @ desc.tree.link(name).com
            # Link COM positions agree to 1e-9. PyBullet derives the URDF link frame (index 4) from the
            # COM through a single-precision inertial offset (~1e-8 error); feet and EE have no offset.
            np.testing.assert_allclose(ls[0], oMf.translation + r_com, atol=1e-9, err_msg=name)
            exact = name in (*desc.foot_frames, desc.ee_frame)
            np.testing.assert_allclose(ls[4], oMf.translation, atol=1e-9 if exact else 1e-6, err_msg=name)
            np.testing.assert_allclose(fk[name], oMf.translation, atol=1e-12, err_msg=name)
            # Orientation of the link COM frame (parallel to the link frame here). PyBullet's link-frame
            # quaternion (index 5) is off by ~1e-8: it goes through a single-precision inertial offset.
            np.testing.assert_allclose(quat_to_matrix(ls[1]), oMf.rotation, atol=1e-9, err_msg=name)
            np.testing.assert_allclose(quat_to_matrix(ls[5]), oMf.rotation, atol=1e-6, err_msg=name)
            # PyBullet's link velocity is that of the link COM, in the world frame.
            twist = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            np.testing.assert_allclose(ls[6], twist.linear + np.cross(twist.angular, r_com), atol=1e-9, err_msg=name)
            np.testing.assert_allclose(ls[7], twist.angular, atol=1e-9, err_msg=name)
            com_bullet += masses[name] * np.array(ls[0])
            vcom_bullet += masses[name] * np.array(ls[6])
        pin.centerOfMass(model, data, q, v)
        np.testing.assert_allclose(com_bullet / desc.total_mass, data.com[0], atol=1e-9)
        np.testing.assert_allclose(vcom_bullet / desc.total_mass, data.vcom[0], atol=1e-9)
        np.testing.assert_allclose(desc.center_of_mass(q), data.com[0], atol=1e-12)
    sim.removeBody(body)


def test_state_map_round_trip_and_formula() -> None:
    rng = np.random.default_rng(3)
    c = np.array([0.05, -0.02, 0.01])
    for _ in range(20):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        q = np.concatenate([rng.normal(size=3), quat, rng.normal(size=16)])
        v = rng.normal(size=22)
        base, qj, vj = pinocchio_to_bullet(q, v, c)
        R = quat_to_matrix(quat)
        # The COM moves with the base frame: v_com = R v_local + (R ω_local) × (R c).
        np.testing.assert_allclose(base.position, q[:3] + R @ c, atol=1e-14)
        np.testing.assert_allclose(base.linear_velocity, R @ v[:3] + np.cross(R @ v[3:6], R @ c), atol=1e-14)
        q2, v2 = bullet_to_pinocchio(base, qj, vj, c)
        np.testing.assert_allclose(q2, q, atol=1e-14)
        np.testing.assert_allclose(v2, v, atol=1e-14)


def test_name_permutation_maps_by_name_and_rejects_unknown_names() -> None:
    perm = name_permutation(["a", "b", "c"], ["c", "a"])
    assert np.array_equal(np.array(["a", "b", "c"])[perm], ["c", "a"])
    with pytest.raises(KeyError, match="'d'"):
        name_permutation(["a", "b"], ["a", "d"])
