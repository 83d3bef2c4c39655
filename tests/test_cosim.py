# SPDX-License-Identifier: Apache-2.0
"""The reduced-order co-simulation: roles over the in-memory bus and as processes over Zenoh,
emulated links and the log as the record of the run (replay: tests/test_replay.py)."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import msgpack
import numpy as np
import pytest

from coloco.bus.links import ProfileLinks, load_profile
from coloco.bus.log_reader import iter_sent
from coloco.bus.memory import MemoryBus
from coloco.deploy.assemble import initial_state, network_model, team, timing
from coloco.deploy.config.scenario import CommsSpec, load_scenario
from coloco.deploy.records.log_record import record_from_log
from coloco.deploy.records.trajectory import summarize
from coloco.deploy.run.cosim import build_roles, total_ticks
from coloco.deploy.run.launch import LaunchOptions, launch
from coloco.deploy.run.reduced import run_reduced, run_reduced_bus
from coloco.deploy.run.replay import wall_clock_fields
from coloco.models.support import closest_point_on_hull, convex_hull
from coloco.simhost.lip_team import LIPTeamWorld

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "deploy/scenarios"
FIXTURES = Path(__file__).resolve().parent / "fixtures"
SHORT = FIXTURES / "short-n2.yaml"
NET = ROOT / "deploy/net"


def log_content(path: Path) -> list[tuple]:
    """Every logged message without wall-clock fields: (key, sender, seq, tick, type, body, fates)."""
    out = []
    for env, _raw, fates in iter_sent(path):
        body = {k: v for k, v in env.body.items() if k not in wall_clock_fields(env.type)}
        out.append((env.key, env.sender, env.seq, env.tick, env.type, msgpack.packb(body), sorted(fates.items())))
    return out


@pytest.mark.slow
def test_bus_loop_stays_within_millimetres_of_the_direct_loop() -> None:
    """Over the bus the plan is made 30 ms ahead from predicted states and takes effect 2 ticks
    after it is sent; the zero-latency loop plans at the domain start from the exact state."""
    scenario = load_scenario(SCENARIOS / "paper-n3.yaml")
    direct, bus = run_reduced(scenario), run_reduced_bus(scenario)
    Xd, Xb = np.array(direct.states), np.array(bus.states)
    assert Xd.shape == Xb.shape
    n = scenario.n_agents
    assert np.abs(Xd[:, : 2 * n] - Xb[:, : 2 * n]).max() < 3e-3
    assert np.abs(Xd[-1, : 2 * n] - Xb[-1, : 2 * n]).max() < 1e-4
    assert summarize(scenario, bus)["converged"]


@pytest.mark.slow
def test_launch_in_process_equals_coloco_reduced_and_the_log_holds_the_whole_run(tmp_path: Path) -> None:
    scenario = load_scenario(SHORT)
    summary, out = launch(SHORT, LaunchOptions(transport="memory", out=tmp_path / "run", plots=False))
    assert summary["converged"] and summary["log_complete"]
    from_log = record_from_log(out / "log.mcap", scenario)
    reference = run_reduced_bus(scenario)
    np.testing.assert_array_equal(np.array(from_log.states), np.array(reference.states))
    np.testing.assert_array_equal(np.array(from_log.cops), np.array(reference.cops))
    assert [e.sample for e in from_log.events] == [e.sample for e in reference.events]
    # Nothing missing: per (sender, key) the sequence numbers are 0 … n − 1 without a gap.
    seqs: dict[tuple[str, str], list[int]] = {}
    for env, _raw, _fates in iter_sent(out / "log.mcap"):
        seqs.setdefault((env.sender, env.key), []).append(env.seq)
    assert all(v == list(range(len(v))) for v in seqs.values())
    assert sum(map(len, seqs.values())) == summary["messages"]


def agent_roles_after_run(scenario) -> list:
    roles = build_roles(scenario)
    assert MemoryBus(f"t-{scenario.name}", roles).run(total_ticks(scenario) + 10).ok
    return [r for r in roles if r.name.startswith("agent/")]


@pytest.mark.slow
def test_homogeneous_agents_plan_the_first_domain_at_tick_0_as_the_leader_does() -> None:
    """Before the world's first state arrives, each agent plans domain 1 from the scenario's starts:
    no agent walks a domain without a plan (it used to miss domain 1: 4-5 uncovered samples)."""
    leader = load_scenario(SHORT)
    homogeneous = dataclasses.replace(leader, deployment="homogeneous")
    led, own = agent_roles_after_run(leader), agent_roles_after_run(homogeneous)
    for agent in own:
        events = agent.events.events
        assert (events[0].sample, events[0].tick) == (0, 0)
        assert [e.sample for e in events] == [d * leader.gait.samples_per_domain for d in range(leader.domains)]
    assert [a.summary()["uncovered_samples"] for a in own] == [0] * len(own)  # the own plan acts from tick 0
    assert max(a.summary()["uncovered_samples"] for a in led) == 1  # tick 0's command, before the leader's plan arrives


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper-n2", "paper-n3"])
def test_paper_scenarios_converge_with_20_ms_and_5_percent_loss(name: str) -> None:
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    s = summarize(scenario, run_reduced_bus(scenario, ProfileLinks(load_profile(NET / "lossy.yaml"))))
    assert s["converged"], s["final_error_m"]


@pytest.mark.slow
def test_plain_scheme_diverges_at_20_ms_and_latency_compensation_fixes_it() -> None:
    base = load_scenario(SCENARIOS / "paper-n2.yaml")
    links = ProfileLinks(load_profile(NET / "lossy.yaml"))
    plain = dataclasses.replace(base, comms=CommsSpec(predict_stale=False, plan_lead_ms=0))
    assert not summarize(plain, run_reduced_bus(plain, links))["converged"]
    assert summarize(base, run_reduced_bus(base, links))["converged"]


@pytest.mark.slow
def test_malformed_payloads_are_counted_and_change_nothing() -> None:
    scenario = load_scenario(SHORT)
    clean_roles = build_roles(scenario)
    MemoryBus("fuzz", clean_roles).run(total_ticks(scenario) + 10)
    roles = build_roles(scenario)
    bus = MemoryBus("fuzz", roles)
    good = msgpack.packb({"p": 1, "run": "fuzz", "key": "com/agent/1", "src": "agent/1", "seq": 0, "tick": 0,
                          "wall": 0, "type": "coloco/ComState", "ver": 1, "body": {"agent": 1}})  # fmt: skip
    garbage = [b"\x00\xff", b"", msgpack.packb([1, 2, 3]), good, msgpack.packb({"p": 9})]
    for t, raw in enumerate(garbage * 20):
        bus.inject("com/agent/1", raw, tick=5 + t)
        bus.inject("cmd/agent/2", raw, tick=7 + t)
    result = bus.run(total_ticks(scenario) + 10)
    assert result.ok
    assert result.rejection_total() >= 200
    np.testing.assert_array_equal(np.array(roles[0].record.states), np.array(clean_roles[0].record.states))


@pytest.fixture()
def copy_of_short(tmp_path: Path) -> Path:
    dst = tmp_path / "short-n2.yaml"
    shutil.copy(SHORT, dst)
    return dst


@pytest.mark.slow
def test_processes_give_the_memory_bus_messages_byte_for_byte_and_repeat_exactly(tmp_path: Path, copy_of_short) -> None:
    opts = {"net": NET / "lossy.yaml", "seed": 5, "plots": False}
    memory, m_out = launch(copy_of_short, LaunchOptions(transport="memory", out=tmp_path / "m", **opts))
    first, p1 = launch(copy_of_short, LaunchOptions(transport="processes", out=tmp_path / "p1", **opts))
    second, p2 = launch(copy_of_short, LaunchOptions(transport="processes", out=tmp_path / "p2", **opts))
    assert first["ok"] and second["ok"], (first.get("failure"), second.get("failure"))
    reference = log_content(m_out / "log.mcap")
    assert len(reference) > 1000
    assert log_content(p1 / "log.mcap") == reference
    assert log_content(p2 / "log.mcap") == reference
    assert first["final_error_m"] == memory["final_error_m"] == second["final_error_m"]


def test_the_world_moves_a_command_outside_the_support_onto_it_and_counts_every_tick() -> None:
    """A held COP outside the support polygon is applied at its nearest point, tick after tick (the projection is
    reused while the command and the domain repeat), and counted once per tick until a feasible one replaces it."""
    scenario = load_scenario(ROOT / "deploy/scenarios/paper-n2.yaml")
    tm = timing(scenario)
    world = LIPTeamWorld(network_model(scenario), initial_state(scenario), team(scenario), tm.ticks_per_sample, tm.dt)
    far = world.x[:2] + np.array([0.5, 0.0])  # 0.5 m ahead of agent 1's COM: far outside its feet
    world.apply(0, far)
    V, active = team(scenario).agents[0].support(0)
    nearest = closest_point_on_hull(far, convex_hull(V[active]))
    for k in range(1, 4):
        world.step()
        np.testing.assert_allclose(world.applied[:2], nearest, atol=1e-12)
        assert world.clipped_ticks == k
    assert world.max_commanded_violation == pytest.approx(float(np.linalg.norm(far - nearest)), abs=1e-12)
    world.apply(0, nearest)  # a feasible command: applied as it is, no longer counted
    world.step()
    np.testing.assert_allclose(world.applied[:2], nearest, atol=1e-12)
    assert world.clipped_ticks == 3
