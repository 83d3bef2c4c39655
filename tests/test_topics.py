# SPDX-License-Identifier: Apache-2.0
"""The topic table of bus/protocol.py is the wiring: the roles subscribe to their rows, and every
message a run logs is on a row, of its type, from its sender, to its receivers."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from log_checks import topic_violations

from coloco.bus.protocol import TOPICS, subscriptions, topic_of
from coloco.deploy.assemble import build_roles, role_names
from coloco.deploy.config.scenario import load_scenario
from coloco.deploy.run.launch import LaunchOptions, launch

ROOT = Path(__file__).resolve().parents[1]


def test_every_key_of_the_protocol_has_a_row() -> None:
    keys = {t.key for t in TOPICS}
    assert keys == {"state/agent/<i>", "cmd/agent/<i>", "com/agent/<i>", "plan/supervisor", "plan/agent/<i>",
                    "event/<planner>", "diag/agent/<i>", "truth/world", "truth/full", "status/world",
                    "nplan/agent/<i>", "atarget/agent/<i>", "aiterate/agent/<i>", "admm/agent/<i>"}  # fmt: skip
    for world in ("lip", "pybullet"):
        for deployment in ("leader", "homogeneous"):
            for key in ("state/agent/3", "cmd/agent/3", "com/agent/3", "event/agent/3", "status/world"):
                assert topic_of(key, world, deployment) is not None, (key, world, deployment)
    assert topic_of("plan/supervisor", "lip", "homogeneous") is None
    assert topic_of("truth/full", "lip", "leader") is None
    assert topic_of("cmd/agent/x", "lip", "leader") is None
    assert topic_of("state/agent/2", "pybullet", "leader").message.TYPE == "coloco/FullState"


@pytest.mark.parametrize("world", ["lip", "pybullet"])
def test_roles_subscribe_to_their_rows(world: str) -> None:
    assert subscriptions("simhost", world, "leader") == ["cmd/agent/*"]
    assert subscriptions("supervisor", world, "leader") == ["com/agent/*"]
    assert subscriptions("agent/2", world, "leader") == ["state/agent/2", "plan/supervisor"]
    assert subscriptions("agent/2", world, "homogeneous") == ["state/agent/2", "com/agent/*"]
    assert subscriptions("supervisor", world, "homogeneous") == []


def test_the_roles_built_take_the_tables_subscriptions() -> None:
    scenario = load_scenario(ROOT / "deploy/scenarios/paper-n2.yaml")
    for role, name in zip(build_roles(scenario), role_names(scenario), strict=True):
        assert role.name == name and list(role.subscriptions()) == subscriptions(name, "lip", "leader")


@pytest.mark.parametrize("deployment", ["leader", "homogeneous"])
def test_a_reduced_run_logs_only_what_the_table_says(tmp_path: Path, deployment: str) -> None:
    data = yaml.safe_load((ROOT / "deploy/scenarios/paper-n2.yaml").read_text())
    data.update(domains=3, deployment=deployment)
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data))
    summary, out = launch(path, LaunchOptions(transport="memory", out=tmp_path / "run", plots=False))
    assert summary["ok"]
    roles = role_names(load_scenario(path))
    assert topic_violations(out / "log.mcap", "lip", deployment, roles) == []
