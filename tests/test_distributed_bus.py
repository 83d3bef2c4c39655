# SPDX-License-Identifier: Apache-2.0
"""Team graphs in scenarios and the distributed deployments over the bus: the one-step-delay protocol
(``distributed``) and node–edge ADMM (``admm``), every plan crossing the emulated agent ↔ agent links."""

from __future__ import annotations

import dataclasses
from collections import Counter
from pathlib import Path

import pytest
import yaml
from log_checks import topic_violations
from test_cosim import log_content

from coloco.bus.log_reader import iter_sent
from coloco.bus.protocol import subscriptions
from coloco.deploy import assemble
from coloco.deploy.assemble import build_roles, neighbours, role_names
from coloco.deploy.config.scenario import load_scenario, parse_scenario
from coloco.deploy.records.trajectory import summarize
from coloco.deploy.run.launch import LaunchOptions, launch
from coloco.deploy.run.reduced import run_reduced_bus
from coloco.deploy.run.replay import replay
from coloco.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "deploy/scenarios"
SHIPPED = ["paper-n2", "paper-n3", "coupled-phase-n2", "coupled-steps-n3", "coupled-n4", "chain-n16"]
GRAPHS = ["triangle-n3", "star-n5", "ring-n6"]


def scenario(name: str, **changes):
    s = load_scenario(SCENARIOS / f"{name}.yaml")
    return dataclasses.replace(s, **changes)


def short(tmp_path: Path, name: str, deployment: str, domains: int = 3) -> Path:
    data = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    data.update(domains=domains, deployment=deployment)
    path = tmp_path / f"{name}-{deployment}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


# -- graphs in scenarios --------------------------------------------------------------------------
def test_the_graph_scenarios_give_their_edges_and_the_default_is_the_path() -> None:
    assert load_scenario(SCENARIOS / "triangle-n3.yaml").edges() == ((0, 1), (1, 2), (2, 0))
    assert load_scenario(SCENARIOS / "star-n5.yaml").edges() == ((0, 1), (0, 2), (0, 3), (0, 4))
    assert assemble.network_model(load_scenario(SCENARIOS / "ring-n6.yaml")).n_edges == 6
    assert load_scenario(SCENARIOS / "paper-n3.yaml").edges() == ((0, 1), (1, 2))
    assert neighbours(load_scenario(SCENARIOS / "star-n5.yaml"), 1) == (2, 3, 4, 5)
    assert neighbours(load_scenario(SCENARIOS / "star-n5.yaml"), 3) == (1,)


TRIANGLE = {"name": "t", "agents": [{"start": [0, 0]}, {"start": [0, 1]}, {"start": [0.8, 0.5]}],
            "step": [0.04, 0], "domains": 4}  # fmt: skip


@pytest.mark.parametrize(("graph", "agents", "reason"), [
    ([[1, 2], [2, 3], [3, 1]], [[0, 0], [0, 1], [0, 2]], "dependent"),  # collinear triangle
    ([[1, 2]], None, "disconnected"),
    ([[1, 4], [2, 3]], None, "names agent 4"),
    ([[1, 2], [2, 2]], None, "to itself"),
    ([[1, 2], [2, 1], [2, 3]], None, "repeats"),
    ([[1, 2], [2, 3], [1, 3]], [[0, 0], [0, 1], [0, 0]], "same point"),
])  # fmt: skip
def test_bad_graphs_are_one_line_config_errors_naming_the_graph(graph, agents, reason: str) -> None:
    data = {**TRIANGLE, "graph": graph}
    if agents is not None:
        data["agents"] = [{"start": a} for a in agents]
    with pytest.raises(ConfigError) as err:
        parse_scenario(data, "bad.yaml")
    assert err.value.field == "graph" and reason in err.value.reason and "\n" not in str(err.value)


