# SPDX-License-Identifier: Apache-2.0
"""The PyBullet world: standing, bars, payloads, terrain, torque limits, falls, snapshots.

The robots are held by a plain joint PD about the nominal stance (test scaffolding only; the
real controller lives in agents/). Forces are compared with momentum balance over a window,
``mean(F) = m g + m Δv / T``, so slow sway of the PD-held robots does not bias them.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet
import pytest
from PIL import Image

from coloco.models.robot import RobotDescription
from coloco.simhost.bars import MASSLESS_BAR_MASS
from coloco.simhost.pybullet_world import Contacts, PyBulletWorld
from coloco.simhost.render import save_png, snapshot, write_gif
from coloco.simhost.terrain import StepProfile
from coloco.simhost.world_config import TerrainConfig, WorldConfig

G = 9.81
DESC = RobotDescription()
Q0 = DESC.nominal_joint_positions
# Joint PD gains; the arm's small inertias need small gains at a 1 ms explicit step.
KP = np.array([400.0] * 12 + [100.0, 100.0, 50.0, 20.0])
KD = np.array([15.0] * 12 + [2.0, 2.0, 1.0, 0.3])


def hold(world: PyBulletWorld, steps: int, each: object = None) -> None:
    """Step ``world`` with every robot under joint PD about the nominal stance."""
    for _ in range(steps):
        for i in range(world.n_robots):
            q, v = world.state(i)
            world.apply_torques(i, KP * (Q0 - q[7:]) - KD * v[6:])
        world.step()
        if callable(each):
            each(world)


@pytest.fixture
def make_world() -> Iterator:
    worlds: list[PyBulletWorld] = []

    def make(**kwargs: object) -> PyBulletWorld:
        worlds.append(PyBulletWorld(WorldConfig(**kwargs)))
        return worlds[-1]

    yield make
    for world in worlds:
        world.close()


def world_mass(world: PyBulletWorld, i: int) -> float:
    body = world.robots[i].body
    return sum(world.client.getDynamicsInfo(body, k)[0] for k in range(-1, world.client.getNumJoints(body)))


# -- standing ---------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_robot_dropped_in_the_nominal_stance_stands_for_one_second(make_world) -> None:
    world = make_world()
    q, v = world.state(0)
    np.testing.assert_allclose(q, DESC.nominal_configuration(), atol=1e-12)
    assert np.all(v == 0.0) and world.time == 0.0
    heights = []
    hold(world, 1000, lambda w: heights.append(w.state(0)[0][2]))
    assert world.time == pytest.approx(1.0)
    assert world.fall_reason(0) is None
    contacts = world.contacts(0)
    assert contacts.feet == (True, True, True, True) and contacts.other_links == ()
    assert min(heights) > DESC.nominal_torso_height - 0.03
    assert world.saturation_counts(0).sum() == 0
    com = world.com(0)
    assert com[2] == pytest.approx(0.5, abs=0.03)


@pytest.mark.slow
def test_the_world_is_deterministic(make_world) -> None:
    pair = {"starts": ((0.0, 0.0), (0.0, 1.0)), "bar_mass": 0.5}
    a, b = make_world(**pair), make_world(**pair)
    hold(a, 200)
    hold(b, 200)
    for i in range(2):
        for x, y in zip(a.state(i), b.state(i), strict=True):
            assert np.array_equal(x, y)
    a.reset()
    assert a.time == 0.0
    np.testing.assert_array_equal(a.state(1)[0], DESC.nominal_configuration(y=1.0))


def test_set_state_and_state_round_trip(make_world) -> None:
    world = make_world()
    rng = np.random.default_rng(5)
    q = DESC.nominal_configuration(x=0.3, y=-0.2)
    q[2] += 0.4
    q[3:7] = rng.normal(size=4)
    q[3:7] /= np.linalg.norm(q[3:7])
    q[7:] = rng.uniform(DESC.lower_limits, DESC.upper_limits)
    v = rng.normal(size=DESC.nv)
    world.set_state(0, q, v)
    q2, v2 = world.state(0)
    if np.dot(q2[3:7], q[3:7]) < 0.0:  # q and −q are the same rotation
        q2[3:7] *= -1.0
    np.testing.assert_allclose(q2, q, atol=1e-9)
    np.testing.assert_allclose(v2, v, atol=1e-9)
    frames = DESC.frame_positions(q)
    for name in (*DESC.foot_frames, DESC.ee_frame, DESC.torso_frame):
        np.testing.assert_allclose(world.frame_position(0, name), frames[name], atol=1e-9)
    np.testing.assert_allclose(world.com(0), DESC.center_of_mass(q), atol=1e-9)


# -- masses, bars, payloads -------------------------------------------------------------------
@pytest.mark.slow
def test_masses_of_agents_payloads_and_bars(make_world) -> None:
    world = make_world(starts=((0.0, 0.0), (0.0, 1.0), (0.0, 2.0)), payloads=(0.0, 12.0, 0.0), bar_mass=0.0)
    assert [world_mass(world, i) for i in range(3)] == pytest.approx([35.0, 47.0, 35.0], abs=1e-9)
    assert [bar.mass for bar in world.bars] == [MASSLESS_BAR_MASS] * 2
    assert [world.client.getDynamicsInfo(bar.body, -1)[0] for bar in world.bars] == pytest.approx([1e-3] * 2)
    # The middle agent holds two bars at one end effector.
    hold(world, 300)
    assert world.bar_end_errors().shape == (2, 2) and world.bar_end_errors().max() < 1e-3
    heavy = make_world(starts=((0.0, 0.0), (0.0, 1.0)), bar_mass=0.5)
    assert heavy.client.getDynamicsInfo(heavy.bars[0].body, -1)[0] == pytest.approx(0.5)
    assert heavy.bars[0].length == pytest.approx(1.0, abs=1e-9)  # end effectors 1 m apart along y
    # The payload sits on the torso: the COM with it is higher and the controller-facing COM is not.
    q, _ = world.state(1)
    assert world.com(1, with_payload=True)[2] > world.com(1)[2] + 0.02
    np.testing.assert_allclose(world.com(1), DESC.center_of_mass(q), atol=1e-9)


@pytest.mark.slow
def test_a_bar_holds_to_a_millimetre_and_loads_each_end_with_half_its_weight(make_world) -> None:
    bar_mass = 0.5
    world = make_world(starts=((0.0, 0.0), (0.0, 1.0)), bar_mass=bar_mass)
    errors, forces = [], []

    def record(w: PyBulletWorld) -> None:
        errors.append(w.bar_end_errors().max())
        if w.tick > 1000:
            forces.append(w.bar_forces()[0])

    hold(world, 1500, record)
    assert max(errors) < 1e-3
    mean = np.mean(forces, axis=0)  # (2 ends, 3)
    np.testing.assert_allclose(mean[:, 2], -0.5 * bar_mass * G, rtol=0.02)
    # Both ends together carry the bar's weight (lateral components are the bar's tiny m·a).
    assert abs(mean[:, 2].sum() + bar_mass * G) < 0.01 * bar_mass * G
    assert np.abs(mean[:, :2]).max() < 0.05 * bar_mass * G
    assert world.client.getContactPoints(bodyA=world.bars[0].body) == ()
    assert all(world.fall_reason(i) is None for i in range(2))


def _ground_force_balance(world: PyBulletWorld, steps: int, push: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
    """Mean ground force on robot 0 over the second half of ``steps`` (world, N), and what momentum
    balance predicts for it from the COM motion: ``M Δv / T + M g e_z − push`` (M with payload)."""
    forces, coms = [], []

    def record(w: PyBulletWorld) -> None:
        forces.append(w.contacts(0).total_force)
        coms.append(w.com(0, with_payload=True))
        if push is not None:
            w.apply_external_force(0, push)

    hold(world, steps, record)
    a, b, dt = steps // 2, steps - 1, world.config.time_step
    velocity = [(coms[k] - coms[k - 1]) / dt for k in (a, b)]
    mass = world_mass(world, 0)
    predicted = mass * (velocity[1] - velocity[0]) / ((b - a) * dt) + [0.0, 0.0, mass * G]
    if push is not None:
        predicted -= push
    return np.mean(forces[a + 1 : b + 1], axis=0), predicted


@pytest.mark.slow
def test_a_payload_adds_its_weight_to_the_ground_force(make_world) -> None:
    plain, plain_predicted = _ground_force_balance(make_world(), 2000)
    loaded, loaded_predicted = _ground_force_balance(make_world(payloads=(10.0,)), 2000)
    np.testing.assert_allclose(plain, plain_predicted, atol=1e-3)
    np.testing.assert_allclose(loaded, loaded_predicted, atol=1e-3)
    assert plain[2] == pytest.approx(35.0 * G, rel=0.01)
    assert loaded[2] - plain[2] == pytest.approx(10.0 * G, abs=1.5)


@pytest.mark.slow
def test_friction_opposes_a_steady_push(make_world) -> None:
    """Contact force signs: a 20 N push along +x is balanced by friction at the feet."""
    push = np.array([20.0, 0.0, 0.0])
    mean, predicted = _ground_force_balance(make_world(), 1500, push)
    np.testing.assert_allclose(mean, predicted, atol=1e-3)
    assert mean[0] == pytest.approx(-20.0, abs=3.0)


# -- torque limits ----------------------------------------------------------------------------
def test_torques_are_clipped_to_the_limits_and_counted(make_world) -> None:
    over, exact = make_world(), make_world()
    knee, wrist = DESC.joint_index("fl_knee"), DESC.joint_index("wrist_pitch")
    tau = np.zeros(16)
    tau[knee], tau[wrist] = 1000.0, -50.0
    clipped = over.apply_torques(0, tau)
    expected = np.zeros(16)
    expected[knee], expected[wrist] = 87.5, -DESC.params.arm_torque_limits[3]
    np.testing.assert_array_equal(clipped, expected)
    exact.apply_torques(0, expected)
    for _ in range(3):  # the command is held, and re-sent, every step
        over.step()
        exact.step()
    for x, y in zip(over.state(0), exact.state(0), strict=True):
        assert np.array_equal(x, y)
    counts = over.saturation_counts(0)
    assert counts[knee] == 3 and counts[wrist] == 3 and counts.sum() == 6
    assert exact.saturation_counts(0).sum() == 0
    # The knee really moved: the torque reached PyBullet.
    assert abs(over.state(0)[1][6 + knee]) > 0.1
    with pytest.raises(ValueError, match="16 finite"):
        over.apply_torques(0, np.zeros(15))
    with pytest.raises(ValueError, match="16 finite"):
        over.apply_torques(0, np.full(16, np.nan))
    with pytest.raises(IndexError, match="no robot 3"):
        over.apply_torques(3, np.zeros(16))


# -- falls ------------------------------------------------------------------------------------
@pytest.mark.slow
def test_fall_detection_flags_a_robot_knocked_over(make_world) -> None:
    world = make_world(starts=((0.0, 0.0), (0.0, 2.0)), bars=False)
    hold(world, 200)
    assert not world.fallen(0) and not world.fallen(1)

    def shove(w: PyBulletWorld) -> None:
        if w.tick < 350:
            w.apply_external_force(0, [0.0, 600.0, 0.0])

    hold(world, 1500, shove)
    assert world.fallen(0), "a 90 N·s sideways shove must knock the robot over"
    assert not world.fallen(1)
    reason = world.fall_reason(0)
    assert "tilted" in reason or "touching the ground" in reason or "above ground" in reason


def test_an_upside_down_robot_is_fallen(make_world) -> None:
    world = make_world()
    q = DESC.nominal_configuration()
    q[2] = 0.8
    q[3:7] = [1.0, 0.0, 0.0, 0.0]  # 180° about x
    world.set_state(0, q, np.zeros(DESC.nv))
    assert "tilted" in world.fall_reason(0)
    q[2] = 0.1
    q[3:7] = [0.0, 0.0, 0.0, 1.0]
    world.set_state(0, q, np.zeros(DESC.nv))
    assert "above ground" in world.fall_reason(0)


def test_a_shank_grazing_the_ground_counts_only_if_it_stays(make_world, monkeypatch) -> None:
    world = make_world(fall_shank_contact_s=0.5)
    ground: list[tuple[str, ...]] = [()]

    def fake_contacts(i: int) -> Contacts:
        return Contacts((True,) * 4, np.zeros((4, 3)), ground[0], ground[0])

    monkeypatch.setattr(world, "contacts", fake_contacts)

    def at(t: float, links: tuple[str, ...]) -> str | None:
        world.tick = round(t / world.config.time_step)
        ground[0] = links
        return world.fall_reason(0)

    assert at(0.0, ("fl_shank",)) is None
    assert at(0.49, ("fl_shank",)) is None
    assert at(0.6, ()) is None  # the contact ended: the clock restarts
    assert at(0.7, ("fl_shank",)) is None
    assert at(1.19, ("fl_shank", "rr_shank")) is None
    assert "fl_shank on the ground for" in at(1.2, ("fl_shank", "rr_shank"))
    assert "fl_thigh touching the ground" in at(1.21, ("fl_thigh",))  # above the knee: at once
    assert "torso touching the ground" in at(1.22, ("torso",))


# -- terrain ----------------------------------------------------------------------------------
def test_step_terrain_is_reproducible_by_seed_and_has_the_requested_heights(make_world) -> None:
    config = TerrainConfig(kind="steps", cell_length=0.2, seed=11, start_x=0.6, length=6.0)
    a, b = StepProfile.from_config(config), StepProfile.from_config(config)
    other = StepProfile.from_config(TerrainConfig(kind="steps", cell_length=0.2, seed=12, start_x=0.6, length=6.0))
    assert np.array_equal(a.heights, b.heights) and not np.array_equal(a.heights, other.heights)
    assert len(a.heights) == 30 and set(a.heights) == {-0.02, -0.01, 0.01, 0.02}
    np.testing.assert_allclose(np.diff(a.edges), 0.2)
    world = make_world(terrain=config)
    centres = 0.5 * (a.edges[:-1] + a.edges[1:])
    for y in (-1.0, 0.0, 1.5):
        rays = world.client.rayTestBatch([[x, y, 1.0] for x in centres], [[x, y, -0.5] for x in centres])
        hit_z = np.array([r[3][2] for r in rays])
        assert all(r[0] in world.terrain for r in rays)
        np.testing.assert_allclose(hit_z, a.heights, atol=1e-6)
    assert world.ground_height(0.0) == 0.0 and world.ground_height(100.0) == 0.0
    np.testing.assert_allclose(a.height_at(centres), a.heights)
    # A robot starting on flat ground before the steps stands on it.
    hold(world, 300)
    assert world.contacts(0).feet == (True, True, True, True) and world.fall_reason(0) is None


def test_a_robot_starting_on_steps_rests_on_the_highest_ground_under_its_feet(make_world) -> None:
    world = make_world(terrain=TerrainConfig(kind="steps", cell_length=0.1, seed=3, start_x=-1.0, length=2.0))
    q, _ = world.state(0)
    frames = DESC.frame_positions(q)
    gaps = [frames[f][2] - DESC.foot_radius - world.ground_height(frames[f][0]) for f in DESC.foot_frames]
    assert min(gaps) == pytest.approx(0.0, abs=1e-12) and max(gaps) <= 0.04 + 1e-12


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"starts": ()}, "starts"),
        ({"starts": ((0.0, float("nan")),)}, r"starts\[0\]"),
        ({"payloads": (1.0, 2.0)}, "payloads"),
        ({"payloads": (-1.0,)}, "payloads"),
        ({"bar_mass": -0.5}, "bar_mass"),
        ({"foot_friction": 0.0}, "foot_friction"),
        ({"terrain": {"kind": "hills"}}, "kind"),
        ({"terrain": {"kind": "steps", "heights": ()}}, "heights"),
    ],
)
def test_bad_configs_are_rejected_with_the_field_named(kwargs: dict, words: str) -> None:
    with pytest.raises(ValueError, match=words):
        if "terrain" in kwargs:
            WorldConfig(terrain=TerrainConfig(**kwargs["terrain"]))
        else:
            WorldConfig(**kwargs)


# -- pictures ---------------------------------------------------------------------------------
def test_snapshots_are_pngs_of_the_scene_and_frames_make_a_gif(make_world, tmp_path: Path) -> None:
    world = make_world(starts=((0.0, 0.0), (0.0, 1.0)), payloads=(5.0, 0.0))
    frames = []
    for _ in range(3):
        frames.append(snapshot(world, width=160, height=120))
        hold(world, 20)
    assert frames[0].shape == (120, 160, 3) and frames[0].dtype == np.uint8
    png = save_png(tmp_path / "snap.png", frames[0])
    image = np.asarray(Image.open(png).convert("RGB"))
    np.testing.assert_array_equal(image, frames[0])
    # Not blank: the commonest colour (sky or ground) covers well under all pixels.
    _, counts = np.unique(image.reshape(-1, 3), axis=0, return_counts=True)
    assert counts.max() < 0.8 * image.shape[0] * image.shape[1]
    assert image.std() > 10.0
    gif = write_gif(tmp_path / "anim.gif", frames, fps=10)
    assert gif.read_bytes()[:6] == b"GIF89a"
    assert Image.open(gif).n_frames == 3
    with pytest.raises(ValueError):
        write_gif(tmp_path / "empty.gif", [])


def test_pybullet_runs_headless() -> None:
    """The world connects in DIRECT mode: no display needed (the snapshots use TinyRenderer)."""
    with PyBulletWorld() as world:
        assert world.client.getConnectionInfo()["connectionMethod"] == pybullet.DIRECT
