# SPDX-License-Identifier: Apache-2.0
"""The roles of a scenario, built in this process (in-memory bus) or in children (processes).

Reduced-order world (``world: lip``): ``simhost`` (:class:`~coloco.simhost.lip_role.LIPWorldRole`,
the clock), ``supervisor`` (:class:`~coloco.supervisor.role.SupervisorRole`, leader deployment
only) and ``agent/1 … agent/N`` (:class:`~coloco.agents.lip_agent.LIPAgentRole`). Full-order
world (``world: pybullet``): :class:`~coloco.simhost.pybullet_role.PyBulletWorldRole`, the same
supervisor, and :class:`~coloco.agents.wbc_agent.WBCAgentRole`.

The factories below take the scenario as its parsed mapping (picklable, so a spawned child can
rebuild exactly the scenario the launcher validated).
"""

from __future__ import annotations

from typing import Any

from coloco.agents.lip_agent import LIPAgentRole
from coloco.bus.protocol import agent_number, agent_role
from coloco.bus.role import Role
from coloco.deploy.processes import RoleSpec
from coloco.deploy.scenario import Scenario, parse_scenario
from coloco.simhost.lip_role import LIPWorldRole
from coloco.supervisor.role import SupervisorRole

TICK_S = 1e-3


def total_ticks(scenario: Scenario) -> int:
    """Ticks of the whole walk (domains + settle domains)."""
    samples = (scenario.domains + scenario.settle_domains) * scenario.gait.samples_per_domain
    return samples * round(scenario.gait.sample_time / TICK_S)


def role_names(scenario: Scenario) -> list[str]:
    """Names of the scenario's roles in canonical order: world, supervisor (leader only), agents."""
    names = ["simhost"] + (["supervisor"] if scenario.deployment == "leader" else [])
    return names + [agent_role(i) for i in range(1, scenario.n_agents + 1)]


def build_role(scenario: Scenario, name: str) -> Role:
    """The role called ``name`` of ``scenario`` (imports of the full-order world happen only when used)."""
    full = scenario.world == "pybullet"
    if name == "simhost":
        if full:
            from coloco.simhost.pybullet_role import PyBulletWorldRole

            return PyBulletWorldRole(scenario)
        return LIPWorldRole(scenario)
    if name == "supervisor" and scenario.deployment == "leader":
        return SupervisorRole(scenario)
    index = agent_number(name)
    if 1 <= index <= scenario.n_agents:
        if full:
            from coloco.agents.wbc_agent import WBCAgentRole

            return WBCAgentRole(scenario, index)
        return LIPAgentRole(scenario, index)
    raise ValueError(f"scenario {scenario.source} has no role {name!r}")


def build_roles(scenario: Scenario) -> list[Role]:
    """Every role of ``scenario`` in canonical order."""
    return [build_role(scenario, n) for n in role_names(scenario)]


def role_specs(scenario_data: dict[str, Any], source: str) -> list[RoleSpec]:
    """Picklable specs that rebuild the scenario's roles, one per child process."""
    names = role_names(parse_scenario(scenario_data, source))
    return [RoleSpec(f"{__name__}:make_role", {"scenario": scenario_data, "source": source, "name": n}) for n in names]


def make_role(scenario: dict[str, Any], source: str, name: str) -> Role:
    """Factory run in a child process: the role called ``name`` of the scenario.

    The reduced-order world keeps no in-memory record there: the launcher rebuilds the run from the
    log, and the record grows with every tick (≈ 1.6 KB per tick at N = 16, docs/RELIABILITY.md).
    """
    parsed = parse_scenario(scenario, source)
    if name == "simhost" and parsed.world == "lip":
        return LIPWorldRole(parsed, keep_record=False)
    return build_role(parsed, name)
