# SPDX-License-Identifier: Apache-2.0
"""The distributed deployment in the full-order world: PyBullet host and 22-DOF whole-body QP agents, each
planning its own COPs with the one-step-delay protocol from its own measured COM and its neighbours'
predictions over the agent ↔ agent links — as processes, in one process, and in ``coloco full``."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest
import yaml
from log_checks import topic_violations
from test_cosim import log_content
from test_distributed_bus import lossy_neighbours

from coloco.bus.log_reader import iter_sent
from coloco.deploy.assemble import neighbours, role_names
from coloco.deploy.config.scenario import load_scenario
from coloco.deploy.run.fullorder import run_fullorder
from coloco.deploy.run.launch import LaunchOptions, launch
from coloco.deploy.run.replay import replay

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "deploy/scenarios"
pytestmark = pytest.mark.slow  # full-order walks


def cut(tmp_path: Path, name: str, domains: int, **changes) -> Path:
    """Scenario ``name`` cut to ``domains`` domains (and other top-level changes), written to ``tmp_path``."""
    data = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    data.update(domains=domains, **changes)
    path = tmp_path / f"{name}-{domains}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def nplan_links(log: Path) -> Counter:
    return Counter((env.sender, rcv) for env, _raw, fates in iter_sent(log) if env.key.startswith("nplan/")
                   for rcv in fates)  # fmt: skip


def processes_log_what_one_process_logs(tmp_path: Path, path: Path) -> dict:
    """Run the scenario at ``path`` over delayed, jittered, lossy agent ↔ agent links on the memory bus and as
    processes over Zenoh; assert the same messages, bodies, delivery ticks and fates in both logs and that every
    component replays; return the memory run's summary."""
    opts = {"net": lossy_neighbours(tmp_path, loss=0.1), "seed": 5, "plots": False}
    memory, m_out = launch(path, LaunchOptions(transport="memory", out=tmp_path / "m", **opts))
    procs, p_out = launch(path, LaunchOptions(transport="processes", out=tmp_path / "p", **opts))
    assert memory["ok"] and procs["ok"], procs.get("failure")
    reference = log_content(m_out / "log.mcap")
    assert len(reference) > 4000  # 960 ticks × (state, command, diagnostics) per agent, plus the planners'
    assert log_content(p_out / "log.mcap") == reference
    for component in role_names(load_scenario(path)):
        r = replay(m_out / "log.mcap", component)
        assert r.ok and r.outputs_compared > 0, (component, r.verdict)
    return memory


def test_processes_log_what_one_process_logs_byte_for_byte(tmp_path: Path) -> None:
    """A short N = 2 walk over delayed, jittered, lossy agent ↔ agent links: the same messages, bodies,
    delivery ticks and fates as processes over Zenoh as on the memory bus; every component replays."""
    memory = processes_log_what_one_process_logs(tmp_path, cut(tmp_path, "distributed-full-n2", 3))
    plans = [ln for ln in memory["links"] if ln["key"].startswith("nplan/")]  # one prediction per domain
    assert len(plans) == 2 and all(ln["sent"] == 3 and ln["delay_ms"]["min"] >= 1 for ln in plans)  # delayed


def test_a_full_order_distributed_walk_arrives_on_the_bus_and_in_coloco_full(tmp_path: Path) -> None:
    """distributed-full-n2 cut to 6 domains: both loops bring both agents to their targets (the scenario's
    5 cm full-order tolerance, and within 1 cm here), the bar loaded, no QP failing; over the bus the
    predictions go once per domain (the full-order default) to the one neighbour only, and nothing is sent
    off the topic table."""
    path = cut(tmp_path, "distributed-full-n2", 6)
    summary, out = launch(path, LaunchOptions(transport="memory", out=tmp_path / "run", plots=False))
    assert summary["ok"] and summary["success"], summary.get("failure")
    assert summary["fell"] == [False, False] and summary["qp_failures"] == 0 and summary["plan_failures"] == 0
    assert max(summary["final_error_m"]) < 0.01
    assert summary["peak_bar_force_n"] > 1.0  # a 0.5 kg bar: about half its weight at each end
    assert summary["roles"]["agent/1"]["domains_without_plan"] == 0
    assert summary["roles"]["agent/2"]["planner"]["events"] == 6
    s = load_scenario(path)
    roles = role_names(s)
    assert topic_violations(out / "log.mcap", "pybullet", "distributed", roles,
                            {r: neighbours(s, i) for i, r in enumerate(roles)}) == []  # fmt: skip
    assert nplan_links(out / "log.mcap") == {("agent/1", "agent/2"): 6, ("agent/2", "agent/1"): 6}
    full = run_fullorder(s)
    assert full.summary["success"] and full.summary["plan_failures"] == 0
    assert max(full.summary["final_error_m"]) < 0.01
    assert len(full.record.events) == 6  # an event per domain


def test_the_triangle_carries_a_bar_on_every_edge_and_arrives(tmp_path: Path) -> None:
    """triangle-full-n3 (a cycle) cut to 4 domains: three bars, each loaded; each agent hears both others."""
    path = cut(tmp_path, "triangle-full-n3", 4)
    summary, out = launch(path, LaunchOptions(transport="memory", out=tmp_path / "run", plots=False))
    assert summary["ok"] and summary["success"], summary.get("failure")
    assert len(summary["rms_bar_force_n"]) == 3 and min(summary["rms_bar_force_n"]) > 1.0
    assert max(summary["final_error_m"]) < 0.01
    links = nplan_links(out / "log.mcap")
    assert set(links) == {(f"agent/{a}", f"agent/{b}") for a in (1, 2, 3) for b in (1, 2, 3) if a != b}
