# SPDX-License-Identifier: Apache-2.0
"""The roles of a scenario in child processes: picklable specs and the factory a child runs.

The roles themselves are built by the composition root, :mod:`coloco.deploy.assemble`. The
factories below take the scenario as its parsed mapping (picklable, so a spawned child can
rebuild exactly the scenario the launcher validated).
"""

from __future__ import annotations

from typing import Any

from coloco.bus.role import Role
from coloco.deploy.assemble import build_role, build_roles, role_names, total_ticks
from coloco.deploy.config.scenario import parse_scenario
from coloco.deploy.run.processes import RoleSpec

__all__ = ["build_role", "build_roles", "make_role", "role_names", "role_specs", "total_ticks"]


def role_specs(scenario_data: dict[str, Any], source: str) -> list[RoleSpec]:
    """Picklable specs that rebuild the scenario's roles, one per child process."""
    names = role_names(parse_scenario(scenario_data, source))
    return [RoleSpec(f"{__name__}:make_role", {"scenario": scenario_data, "source": source, "name": n}) for n in names]


def make_role(scenario: dict[str, Any], source: str, name: str) -> Role:
    """Factory run in a child process: the role called ``name`` of the scenario.

    The reduced-order world keeps no in-memory record there: the launcher rebuilds the run from the
    log, and the record grows with every tick (≈ 1.6 KB per tick at N = 16, docs/RELIABILITY.md).
    """
    return build_role(parse_scenario(scenario, source), name, keep_record=False)
