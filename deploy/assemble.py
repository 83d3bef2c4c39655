# SPDX-License-Identifier: Apache-2.0
"""The composition root: the one place that reads a :class:`~coloco.deploy.config.scenario.Scenario` and
builds what runs it — planners, agents' controllers, worlds and the role shells with their rows of
the topic table (:data:`coloco.bus.protocol.TOPICS`). Everything below deploy/ takes plain values.

Reduced-order world (``world: lip``): ``simhost`` (:class:`~coloco.simhost.lip_world_role.LIPWorldRole`,
the clock), ``supervisor`` (:class:`~coloco.supervisor.supervisor_role.SupervisorRole`, leader deployment
only) and ``agent/1 … agent/N`` (:class:`~coloco.agents.lip_agent_role.LIPAgentRole`). Full-order
world (``world: pybullet``): :class:`~coloco.simhost.pybullet_world_role.PyBulletWorldRole`, the same
supervisor, and :class:`~coloco.agents.wbc_agent_role.WBCAgentRole`; the one-process loop
(:mod:`coloco.deploy.run.fullorder`) builds its world and agents here too.

Full-order footholds: the team's walks use a :class:`~coloco.models.gait.FootLayout` derived from
the robot's nominal stance (:func:`robot_foot_layout`), not the reduced-order default.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from coloco.agents.admm_follower import ADMMFollower
from coloco.agents.controller_settings import STIFF_ARM_GAIN, ReferenceSettings, WbcGains, WbcSettings
from coloco.agents.lip_agent_role import LIPAgentRole
from coloco.agents.neighbour_follower import NeighbourFollower
from coloco.agents.plan_follower import PlanFollower
from coloco.bus.protocol import agent_number, agent_role, subscriptions
from coloco.bus.role import Role
from coloco.deploy.config.scenario import FeetSpec, Scenario
from coloco.models.gait import AgentGait, FootLayout, GaitSchedule, TeamGait
from coloco.models.lip import InterconnectedLIP
from coloco.models.robot import RobotDescription, RobotParams
from coloco.models.timing import Timing
from coloco.simhost.lip_team import LIPTeamWorld
from coloco.simhost.lip_world_role import LIPWorldRole
from coloco.simhost.world_config import TerrainConfig, WorldConfig
from coloco.supervisor.admm import ADMMNode, ADMMTeam, EdgeConsensus
from coloco.supervisor.banded_mpc import BandedSupervisoryMPC
from coloco.supervisor.delayed_events import DelayedEvents
from coloco.supervisor.distributed import DelayedAgentPlanner, DelayedTeam, team_bars
from coloco.supervisor.event_planner import EventPlanner
from coloco.supervisor.individual import IndividualMPC
from coloco.supervisor.local_qp import LocalLIPQP
from coloco.supervisor.mpc import SupervisoryMPC
from coloco.supervisor.supervisor_role import SupervisorRole

if TYPE_CHECKING:  # the full-order parts (Pinocchio, PIQP, PyBullet) are imported only when built
    from coloco.agents.agent import LocomotionAgent


# -- timing ---------------------------------------------------------------------------------------
def timing(scenario: Scenario) -> Timing:
    """The scenario's ticks: 1 ms ticks over its domains and settle domains."""
    g = scenario.gait
    return Timing.of_walk(g.sample_time, g.samples_per_domain, scenario.domains + scenario.settle_domains)


def total_ticks(scenario: Scenario) -> int:
    """Ticks of the whole walk (domains + settle domains)."""
    return timing(scenario).total_ticks


# -- the team's walks and models ------------------------------------------------------------------
def team(scenario: Scenario) -> TeamGait:
    """The agents' walks: gait schedules, foot layout, steps, turns and yaws of the scenario."""
    layout = FootLayout(scenario.feet.half_length, scenario.feet.half_width)
    g = scenario.gait
    return TeamGait(tuple(
        AgentGait(start=a.start, step=a.step if a.step is not None else scenario.step,
                  schedule=GaitSchedule(scenario.domains, g.samples_per_domain, g.sample_time, a.phase),
                  layout=layout, yaw=a.yaw, turns=scenario.agent_turns(i))
        for i, a in enumerate(scenario.agents)
    ))  # fmt: skip


