# SPDX-License-Identifier: Apache-2.0
"""Every default lives once, in the settings a scenario key maps onto; loading a scenario loads no solver,
robot model or physics engine."""

from __future__ import annotations

import ast
import dataclasses
import subprocess
import sys
from pathlib import Path

from coloco.agents.controller_settings import ReferenceSettings, WbcGains, WbcSettings
from coloco.deploy.assemble import controller_parts, world_config
from coloco.deploy.config.scenario import parse_scenario
from coloco.models.robot import RobotDescription
from coloco.simhost.world_config import TerrainConfig, WorldConfig

ROOT = Path(__file__).resolve().parents[1]
SPEC_FILES = (ROOT / "deploy" / "config" / "scenario.py", ROOT / "deploy" / "config" / "world_spec.py")
#: Keys that exist only in scenario files (what to run, not how a core computes): their defaults are the
#: scenario's own. Everything else must take its default from a core's settings.
SCENARIO_ONLY = {
    "AgentSpec.step", "AgentSpec.turns", "AgentSpec.payload_kg", "MPCSpec.link_hold", "CommsSpec.plan_lead_ms",
    "MPCSpec.distributed_event_samples",  # None: by world (Scenario.distributed_event_samples), as plan_lead_ms
    "MPCSpec.agreement_weight",  # None: by world (Scenario.agreement_weight), from the planner settings' two
    "MPCSpec.admm_dual_carry",  # None: by world (Scenario.admm), ADMMSettings' or DUAL_CARRY_FULL_ORDER
    "TerrainSpec.seed", "WbcSpec.arm",
    *(f"Scenario.{k}" for k in ("description", "world", "controller", "deployment", "seed", "tolerance_m",
                                "settle_domains", "network", "graph")),
}  # fmt: skip
FULL_ORDER = {"name": "defaults", "world": "pybullet", "agents": [{"start": [0, 0]}, {"start": [0, 1]}],
              "step": [0.03, 0], "domains": 3}  # fmt: skip


def _literal_defaults() -> list[str]:
    """``Class.field`` of every spec field whose default is written as a literal value."""
    out = []
    for path in SPEC_FILES:
        for cls in ast.parse(path.read_text(encoding="utf-8")).body:
            if not isinstance(cls, ast.ClassDef):
                continue
            for stmt in cls.body:
                if isinstance(stmt, ast.AnnAssign) and stmt.value is not None and isinstance(stmt.target, ast.Name):
                    literal = isinstance(stmt.value, ast.Constant | ast.Tuple | ast.UnaryOp)
                    if literal:
                        out.append(f"{cls.name}.{stmt.target.id}")
    return out


def test_no_spec_writes_its_own_default_for_a_core_setting() -> None:
    assert sorted(set(_literal_defaults()) - SCENARIO_ONLY) == []


def test_the_literal_check_sees_a_literal_default() -> None:
    found = _literal_defaults()
    assert "Scenario.seed" in found and "WbcSpec.arm" in found  # the check reads what it claims to
    assert "WbcSpec.defect_weight" not in found  # taken from WbcSettings


def test_a_scenario_without_settings_builds_the_cores_default_controller_and_world() -> None:
    scenario = parse_scenario(FULL_ORDER)
    gains, settings, refs = controller_parts(scenario)
    assert gains == WbcGains()
    assert settings == dataclasses.replace(WbcSettings(), friction=scenario.mpc.friction)
    assert refs == ReferenceSettings(com_height=scenario.lip.height)
    config = world_config(scenario, RobotDescription())
    defaults = WorldConfig()
    for name in ("bars", "bar_mass", "foot_friction", "arm_weld", "params"):
        assert getattr(config, name) == getattr(defaults, name), name
    assert config.terrain == TerrainConfig(seed=scenario.seed)


def test_loading_a_scenario_loads_no_solver_robot_model_or_physics_engine() -> None:
    code = ("import sys\nfrom coloco.deploy.config.scenario import load_scenario\n"
            f"load_scenario({str(ROOT / 'deploy' / 'scenarios' / 'full-n2.yaml')!r})\n"
            "heavy = {'pinocchio', 'piqp', 'pybullet', 'zenoh'}\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & heavy))")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == "[]"