def test_full_order_accepts_distributed_and_admm_and_keeps_the_refusals_that_hold() -> None:
    cycle = {**TRIANGLE, "graph": [[1, 2], [2, 3], [3, 1]], "world": "pybullet"}
    s = parse_scenario({**cycle, "deployment": "distributed"}, "ok.yaml")
    assert role_names(s) == ["simhost", "agent/1", "agent/2", "agent/3"]  # no supervisor
    assert s.plan_lead_ms() == 1
    assert subscriptions("agent/3", "pybullet", "distributed", neighbours(s, 3)) == [
        "state/agent/3", "nplan/agent/1", "nplan/agent/2"]  # fmt: skip
    assert subscriptions("simhost", "pybullet", "distributed") == ["cmd/agent/*"]
    admm = parse_scenario({**cycle, "deployment": "admm"}, "ok.yaml")  # the full-order ADMM agent (session 12)
    assert role_names(admm) == ["simhost", "agent/1", "agent/2", "agent/3"] and admm.plan_lead_ms() == 30
    assert admm.admm().event_samples == 1  # every sample in both worlds (docs/SUPERVISOR.md, "Full order")
    assert parse_scenario({**TRIANGLE, "deployment": "admm"}, "ok.yaml").admm().event_samples == 1
    assert subscriptions("agent/3", "pybullet", "admm", neighbours(admm, 3)) == [
        "state/agent/3", "atarget/agent/1", "atarget/agent/2", "aiterate/agent/1", "aiterate/agent/2"]  # fmt: skip
    for d in ("distributed", "admm"):
        with pytest.raises(ConfigError, match="controller must be supervisory"):
            parse_scenario({**cycle, "deployment": d, "controller": "individual"}, "bad.yaml")
        with pytest.raises(ConfigError, match="no link hold"):
            parse_scenario({**cycle, "deployment": d, "mpc": {"link_hold": 5.0}}, "bad.yaml")
    with pytest.raises(ConfigError, match="ADMM event period"):
        parse_scenario({**cycle, "deployment": "admm", "comms": {"plan_lead_ms": 80},
                        "mpc": {"admm_event_samples": 1}}, "bad.yaml")  # fmt: skip
    with pytest.raises(ConfigError, match="admm_iterations"):
        parse_scenario({**TRIANGLE, "deployment": "admm", "mpc": {"admm_iterations": 0}}, "bad.yaml")
    with pytest.raises(ConfigError, match="at most the samples per domain"):
        parse_scenario({**TRIANGLE, "deployment": "distributed", "mpc": {"distributed_event_samples": 5}}, "bad.yaml")
    with pytest.raises(ConfigError, match="distributed event period"):
        parse_scenario({**TRIANGLE, "deployment": "distributed", "comms": {"plan_lead_ms": 80}}, "bad.yaml")
    with pytest.raises(ConfigError, match="ADMM event period"):  # an ADMM event every sample (80 ms) by default
        parse_scenario({**TRIANGLE, "deployment": "admm", "comms": {"plan_lead_ms": 80}}, "bad.yaml")
    once = parse_scenario({**TRIANGLE, "deployment": "admm", "mpc": {"admm_event_samples": 4},
                           "comms": {"plan_lead_ms": 250}}, "ok.yaml")  # fmt: skip
    assert once.admm().event_samples == 4
    with pytest.raises(ConfigError, match="admm_event_samples"):
        parse_scenario({**TRIANGLE, "deployment": "admm", "mpc": {"admm_event_samples": 0}}, "bad.yaml")
    assert parse_scenario({**TRIANGLE, "deployment": "admm"}, "ok.yaml").admm().dual_carry == 1.0  # reduced
    full = parse_scenario({**TRIANGLE, "deployment": "admm", "world": "pybullet"}, "ok.yaml")
    assert full.admm().dual_carry == 0.0  # full order: reset at every event
    carried = parse_scenario({**TRIANGLE, "deployment": "admm", "world": "pybullet", "mpc": {"admm_dual_carry": 1}},
                             "ok.yaml")  # fmt: skip
    assert carried.admm().dual_carry == 1.0
    reset = parse_scenario({**TRIANGLE, "deployment": "admm", "mpc": {"admm_dual_carry": 0}}, "ok.yaml")
    assert reset.admm().dual_carry == 0.0
    for bad in (-0.1, 1.5):
        with pytest.raises(ConfigError, match=r"mpc\.admm_dual_carry: must be in \[0, 1\]"):
            parse_scenario({**TRIANGLE, "deployment": "admm", "mpc": {"admm_dual_carry": bad}}, "bad.yaml")