def initial_state(scenario: Scenario) -> np.ndarray:
    """Network state at rest at the start positions (4N,): COM x-y positions (m), then velocities (m/s)."""
    return np.concatenate([scenario.starts().ravel(), np.zeros(2 * scenario.n_agents)])


def network_model(scenario: Scenario, for_planner: bool = False) -> InterconnectedLIP:
    """The interconnected LIP network of the team: the plant of reduced-order runs, or with
    ``for_planner`` the planners' model, whose links ``mpc.link_hold`` pulls back to their start lengths."""
    lip, graph = (scenario.n_agents, scenario.lip.mass, scenario.lip.height, scenario.lip.g), scenario.edges()
    if not for_planner or scenario.mpc.link_hold == 0.0:
        return InterconnectedLIP(*lip, graph=graph)
    starts = scenario.starts()
    heads, tails = [a for a, _ in graph], [b for _, b in graph]
    lengths = np.linalg.norm(starts[heads] - starts[tails], axis=1)
    return InterconnectedLIP(*lip, link_lengths=lengths, link_hold=scenario.mpc.link_hold, graph=graph)


# -- planners -------------------------------------------------------------------------------------
def planner(scenario: Scenario) -> SupervisoryMPC | IndividualMPC:
    """A fresh planner of the scenario's controller kind: the supervisory MPC over the planners' network
    (:func:`network_model`), or the individual baseline."""
    walks, settings = team(scenario), scenario.mpc.settings()
    if scenario.controller == "individual":
        return IndividualMPC(walks, settings, scenario.lip.mass, scenario.lip.height, scenario.lip.g)
    planner_class = BandedSupervisoryMPC if settings.formulation == "banded" else SupervisoryMPC
    return planner_class(network_model(scenario, for_planner=True), walks, settings)


def make_event_planner(scenario: Scenario, lead_ms: int | None = None) -> EventPlanner:
    """An :class:`EventPlanner` for ``scenario`` (leader or homogeneous agent alike), configured by its
    ``comms`` section (``lead_ms`` overrides its planning lead); it predicts with the model its controller
    plans with."""
    tm = timing(scenario)
    network = network_model(scenario, for_planner=True) if scenario.controller == "supervisory" else None
    lead = scenario.plan_lead_ms() if lead_ms is None else lead_ms
    return EventPlanner(planner(scenario), scenario.starts(),
                        tm.ticks_per_sample, tm.samples_per_domain, tm.total_samples, tm.dt,
                        scenario.comms.predict_stale, network, lead,
                        project_velocities=network is not None and scenario.world == "pybullet",
                        predict_model=scenario.comms.predict_model)  # fmt: skip


def bar_forces_in_plan(scenario: Scenario) -> bool:
    """Do the distributed deployments' local QPs (one-step delay and ADMM) plan their bars' forces? In the
    reduced-order world; in full order they plan without them, agreeing on the bars only: the rigid-bar forces are
    fictitious there (compliant arms hold the bars), and planning with them stretched the arms
    (docs/SUPERVISOR.md, "Full order")."""
    return scenario.world == "lip"


def team_planner(scenario: Scenario) -> SupervisoryMPC | IndividualMPC | DelayedTeam | ADMMTeam:
    """The bus-free team planner of ``scenario`` (``solve(sample, x, u_prev) -> Plan``): its controller's
    planner, or in the distributed deployment the N local planners in one process."""
    if scenario.deployment == "distributed":
        return DelayedTeam(network_model(scenario), team(scenario), scenario.mpc.settings(),
                           scenario.agreement_weight(), event_samples=scenario.distributed_event_samples(),
                           bar_forces_in_plan=bar_forces_in_plan(scenario))  # fmt: skip
    if scenario.deployment == "admm":
        return ADMMTeam(network_model(scenario), team(scenario), scenario.mpc.settings(), scenario.admm())
    return planner(scenario)


