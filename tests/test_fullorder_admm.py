# SPDX-License-Identifier: Apache-2.0
"""The ADMM deployment in the full-order world: PyBullet host and 22-DOF whole-body QP agents, each the node
of its own local QP and the host of its first-end bars, K consensus iterations per event through the emulated
agent ↔ agent links inside the planning lead — as processes and in one process, with identical logs."""

from __future__ import annotations

import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from log_checks import topic_violations
from test_fullorder_distributed import cut, processes_log_what_one_process_logs

from coloco.bus.log_reader import iter_sent
from coloco.bus.messages import decode_message
from coloco.deploy.assemble import neighbours, role_names
from coloco.deploy.config.scenario import load_scenario
from coloco.deploy.run.launch import LaunchOptions, launch

ROOT = Path(__file__).resolve().parents[1]


def admm_events(log: Path, agent: int) -> list:
    return [decode_message(env) for env, _r, _f in iter_sent(log) if env.key == f"admm/agent/{agent}"]


def test_coloco_full_refuses_admm_in_one_line(tmp_path: Path) -> None:
    """The bus-free loop has no ADMM team: one line, exit 2, nothing written."""
    path = cut(tmp_path, "distributed-full-n2", 3, deployment="admm")
    out = subprocess.run([sys.executable, "-m", "coloco", "full", str(path), "--out", str(tmp_path / "run")],
                         capture_output=True, text=True, timeout=120, check=False)  # fmt: skip
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "deployment" in lines[0] and "coloco launch" in lines[0]
    assert not (tmp_path / "run").exists()


@pytest.mark.slow
def test_processes_log_what_one_process_logs_byte_for_byte(tmp_path: Path) -> None:
    """A short N = 2 walk over delayed, jittered, lossy agent ↔ agent links: the same messages, bodies,
    delivery ticks and fates as processes over Zenoh as in one process; every component replays."""
    memory = processes_log_what_one_process_logs(tmp_path, cut(tmp_path, "distributed-full-n2", 3, deployment="admm"))
    keys = Counter(ln["key"].split("/")[0] for ln in memory["links"])
    assert keys["atarget"] == 1 and keys["aiterate"] == 1  # agent 1 hosts the bar: one link each way
    assert all(ln["delay_ms"]["min"] >= 1 for ln in memory["links"] if ln["key"].startswith(("atarget", "aiter")))


@pytest.mark.slow
def test_a_full_order_admm_walk_iterates_k_times_per_event_and_arrives(tmp_path: Path) -> None:
    """distributed-full-n2 as ADMM, cut to 6 domains, ideal links: every event of both agents does its K
    iterations inside the lead (two ticks each), the host's primal residual falls over them, the plans are
    walked and both agents arrive within 1 cm; nothing is sent off the topic table."""
    path = cut(tmp_path, "distributed-full-n2", 6, deployment="admm")
    s = load_scenario(path)
    summary, out = launch(path, LaunchOptions(transport="memory", out=tmp_path / "run", plots=False))
    assert summary["ok"] and summary["success"], summary.get("failure")
    assert summary["fell"] == [False, False] and summary["qp_failures"] == 0 and summary["plan_failures"] == 0
    assert max(summary["final_error_m"]) < 0.01
    log = out / "log.mcap"
    k = s.mpc.admm_iterations
    per_domain = s.gait.samples_per_domain // s.admm().event_samples
    for agent in (1, 2):
        events = admm_events(log, agent)
        assert len(events) == 6 * per_domain
        assert [(e.status, e.iterations) for e in events] == [("solved", k)] * len(events)
        assert summary["roles"][f"agent/{agent}"]["domains_without_plan"] <= 1  # domain 1: planned at tick 0
    hosted = admm_events(log, 1)  # agent 1 hosts the bar: its residuals, per iteration
    assert all(len(e.primal_m) == k for e in hosted)
    assert sum(e.primal_m[-1] < e.primal_m[0] for e in hosted) >= len(hosted) - 1
    roles = role_names(s)
    assert topic_violations(log, "pybullet", "admm", roles, {r: neighbours(s, i) for i, r in enumerate(roles)}) == []