# -- the topic table --------------------------------------------------------------------------------
def test_agents_subscribe_to_their_graph_neighbours_plans_only() -> None:
    assert subscriptions("agent/1", "lip", "distributed", (2, 3)) == ["state/agent/1", "nplan/agent/2",
                                                                     "nplan/agent/3"]  # fmt: skip
    assert subscriptions("agent/2", "lip", "admm", (1,)) == ["state/agent/2", "atarget/agent/1", "aiterate/agent/1"]
    assert subscriptions("simhost", "lip", "admm") == ["cmd/agent/*"]
    s = scenario("star-n5", deployment="distributed")
    assert role_names(s) == ["simhost"] + [f"agent/{i}" for i in range(1, 6)]
    assert list(build_roles(s)[2].subscriptions()) == ["state/agent/2", "nplan/agent/1"]


@pytest.mark.parametrize("deployment", ["distributed", "admm"])
def test_a_distributed_run_logs_only_what_the_table_says_on_neighbour_links(tmp_path: Path, deployment: str) -> None:
    path = short(tmp_path, "star-n5", deployment)
    summary, out = launch(path, LaunchOptions(transport="memory", out=tmp_path / "run", plots=False))
    assert summary["ok"], summary.get("failure")
    s = load_scenario(path)
    roles = role_names(s)
    nb = {r: neighbours(s, i) for i, r in enumerate(roles)}
    assert topic_violations(out / "log.mcap", "lip", deployment, roles, nb) == []
    links = Counter((env.sender, rcv) for env, _raw, fates in iter_sent(out / "log.mcap")
                    if env.key.startswith(("nplan", "atarget", "aiterate")) for rcv in fates)  # fmt: skip
    hub_links = {("agent/1", f"agent/{j}") for j in range(2, 6)} | {(f"agent/{j}", "agent/1") for j in range(2, 6)}
    assert set(links) == hub_links  # spokes never talk to each other
    if deployment == "distributed":  # one prediction per sample (3 domains of 4), to each of the hub's 4 spokes
        assert all(links[("agent/1", f"agent/{j}")] == 12 for j in range(2, 6)), links


def lossy_neighbours(tmp_path: Path, base_ms: float = 2.0, jitter_ms: float = 1.0, loss: float = 0.05) -> Path:
    """A profile of delayed, jittered, lossy agent ↔ agent links (the onboard links stay ideal)."""
    path = tmp_path / "neighbours.yaml"
    rule = {"from": "agent/*", "to": "agent/*", "delay": {"base_ms": base_ms, "jitter_ms": jitter_ms,
                                                          "distribution": "normal"}, "loss": {"bernoulli": loss}}
    path.write_text(yaml.safe_dump({"name": "neighbours", "seed": 1, "links": [rule]}))
    return path


# -- over the bus: the same results as processes, in one process and on the memory bus ----------------
@pytest.mark.slow
@pytest.mark.parametrize("deployment", ["distributed", "admm"])
def test_processes_give_the_memory_bus_messages_byte_for_byte(tmp_path: Path, deployment: str) -> None:
    path = short(tmp_path, "triangle-n3", deployment)
    opts = {"net": lossy_neighbours(tmp_path), "seed": 3, "plots": False}
    memory, m_out = launch(path, LaunchOptions(transport="memory", out=tmp_path / "m", **opts))
    procs, p_out = launch(path, LaunchOptions(transport="processes", out=tmp_path / "p", **opts))
    assert memory["ok"] and procs["ok"], procs.get("failure")
    reference = log_content(m_out / "log.mcap")
    assert len(reference) > 1000
    assert log_content(p_out / "log.mcap") == reference
    for component in role_names(load_scenario(path)):
        r = replay(m_out / "log.mcap", component)
        assert r.ok and r.outputs_compared > 0, (component, r.verdict)


@pytest.mark.slow
def test_admm_reports_residuals_per_event_and_latency_eats_its_iterations(tmp_path: Path) -> None:
    from coloco.bus.messages import decode_message

    path = short(tmp_path, "paper-n2", "admm", domains=4)
    profile = lossy_neighbours(tmp_path, base_ms=5.0, jitter_ms=0.0, loss=0.0)
    done = {}
    for label, net in (("ideal", None), ("5 ms", profile)):
        _, out = launch(path, LaunchOptions(transport="memory", out=tmp_path / label, plots=False, net=net))
        events = [decode_message(env) for env, _r, _f in iter_sent(out / "log.mcap") if env.key == "admm/agent/1"]
        assert len(events) == 4 * 4  # an event every sample (ADMMSettings.event_samples), 4 samples per domain
        done[label] = [e.iterations for e in events]
        if label == "ideal":
            assert all(e.status == "solved" and e.iterations == 10 for e in events)
            last = events[-1]
            assert len(last.primal_m) == 10 and last.primal_m[-1] < last.primal_m[0]
    assert max(done["5 ms"][1:]) < 10  # 30 ms lead, two 5 ms hops per iteration: at most 3 iterations