def delayed_events(scenario: Scenario) -> DelayedEvents:
    """The distributed deployment's agents in one process on the :class:`EventPlanner` call shape, for the
    one-process full-order loop (an event every :meth:`Scenario.distributed_event_samples` samples, no lead)."""
    tm = timing(scenario)
    team_planner_ = team_planner(scenario)
    if not isinstance(team_planner_, DelayedTeam):
        raise ValueError(f"scenario {scenario.source}: delayed events need deployment: distributed")
    return DelayedEvents(team_planner_, tm.ticks_per_sample, tm.total_samples, tm.dt)


# -- the full-order robot, world and controller ---------------------------------------------------
def robot_foot_layout(description: RobotDescription) -> FootLayout:
    """The foot layout of the robot's nominal stance: mean |x| and |y| of the feet relative to the COM (m)."""
    offsets = np.array([description.nominal_offsets[f][:2] for f in description.foot_frames])
    return FootLayout(float(np.mean(np.abs(offsets[:, 0]))), float(np.mean(np.abs(offsets[:, 1]))))


def robot_params(scenario: Scenario) -> RobotParams:
    """The agents' parameters: defaults with the scenario's ``robot`` overrides."""
    r = scenario.robot
    return RobotParams(gear_ratio=r.gear_ratio, motor_torque_limit=r.motor_torque_limit)


def fullorder_scenario(scenario: Scenario, description: RobotDescription) -> Scenario:
    """``scenario`` with its foot layout replaced by the robot's (:func:`robot_foot_layout`)."""
    layout = robot_foot_layout(description)
    return dataclasses.replace(scenario, feet=FeetSpec(layout.half_length, layout.half_width))


def full_order(scenario: Scenario) -> tuple[Scenario, RobotDescription]:
    """The scenario a full-order run simulates (:func:`fullorder_scenario`) and its robot description."""
    desc = RobotDescription(robot_params(scenario))
    return fullorder_scenario(scenario, desc), desc


def world_config(scenario: Scenario, description: RobotDescription) -> WorldConfig:
    """The PyBullet world of ``scenario``: torso origins placed so that each COM starts at its start."""
    torso = description.nominal_offsets[description.torso_frame][:2]
    starts = tuple((a.start[0] + float(torso[0]), a.start[1] + float(torso[1])) for a in scenario.agents)
    payloads = tuple(a.payload_kg for a in scenario.agents)
    t = scenario.terrain
    seed = t.seed if t.seed is not None else scenario.seed
    terrain = TerrainConfig(kind=t.kind, cell_length=t.cell_m, heights=tuple(h / 100.0 for h in t.heights_cm),
                            seed=seed, start_x=t.start_x, length=t.length_m)  # fmt: skip
    return WorldConfig(starts=starts, edges=scenario.edges(), payloads=payloads if any(payloads) else (),
                       bars=scenario.bars.enabled,
                       bar_mass=scenario.bars.mass_kg, terrain=terrain, foot_friction=scenario.robot.foot_friction,
                       params=description.params, arm_weld=scenario.wbc.arm == "locked")  # fmt: skip


def controller_parts(scenario: Scenario) -> tuple[WbcGains, WbcSettings, ReferenceSettings]:
    """Gains, QP settings and reference settings of the scenario's ``wbc`` section."""
    w = scenario.wbc
    ee, wrist = (w.end_effector, w.wrist) if w.arm == "compliant" else (STIFF_ARM_GAIN, STIFF_ARM_GAIN)
    gains = WbcGains(w.com, w.torso, ee, wrist, w.swing_foot)
    settings = WbcSettings(defect_weight=w.defect_weight, friction=scenario.mpc.friction,
                           min_normal_force=w.min_normal_force, ee_relative_to_com=w.ee_relative_to_com,
                           load_filter_time=w.load_filter_time_s, load_com_shift=w.load_com_shift,
                           load_in_qp=w.load_in_qp, arm_hold=w.arm == "locked")  # fmt: skip
    refs = ReferenceSettings(swing_apex=w.swing_apex_m, touchdown_offset=w.touchdown_offset_m,
                             com_height=scenario.lip.height)  # fmt: skip
    return gains, settings, refs


