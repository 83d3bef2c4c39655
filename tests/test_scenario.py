# SPDX-License-Identifier: Apache-2.0
"""Scenario files: defaults, and one clear error per kind of mistake."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from coloco.deploy import assemble
from coloco.deploy.config.scenario import load_scenario
from coloco.errors import ConfigError

SCENARIOS = Path(__file__).resolve().parents[1] / "deploy" / "scenarios"
GOOD = {"name": "t", "agents": [{"start": [0, 0]}, {"start": [0, 1]}], "step": [0.05, 0], "domains": 10}


def write(tmp_path: Path, data) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return p


def with_(path: str, value):
    data = yaml.safe_load(yaml.safe_dump(GOOD))
    keys = path.split(".")
    node = data
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node.setdefault(k, {})
    if isinstance(node, list):
        node[int(keys[-1])] = value
    else:
        node[keys[-1]] = value
    return data


def test_defaults_are_the_papers_settings(tmp_path: Path) -> None:
    s = load_scenario(write(tmp_path, GOOD))
    assert (s.lip.mass, s.lip.height, s.lip.g) == (35.0, 0.5, 9.81)
    assert (s.gait.sample_time, s.gait.samples_per_domain) == (0.08, 4)
    assert (s.mpc.terminal_weight, s.mpc.state_weight, s.mpc.input_weight, s.mpc.friction) == (1e3, 1.0, 1e-10, 0.6)
    assert s.mpc.horizon_domains == 2  # the paper's 1 diverges: docs/SUPERVISOR.md
    assert s.world == "lip" and s.controller == "supervisory" and s.deployment == "leader"


@pytest.mark.parametrize("name", sorted(p.stem for p in SCENARIOS.glob("*.yaml")))
def test_every_shipped_scenario_loads(name: str) -> None:
    load_scenario(SCENARIOS / f"{name}.yaml")


@pytest.mark.parametrize(("data", "field", "reason"), [
    (with_("colour", "red"), "colour", "unknown key"),
    (with_("agents.0.speed", 1), "agents[0].speed", "unknown key"),
    (with_("domains", "many"), "domains", "integer"),
    (with_("domains", 2.5), "domains", "integer"),
    (with_("domains", 2), "domains", "at least 3"),
    (with_("step", [0.05]), "step", "2 values"),
    (with_("step", "fast"), "step", "list"),
    (with_("agents", [{"start": [0, 0]}]), "agents", "at least 2"),
    (with_("agents", [{"start": [0, 0]}, {"start": [0, 0]}]), "agents[1].start", "coincides"),
    (with_("agents.1.start", [0, "b"]), "agents[1].start[1]", "number"),
    (with_("lip.mass", -35), "lip.mass", "positive"),
    (with_("lip.height", 0), "lip.height", "positive"),
    (with_("world", "mujoco"), "world", "one of"),
    (with_("controller", "pid"), "controller", "one of"),
    (with_("mpc.horizon_domains", 0), "mpc.horizon_domains", "≥ 1"),
    (with_("mpc.discretization", "rk2"), "mpc.discretization", "one of"),
    (with_("gait.sample_time", 0.0805), "gait.sample_time", "1 ms ticks"),
    (with_("feet.half_width", -0.1), "feet.half_width", "(0, 1]"),
    (with_("agents.0.phase", 2), "agents[0].phase", "0 or 1"),
    (with_("lip.mass", float("nan")), "lip.mass", "finite"),
    (with_("turns", [{"domain": 2, "step": [0, 0.05]}]), "turns[0].domain", "after 2"),
    (with_("turns", [{"domain": 9, "step": [0, 0.05]}]), "turns[0].domain", "≤ 8"),
    (with_("turns", [{"domain": 5, "step": [0, 0.05]}, {"domain": 5, "step": [0.05, 0]}]), "turns[1].domain",
     "after 5"),
    (with_("agents.1.turns", [{"domain": 4}]), "agents[1].turns[0].step", "missing"),
    ({k: v for k, v in GOOD.items() if k != "step"}, "step", "missing"),
])  # fmt: skip
def test_bad_scenarios_get_one_line_naming_file_and_field(tmp_path: Path, data, field: str, reason: str) -> None:
    path = write(tmp_path, data)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    err = info.value
    assert err.file == str(path)
    assert err.field == field
    assert reason in err.reason
    assert "\n" not in str(err)


@pytest.mark.parametrize(("text", "reason"), [
    ("name: [unclosed", "not valid YAML"),
    ("- just\n- a list\n", "mapping"),
    ("", "mapping"),
])  # fmt: skip
def test_unparsable_files(tmp_path: Path, text: str, reason: str) -> None:
    with pytest.raises(ConfigError, match=reason):
        load_scenario(write(tmp_path, text))


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="file not found"):
        load_scenario(tmp_path / "nope.yaml")


def test_turns_reach_the_gait_agents_own_first(tmp_path: Path) -> None:
    data = with_("turns", [{"domain": 5, "step": [0.0, 0.05]}])
    data["agents"][1]["turns"] = [{"domain": 4, "step": [0.02, 0.02]}]
    team = assemble.team(load_scenario(write(tmp_path, data)))
    assert team.agents[0].turns == ((5, (0.0, 0.05)),)
    assert team.agents[1].turns == ((4, (0.02, 0.02)),)
    assert assemble.team(load_scenario(write(tmp_path, GOOD))).agents[0].turns == ()
