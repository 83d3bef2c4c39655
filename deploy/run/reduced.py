# SPDX-License-Identifier: Apache-2.0
"""The reduced-order closed loop in one process: supervisory MPC against the nonlinear LIP network.

Two ways, both against :class:`~coloco.simhost.lip_world.LIPWorld` (the nonlinear interconnected
dynamics integrated at 1 ms with RK4):

- :func:`run_reduced_bus` — the default of ``coloco reduced``: the very roles a launched run
  uses (world, supervisor, agents), over the in-memory bus with ideal links (one tick per hop).
  ``coloco launch`` of the same scenario with the ideal profile gives the same trajectory.
- :func:`run_reduced` — ``coloco reduced --direct``: the paper's idealised loop with no
  communication at all. At every event sample (domain start) the planner plans from the exact
  network state and its COPs are applied sample by sample (zero-order hold).

Deployments (Remark 4): ``leader`` — one planner solves for all; ``homogeneous`` — every agent
runs its own planner on the same inputs and applies its own part of its own plan; ``distributed`` —
every agent solves its local QP with its neighbours' predictions of the previous event (directly:
:class:`~coloco.supervisor.distributed.DelayedTeam`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from coloco.agents.admm_follower import ADMMFollower
from coloco.agents.lip_agent_role import LIPAgentRole
from coloco.agents.neighbour_follower import NeighbourFollower
from coloco.bus.memory import MemoryBus
from coloco.bus.role import IdealLinks, LinkModel
from coloco.deploy import assemble
from coloco.deploy.assemble import build_roles, team_planner, total_ticks
from coloco.deploy.config.scenario import Scenario
from coloco.models.lip import CoincidentNeighboursError
from coloco.simhost.lip_record import PlanEvent, ReducedRecord
from coloco.simhost.lip_team import DIVERGENCE_M
from coloco.simhost.lip_world import LIPWorld
from coloco.simhost.lip_world_role import LIPWorldRole
from coloco.supervisor.mpc import Plan, PlanningError
from coloco.supervisor.supervisor_role import SupervisorRole


def run_reduced(
    scenario: Scenario, dt: float = 1e-3, progress: Callable[[int, int], None] | None = None
) -> ReducedRecord:
    """Simulate ``scenario`` (domains + settle domains); ``progress(done, total)`` per domain."""
    n = scenario.n_agents
    model = assemble.network_model(scenario)
    planners = [team_planner(scenario) for _ in range(n if scenario.deployment == "homogeneous" else 1)]
    world = LIPWorld(model, assemble.initial_state(scenario), dt)
    record = ReducedRecord(dt=dt, states=[world.x.copy()])
    n_g = scenario.gait.samples_per_domain
    ticks_per_sample = round(scenario.gait.sample_time / dt)
    n_domains = scenario.domains + scenario.settle_domains
    u_prev = world.x[: 2 * n].copy()  # COP under the COM: no horizontal force
    plans: list[Plan | None] = [None] * len(planners)
    for k in range(n_domains * n_g):
        if k % n_g == 0:
            for p_idx, planner in enumerate(planners):
                try:
                    plan = planner.solve(k, world.x, u_prev)
                except PlanningError as exc:
                    record.events.append(PlanEvent(k, world.tick, exc.status, float("nan"), float("nan")))
                    continue  # keep executing the previous plan (it spans n_h domains)
                plans[p_idx] = plan
                record.events.append(
                    PlanEvent(k, world.tick, "solved", plan.event_ms, plan.solve_ms, plan.cost, plan.iterations)
                )
            if progress is not None:
                progress(k // n_g + 1, n_domains)
        u = _cops(plans, k, u_prev)
        try:
            for _ in range(ticks_per_sample):
                lam = world.multipliers(u)
                x = world.step(u).copy()
                record.cops.append(u)
                record.multipliers.append(lam)
                record.states.append(x)
        except CoincidentNeighboursError as exc:
            record.outcome = f"coincident neighbours at t = {world.time:.3f} s: {exc}"
            return record
        if not np.all(np.isfinite(world.x)) or np.max(np.abs(world.x[: 2 * n])) > DIVERGENCE_M:
            record.outcome = f"diverged at t = {world.time:.3f} s"
            return record
        u_prev = u
    return record


def run_reduced_bus(scenario: Scenario, links: LinkModel | None = None) -> ReducedRecord:
    """The scenario's roles over the in-memory bus (ideal links by default), no log."""
    roles = build_roles(scenario)
    result = MemoryBus(f"reduced-{scenario.name}", roles, links=links or IdealLinks()).run(total_ticks(scenario) + 10)
    world = roles[0]
    assert isinstance(world, LIPWorldRole) and world.record is not None
    record = world.record
    if not result.ok:
        record.outcome = f"role {result.failure.role} failed at tick {result.failure.tick}: {result.failure.reason}"
    # The leader's events, or agent 1's own planner's in the homogeneous and distributed deployments.
    events = [r.events.events for r in roles if isinstance(r, (SupervisorRole, LIPAgentRole)) and r.events is not None]
    local = (NeighbourFollower, ADMMFollower)
    events += [r.follower.records for r in roles if isinstance(r, LIPAgentRole) and isinstance(r.follower, local)]
    record.events = [PlanEvent(e.sample, e.tick, e.status, e.event_ms, e.solve_ms) for e in events[0]]
    return record


def _cops(plans: list[Plan | None], k: int, u_prev: np.ndarray) -> np.ndarray:
    """COPs for sample k: a leader's plan for everyone, or each homogeneous agent's own part.

    A sample no plan covers (only possible after failed events) holds the last COPs.
    """
    u = u_prev.copy()
    for p_idx, plan in enumerate(plans):
        if plan is None or not 0 <= k - plan.sample < plan.horizon:
            continue
        own = slice(None) if len(plans) == 1 else slice(2 * p_idx, 2 * p_idx + 2)
        u[own] = plan.cops[k - plan.sample][own]
    return u