def agent_controller(full: Scenario, description: RobotDescription, i: int, *, behind_bus: bool) -> LocomotionAgent:
    """Agent i's (0-based) controller in the full-order scenario ``full`` (:func:`full_order`). Behind the
    bus (``behind_bus``) the torques act from the tick after the state they were computed from, so the
    agent controls the state predicted one tick ahead; in the one-process loop they act at once. Behind
    the bus in the distributed deployment its plan book holds its own local plans (its
    :class:`NeighbourFollower` plans them); the one-process loop fills it with team plans."""
    from coloco.agents.agent import LocomotionAgent, StepSettings

    gains, settings, refs = controller_parts(full)
    settings = dataclasses.replace(settings, actuation_delay_ticks=1 if behind_bus else 0)
    step = StepSettings(timing(full), full.n_agents, full.domains, full.comms.late_plan, predict_delay=behind_bus,
                        own_plans=behind_bus and full.deployment in ("distributed", "admm"))  # fmt: skip
    return LocomotionAgent(i, team(full).agents[i], description, gains, settings, refs, step)


# -- role shells ----------------------------------------------------------------------------------
def role_names(scenario: Scenario) -> list[str]:
    """Names of the scenario's roles in canonical order: world, supervisor (leader only), agents."""
    names = ["simhost"] + (["supervisor"] if scenario.deployment == "leader" else [])
    return names + [agent_role(i) for i in range(1, scenario.n_agents + 1)]


def build_role(scenario: Scenario, name: str, keep_record: bool = True) -> Role:
    """The role called ``name`` of ``scenario`` (imports of the full-order world happen only when used).
    ``keep_record``: the reduced-order world keeps its in-memory record."""
    subs = subscriptions(name, scenario.world, scenario.deployment, neighbours(scenario, agent_number(name)))
    if name == "simhost":
        if scenario.world == "pybullet":
            return _pybullet_world_role(scenario, subs)
        tm = timing(scenario)
        world = LIPTeamWorld(network_model(scenario), initial_state(scenario), team(scenario),
                             tm.ticks_per_sample, tm.dt)  # fmt: skip
        return LIPWorldRole(world, tm.total_ticks, subs, keep_record)
    if name == "supervisor" and scenario.deployment == "leader":
        # In the full-order world the team walks on the robot's footholds (:func:`full_order`), as its agents do.
        planned = full_order(scenario)[0] if scenario.world == "pybullet" else scenario
        return SupervisorRole(make_event_planner(planned), scenario.n_agents, subs)
    index = agent_number(name)
    if 1 <= index <= scenario.n_agents:
        if scenario.world == "pybullet":
            return _wbc_agent_role(scenario, index, subs)
        follower = (_neighbour_follower(scenario, index) if scenario.deployment == "distributed"
                    else _admm_follower(scenario, index) if scenario.deployment == "admm" else None)  # fmt: skip
        return LIPAgentRole(follower or _follower(scenario, index), scenario.agents[index - 1].start, subs)
    raise ValueError(f"scenario {scenario.source} has no role {name!r}")


def build_roles(scenario: Scenario) -> list[Role]:
    """Every role of ``scenario`` in canonical order."""
    return [build_role(scenario, n) for n in role_names(scenario)]


def neighbours(scenario: Scenario, index: int) -> tuple[int, ...]:
    """The 1-based numbers of the agents sharing an edge of the team graph with agent ``index`` (1-based)."""
    return tuple(sorted({b + 1 if a + 1 == index else a + 1 for a, b in scenario.edges() if index in (a + 1, b + 1)}))