@pytest.mark.slow
def test_admm_sends_an_overdue_target_again_and_lossless_links_never_do(tmp_path: Path) -> None:
    """A lost target or iterate no longer stalls the event at its iteration: the host sends the target again
    once its iterate is overdue, the node answers a repeated target again. Over jittered lossless links nothing is
    sent twice (the log is the one without re-sending); with ``mpc.admm_resend: false`` a loss stalls as before."""
    from coloco.bus.messages import decode_message

    def run(label: str, net: Path, resend: bool = True) -> tuple[dict, list[int], list]:
        path = short(tmp_path, "paper-n2", "admm", domains=4)
        if not resend:
            data = yaml.safe_load(path.read_text())
            data.setdefault("mpc", {})["admm_resend"] = False
            path.write_text(yaml.safe_dump(data))
        summary, out = launch(path, LaunchOptions(transport="memory", out=tmp_path / label, plots=False, net=net))
        events = [decode_message(env) for env, _r, _f in iter_sent(out / "log.mcap") if env.key == "admm/agent/1"]
        return summary, [e.iterations for e in events], log_content(out / "log.mcap")

    def resent(summary: dict) -> list[int]:
        return [summary["roles"][a][k] for a in ("agent/1", "agent/2") for k in ("resent_admm_targets",
                                                                                 "resent_admm_iterates")]  # fmt: skip

    (tmp_path / "j").mkdir()
    (tmp_path / "l").mkdir()
    jitter = lossy_neighbours(tmp_path / "j", base_ms=3.0, jitter_ms=1.0, loss=0.0)
    on, _, log_on = run("jitter", jitter)
    off, _, log_off = run("jitter-off", jitter, resend=False)
    assert resent(on) == [0, 0, 0, 0] and log_on == log_off
    lossy = lossy_neighbours(tmp_path / "l", base_ms=1.0, jitter_ms=0.0, loss=0.2)
    on, its_on, _ = run("loss", lossy)
    off, its_off, _ = run("loss-off", lossy, resend=False)
    targets, _, _, iterates = resent(on)
    assert targets > 0 and iterates > 0 and resent(off) == [0, 0, 0, 0]
    assert sorted(its_on)[len(its_on) // 2] >= 5 > sorted(its_off)[len(its_off) // 2], (its_on, its_off)


# -- convergence over the bus with ideal links --------------------------------------------------------
# Where the bus-free drivers do not reach 1 cm (tests/test_distributed.py, docs/SUPERVISOR.md).
FAILS: dict[tuple[str, str], str] = {}


@pytest.mark.slow
@pytest.mark.parametrize("deployment", ["distributed", "admm"])
@pytest.mark.parametrize("name", SHIPPED + GRAPHS)
def test_every_reduced_scenario_converges_over_the_bus(name: str, deployment: str, request) -> None:
    if (deployment, name) in FAILS:
        request.applymarker(pytest.mark.xfail(strict=True, reason=FAILS[(deployment, name)]))
    s = scenario(name, deployment=deployment)
    summary = summarize(s, run_reduced_bus(s))
    assert summary["outcome"] == "completed" and summary["qp_failures"] == 0, summary["outcome"]
    assert max(summary["final_error_m"]) <= 0.01, summary["final_error_m"]
    assert summary["max_constraint_drift"] < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize(("deployment", "controller"), [("leader", "supervisory"), ("homogeneous", "supervisory"),
                                                        ("leader", "individual")])  # fmt: skip
def test_the_centralised_deployments_and_the_baseline_walk_a_triangle(deployment: str, controller: str) -> None:
    s = scenario("triangle-n3", deployment=deployment, controller=controller)
    summary = summarize(s, run_reduced_bus(s))
    if controller == "supervisory":
        assert summary["outcome"] == "completed" and summary["qp_failures"] == 0
        assert max(summary["final_error_m"]) <= 0.01 and summary["max_constraint_drift"] < 1e-9
    else:  # the baseline plans without bars: it runs, and the loaded cycle throws it off (measured: at 3.4 s)
        assert summary["outcome"].startswith("diverged") or max(summary["final_error_m"]) > 0.01, summary["outcome"]
