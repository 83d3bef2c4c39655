# SPDX-License-Identifier: Apache-2.0
"""Real roles with an injected controller bug, buildable in a spawned child (``fault_roles:…`` specs)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from coloco.agents.plan_book import HeldPlan
from coloco.agents.plan_follower import PlanFollower
from coloco.bus.role import Role
from coloco.deploy.run.cosim import make_role


def poisoned(covering: Callable[[int], HeldPlan | None], from_sample: int) -> Callable[[int], HeldPlan | None]:
    """``PlanFollower.covering`` whose plans hold NaN COPs for every sample from ``from_sample`` on."""

    def covering_nan(sample: int) -> HeldPlan | None:
        plan = covering(sample)
        if plan is None or sample < from_sample:
            return plan
        return HeldPlan(plan.sample, plan.states, np.full_like(plan.cops, np.nan))

    return covering_nan


def poison_follower(follower: PlanFollower, from_sample: int) -> None:
    """Make this agent's plan follower (its controller's input) produce NaN COPs from ``from_sample``."""
    follower.covering = poisoned(follower.covering, from_sample)  # type: ignore[method-assign]


def make_poisoned_role(scenario: dict[str, Any], source: str, name: str, from_sample: int) -> Role:
    """Factory for a child process: the scenario's role ``name`` (an agent) with a NaN-producing controller."""
    role = make_role(scenario, source, name)
    poison_follower(role.follower, from_sample)  # type: ignore[attr-defined]
    return role