def delayed_planner(scenario: Scenario, index: int) -> DelayedAgentPlanner:
    """Agent ``index``'s (1-based) planner of the one-step-delay protocol on the scenario's graph; in full order
    it plans without its estimated bar forces (docs/SUPERVISOR.md, "Full order")."""
    model, walks = network_model(scenario), team(scenario)
    starts = walks.starts()
    bars = team_bars(model, starts)[index - 1]
    heard = {b.neighbour: starts[b.neighbour] for b in bars}
    return DelayedAgentPlanner(index - 1, walks.agents[index - 1], bars, heard,
                               scenario.mpc.settings(), scenario.lip.mass, scenario.lip.height, scenario.lip.g,
                               scenario.agreement_weight(), bar_forces_in_plan(scenario))  # fmt: skip


def _neighbour_follower(scenario: Scenario, index: int, agent: LocomotionAgent | None = None) -> NeighbourFollower:
    tm = timing(scenario)
    return NeighbourFollower(index, scenario.n_agents, tm.ticks_per_sample, tm.samples_per_domain, tm.total_samples,
                             scenario.plan_lead_ms(), tm.dt, delayed_planner(scenario, index),
                             scenario.agents[index - 1].start, book=agent.book if agent is not None else None,
                             event_samples=scenario.distributed_event_samples())  # fmt: skip


def _admm_follower(scenario: Scenario, index: int, agent: LocomotionAgent | None = None) -> ADMMFollower:
    tm, model, walks = timing(scenario), network_model(scenario), team(scenario)
    starts, settings = walks.starts(), scenario.admm()
    bars = team_bars(model, starts)[index - 1]
    lip = (scenario.lip.mass, scenario.lip.height, scenario.lip.g)
    n_force = len(bars) if bar_forces_in_plan(scenario) else 0
    qp = LocalLIPQP(walks.agents[index - 1], scenario.mpc.settings(), n_force, *lip)
    node = ADMMNode(index - 1, qp, bars, settings)
    lengths = np.linalg.norm(model.edges(starts), axis=1)
    hosted = [EdgeConsensus(k, a, b, starts[a], starts[b], lengths[k], node.qp.horizon, settings)
              for k, (a, b) in enumerate(model.graph) if a == index - 1]  # fmt: skip
    return ADMMFollower(index, scenario.n_agents, tm.ticks_per_sample, tm.samples_per_domain, tm.total_samples,
                        scenario.plan_lead_ms(), tm.dt, node, hosted, settings.iterations,
                        scenario.agents[index - 1].start, scenario.lip.g / scenario.lip.height,
                        book=agent.book if agent is not None else None,
                        event_samples=settings.event_samples)  # fmt: skip


def _follower(scenario: Scenario, index: int, agent: LocomotionAgent | None = None) -> PlanFollower:
    events = make_event_planner(scenario) if scenario.deployment == "homogeneous" else None
    book = agent.book if agent is not None else None
    return PlanFollower(index, scenario.n_agents, timing(scenario).ticks_per_sample, scenario.comms.com_period_ms,
                        events, book)  # fmt: skip


def _pybullet_world_role(scenario: Scenario, subs: list[str]) -> Role:
    from coloco.simhost.pybullet_world import PyBulletWorld
    from coloco.simhost.pybullet_world_role import PyBulletWorldRole

    full, desc = full_order(scenario)
    return PyBulletWorldRole(PyBulletWorld(world_config(full, desc)), timing(full), subs)


def _wbc_agent_role(scenario: Scenario, index: int, subs: list[str]) -> Role:
    from coloco.agents.wbc_agent_role import WBCAgentRole

    full, desc = full_order(scenario)
    agent = agent_controller(full, desc, index - 1, behind_bus=True)
    make = {"distributed": _neighbour_follower, "admm": _admm_follower}.get(full.deployment, _follower)
    return WBCAgentRole(make(full, index, agent), agent, subs)
