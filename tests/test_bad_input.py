# SPDX-License-Identifier: Apache-2.0
"""Bad scenario and network-profile files through ``coloco launch``: one line naming the file,
the field and the reason; exit status 2; nothing started, nothing written."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from coloco.cli import main

GOOD_SCENARIO = {"name": "t", "agents": [{"start": [0, 0]}, {"start": [0, 1]}], "step": [0.05, 0], "domains": 4}
GOOD_PROFILE = {"seed": 1, "links": [{"from": "agent/*", "to": "supervisor", "delay": {"base_ms": 20}}]}


def edit(base: dict, path: str, value) -> dict:
    data = yaml.safe_load(yaml.safe_dump(base))
    node = data
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node.setdefault(k, {})
    if value is DELETE:
        del node[keys[-1]]
    elif isinstance(node, list):
        node[int(keys[-1])] = value
    else:
        node[keys[-1]] = value
    return data


DELETE = object()

SCENARIO_CASES = [
    ("colour", "red", "colour", "unknown key"),
    ("agents.0.speed", 1.0, "agents[0].speed", "unknown key"),
    ("domains", "many", "domains", "integer"),
    ("domains", 2, "domains", "at least 3"),
    ("step", [0.05], "step", "2 values"),
    ("agents", [{"start": [0, 0]}], "agents", "at least 2"),
    ("agents", [{"start": [0, 0]}, {"start": [0, 0]}], "agents[1].start", "coincides"),
    ("lip.mass", -35.0, "lip.mass", "positive"),
    ("lip.height", 0.0, "lip.height", "positive"),
    ("world", "mujoco", "world", "one of"),
    ("controller", "pid", "controller", "one of"),
    ("mpc.friction", 0.0, "mpc.friction", "positive"),
    ("gait.sample_time", 0.0805, "gait.sample_time", "1 ms ticks"),
    ("feet.half_width", 0.0, "feet.half_width", "(0, 1]"),
    ("comms.com_period_ms", 0, "comms.com_period_ms", "1 … 10000"),
    ("comms.plan_lead_ms", 400, "comms.plan_lead_ms", "shorter than a domain"),
    ("agents.1.payload_kg", -5.0, "agents[1].payload_kg", "≥ 0"),
    ("name", DELETE, "name", "missing"),
]

PROFILE_CASES = [
    ("links.0.loss", {"bernoulli": 1.5}, "links[0].loss.bernoulli", ""),
    ("links.0.loss", {"bernoulli": -0.1}, "links[0].loss.bernoulli", ""),
    ("links.0.loss", {"gilbert_elliott": {"p": 0.1, "r": 2.0}}, "links[0].loss.gilbert_elliott.r", ""),
    ("links.0.delay", {"base_ms": -5}, "links[0].delay.base_ms", ""),
    ("links.0.delay", {"base_ms": 5, "jitter_ms": 2, "distribution": "cauchy"}, "links[0].delay.distribution", ""),
    ("links.0.colour", "red", "links[0].colour", ""),
    ("links.0.from", DELETE, "links[0].from", ""),
    ("links.0.duplicate", 2.0, "links[0].duplicate", ""),
    ("seed", "one", "seed", ""),
    ("links", "everything", "links", ""),
]


def run(tmp_path: Path, scenario: dict, profile: dict | None, capsys) -> tuple[int, str]:
    s = tmp_path / "scenario.yaml"
    s.write_text(yaml.safe_dump(scenario))
    args = ["launch", str(s), "--in-process", "--runs-dir", str(tmp_path / "runs"), "--quiet"]
    if profile is not None:
        p = tmp_path / "profile.yaml"
        p.write_text(yaml.safe_dump(profile))
        args += ["--net", str(p)]
    code = main(args)
    return code, capsys.readouterr().err


def check(code: int, err: str, file: Path, field: str, reason: str, tmp_path: Path) -> None:
    lines = err.strip().splitlines()
    assert code == 2
    assert len(lines) == 1, err
    assert str(file) in lines[0] and field in lines[0] and reason in lines[0], lines[0]
    assert not (tmp_path / "runs").exists()  # nothing started


@pytest.mark.parametrize(("path", "value", "field", "reason"), SCENARIO_CASES)
def test_bad_scenario(tmp_path: Path, capsys, path: str, value, field: str, reason: str) -> None:
    code, err = run(tmp_path, edit(GOOD_SCENARIO, path, value), None, capsys)
    check(code, err, tmp_path / "scenario.yaml", field, reason, tmp_path)


@pytest.mark.parametrize(("path", "value", "field", "reason"), PROFILE_CASES)
def test_bad_network_profile(tmp_path: Path, capsys, path: str, value, field: str, reason: str) -> None:
    code, err = run(tmp_path, GOOD_SCENARIO, edit(GOOD_PROFILE, path, value), capsys)
    check(code, err, tmp_path / "profile.yaml", field, reason, tmp_path)


def test_missing_files(tmp_path: Path, capsys) -> None:
    code = main(["launch", str(tmp_path / "nope.yaml"), "--in-process", "--runs-dir", str(tmp_path / "runs")])
    check(code, capsys.readouterr().err, tmp_path / "nope.yaml", "", "file not found", tmp_path)
    s = tmp_path / "scenario.yaml"
    s.write_text(yaml.safe_dump(GOOD_SCENARIO))
    code = main(["launch", str(s), "--net", str(tmp_path / "none.yaml"), "--in-process", "--runs-dir",
                 str(tmp_path / "runs")])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and str(tmp_path / "none.yaml") in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "runs").exists()


def test_unreadable_yaml(tmp_path: Path, capsys) -> None:
    s = tmp_path / "scenario.yaml"
    s.write_text("name: [unclosed\n")
    code = main(["launch", str(s), "--in-process", "--runs-dir", str(tmp_path / "runs")])
    check(code, capsys.readouterr().err, s, "", "YAML", tmp_path)
