# SPDX-License-Identifier: Apache-2.0
"""The full-order closed loop in one process: N 22-DOF agents in PyBullet, bars, payloads, terrain.

At every domain start (every n_g T_s = 0.32 s) the planner — the supervisory MPC over the
interconnected LIP network, or the individual baseline; one per agent in the homogeneous
deployment — plans from the measured reduced-order state: each agent's COM x-y position and
velocity from its own kinematic model (payloads and bars are unknown to every controller), the
velocities projected onto the links. The plan goes straight into each agent's plan book. Then, per
1 ms tick, every agent runs the same per-robot step as the bus agents
(:meth:`~coloco.agents.agent.LocomotionAgent.tick`: references from the newest plan covering the
domain, the QP (19)) and the world applies its torques and steps. This is the paper's idealised
loop: no communication delay, the torques act at once (no one-tick prediction). A domain no plan
covers (the first event failed) is walked holding the measured COM, as on the bus.

``deployment: distributed``: no supervisor; every ``mpc.distributed_event_samples`` samples (in full order by
default once per domain, at the domain start) each agent solves its own local QP from its own measured COM state and
the predictions its neighbours sent at the previous event (:class:`~coloco.supervisor.delayed_events.DelayedEvents`
over :class:`~coloco.supervisor.distributed.DelayedTeam`: the one-step delay is the protocol's, the links are
ideal); each agent's references come from its own prediction made at its domain start, as on the bus.

Footholds: the team's walks use the robot's nominal stance
(:func:`coloco.deploy.assemble.robot_foot_layout`).

Success: no agent fell and every agent's final COM x-y is within ``tolerance_m`` (5 cm) of its
target (the centre of its stop-domain footholds). The final COM is the robot's own (payload and
estimated end-effector load excluded), as the bus runs measure it (:mod:`coloco.deploy.records.log_record`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from coloco.agents.agent import LocomotionAgent, MeasuredCom
from coloco.agents.plan_follower import com_report_due
from coloco.deploy.assemble import (
    agent_controller,
    delayed_events,
    full_order,
    make_event_planner,
    team,
    timing,
    world_config,
)
from coloco.deploy.config.scenario import Scenario
from coloco.deploy.records.coupling import coupling_metrics
from coloco.simhost.falls import FallWatch
from coloco.simhost.pybullet_world import PyBulletWorld
from coloco.stats import summary_stats
from coloco.supervisor.delayed_events import DelayedEvents
from coloco.supervisor.event_planner import EventPlanner, EventRecord, summarize_events
from coloco.supervisor.mpc import Plan

Array = NDArray[np.float64]

#: Joint groups of the summary's peak torques, canonical joint indices.
JOINT_GROUPS: dict[str, tuple[int, ...]] = {
    "hip_roll": (0, 3, 6, 9),
    "hip_pitch": (1, 4, 7, 10),
    "knee": (2, 5, 8, 11),
    "arm": (12, 13, 14, 15),
}
#: Default success tolerance on the final COM x-y error (m).
TOLERANCE_M = 0.05


class ControllerTick(Protocol):
    """What one controller tick reports (:class:`~coloco.agents.wbc.TickDiagnostics`, or its logged
    :class:`~coloco.bus.protocol.AgentDiagnostics`)."""

    y: Array
    forces: Array
    delta_norm: float
    tick_ms: float
    solve_ms: float
    model_ms: float
    iterations: int
    fallback: bool


@dataclass
class FullOrderRecord:
    """Per-tick record of a full-order run, arrays (ticks, N, …); SI units, world frame.

    ``y`` uses the task-row layout of :mod:`coloco.agents.dynamics` (22 rows; stance-foot rows 0).
    Only the first ``ticks`` rows are filled.
    """

    dt: float
    t: Array
    com: Array  # (T, N, 3) measured model COM
    com_ref: Array  # (T, N, 3) desired COM h_d
    y: Array  # (T, N, 22)
    tau: Array  # (T, N, 16)
    forces: Array  # (T, N, 4, 3) QP contact forces
    delta_norm: Array  # (T, N)
    tick_ms: Array  # (T, N)
    solve_ms: Array  # (T, N)
    model_ms: Array  # (T, N) Pinocchio part of tick_ms
    world_ms: Array  # (T,) world step + state reads of all robots
    iterations: Array  # (T, N)
    fallback: NDArray[np.bool_]  # (T, N)
    bar_forces: Array  # (T, n_bars, 2, 3) forces of each bar on its two end effectors
    ticks: int = 0
    events: list[EventRecord] = field(default_factory=list)
    #: Per event (a domain start; every distributed event): the measured network state x (4N,) (before
    #: :meth:`InterconnectedLIP.project_velocities`) and the leader's (or agent 0's, or the distributed team's)
    #: plan, if that event was solved.
    measured_states: list[Array] = field(default_factory=list)
    plans: list[Plan | None] = field(default_factory=list)
    outcome: str = "completed"

    @classmethod
    def allocate(cls, n_ticks: int, n_agents: int, n_bars: int, dt: float) -> FullOrderRecord:
        T, N = n_ticks, n_agents
        return cls(
            dt=dt, t=np.zeros(T), com=np.zeros((T, N, 3)), com_ref=np.zeros((T, N, 3)), y=np.zeros((T, N, 22)),
            tau=np.zeros((T, N, 16)), forces=np.zeros((T, N, 4, 3)), delta_norm=np.zeros((T, N)),
            tick_ms=np.zeros((T, N)), solve_ms=np.zeros((T, N)), model_ms=np.zeros((T, N)), world_ms=np.zeros(T),
            iterations=np.zeros((T, N), dtype=np.int32),
            fallback=np.zeros((T, N), dtype=bool), bar_forces=np.zeros((T, n_bars, 2, 3)),
        )  # fmt: skip

    def store(self, tick: int, i: int, d: ControllerTick, com: Array, com_ref: Array) -> None:
        """Agent ``i``'s controller tick ``d`` at ``tick``, with its measured and desired COM (3,) m."""
        self.com[tick, i] = com
        self.com_ref[tick, i] = com_ref
        self.y[tick, i, : len(d.y)] = d.y
        self.forces[tick, i] = np.asarray(d.forces).reshape(4, 3)
        self.delta_norm[tick, i] = d.delta_norm
        self.tick_ms[tick, i] = d.tick_ms
        self.solve_ms[tick, i] = d.solve_ms
        self.model_ms[tick, i] = d.model_ms
        self.iterations[tick, i] = d.iterations
        self.fallback[tick, i] = d.fallback

    def trimmed(self) -> FullOrderRecord:
        """A copy holding only the filled ticks."""
        n = self.ticks
        arrays = {f.name: getattr(self, f.name)[:n] for f in dataclasses.fields(self)
                  if isinstance(getattr(self, f.name), np.ndarray)}  # fmt: skip
        return dataclasses.replace(self, **arrays)


@dataclass(frozen=True)
class LoopTiming:
    """When the one-process loop's controllers see their inputs and when their torques act.

    The default is the paper's idealised loop: each planning event plans from the COM states measured at
    the domain start (age 0, no lead), the plan is in every agent's book before its tick, and each tick's
    torques act over that same tick. :data:`BUS_TIMING` sets both flags and reproduces what ``coloco launch``
    does over ideal links (docs/COSIM.md, "Full-order world"), message for message:

    Attributes:
        actuation_delay: the onboard link's tick: an agent's first state is the world's state of tick 1
            (it does not tick at tick 0), the torques it computes from the state of tick k act over
            [k + 1, k + 2] (the world holds zero torques over ticks 0 and 1), and it controls the state
            predicted one tick ahead.
        bus_planning: the planners hear the agents' COM reports, sent every ``comms.com_period_ms`` at the
            ticks before the period boundaries, one tick after they were sent; they plan with the scenario's
            ``comms`` (lead and prediction of the stale states); a leader's plan reaches the agents one tick
            after its event (the homogeneous agent's own plan at once, its state of the event tick fresh).
    """

    actuation_delay: bool = False
    bus_planning: bool = False


#: The paper's idealised loop (``coloco full``).
IDEAL_TIMING = LoopTiming()
#: The timing of ``coloco launch`` over ideal links.
BUS_TIMING = LoopTiming(actuation_delay=True, bus_planning=True)
#: Why this loop refuses ``deployment: admm`` (``coloco full`` says it in one line).
NO_ADMM_TEAM = ("coloco full has no ADMM team (its iterations run over the agent <-> agent links, ticks apart): "
                "run it with coloco launch (--in-process for one process)")


@dataclass
class FullOrderResult:
    """A full-order run: the scenario actually simulated, its record and summary."""

    scenario: Scenario
    record: FullOrderRecord
    summary: dict[str, Any]


def run_fullorder(
    scenario: Scenario,
    *,
    domains: int | None = None,
    tolerance_m: float = TOLERANCE_M,
    fall_check_ticks: int = 10,
    progress: Callable[[int, int], None] | None = None,
    observe: Callable[[PyBulletWorld, int], None] | None = None,
    loop: LoopTiming = IDEAL_TIMING,
) -> FullOrderResult:
    """Simulate ``scenario`` in PyBullet (its ``domains`` plus ``settle_domains``, or only the first
    ``domains`` if given) and summarise; ``progress(done, total)`` after each domain, ``observe(world, tick)``
    after each world step (for tests that read the world); ``loop``: the idealised loop's timing, or the
    bus's (:class:`LoopTiming`)."""
    scenario, desc = full_order(scenario)
    n = scenario.n_agents
    tm = timing(scenario)
    world = PyBulletWorld(world_config(scenario, desc))
    try:
        n_domains = tm.domains if domains is None else min(domains, tm.domains)
        n_ticks = n_domains * tm.ticks_per_domain
        agents = [agent_controller(scenario, desc, i, behind_bus=loop.actuation_delay) for i in range(n)]
        homogeneous = scenario.deployment == "homogeneous"
        # The idealised loop plans at the domain starts from states measured there (no lead, age 0); the
        # distributed agents plan every distributed_event_samples() samples, each from its own state.
        planners: list[EventPlanner | DelayedEvents]
        if scenario.deployment == "admm":
            raise ValueError(f"deployment: admm: {NO_ADMM_TEAM}")
        if scenario.deployment == "distributed":
            if loop.bus_planning:
                raise ValueError("the bus's planning timing (--loop bus) is built for the leader and homogeneous "
                                 "deployments; run the distributed one through coloco launch")  # fmt: skip
            planners = [delayed_events(scenario)]
        else:
            lead = None if loop.bus_planning else 0
            planners = [make_event_planner(scenario, lead_ms=lead) for _ in range(n if homogeneous else 1)]
        record = FullOrderRecord.allocate(n_ticks, n, len(world.bars), tm.dt)
        falls = FallWatch(world, fall_check_ticks)
        wall0 = time.perf_counter()
        states = [world.state(i) for i in range(n)]
        held = np.zeros((n, len(desc.joint_names)))  # behind the onboard link: the torques acting this tick
        bus = _BusPlanning(planners, agents, homogeneous, scenario.comms.com_period_ms) if loop.bus_planning else None
        for tick in range(n_ticks):
            t = tick * tm.dt
            if bus is not None:
                bus.before_agents(tick, t, states, record, fresh=not loop.actuation_delay or tick > 0)
            elif planners[0].is_event(tick):
                com = [agents[i].measure(*states[i]) for i in range(n)]
                record.measured_states.append(np.concatenate([np.concatenate([c.position for c in com]),
                                                              np.concatenate([c.velocity for c in com])]))
                solved = [_plan(planner, tick, t, com) for planner in planners]
                for p, plan in enumerate(solved):
                    for agent in agents if not homogeneous else [agents[p]]:
                        if plan is not None:
                            agent.book.hold(plan.sample, plan.states, plan.cops)
                record.plans.append(solved[0])
            for i, agent in enumerate(agents):
                if loop.actuation_delay and tick == 0:  # the world's first state reaches the agent at tick 1
                    world.apply_torques(i, held[i])
                    continue
                report = bus.report_due(tick) if bus is not None else False
                com_now = agent.measure(*states[i]) if report else None
                diag = agent.tick(tick, *states[i], t)
                if loop.actuation_delay:
                    world.apply_torques(i, held[i])
                    held[i] = diag.tau
                else:
                    world.apply_torques(i, diag.tau)
                record.store(tick, i, diag, agent.dynamics.com, agent.reference.position[:3])  # type: ignore[union-attr]
                record.tau[tick, i] = diag.tau
                if bus is not None and com_now is not None:
                    bus.report(i, t, com_now)
            t_world = time.perf_counter()
            world.step()
            states = [world.state(i) for i in range(n)]
            record.world_ms[tick] = (time.perf_counter() - t_world) * 1e3
            record.t[tick] = t
            if world.bars:
                record.bar_forces[tick] = world.bar_forces()
            record.ticks = tick + 1
            if observe is not None:
                observe(world, tick + 1)
            fell = falls.after_tick(tick + 1)
            if (tick + 1) % tm.ticks_per_domain == 0 and progress is not None:
                progress((tick + 1) // tm.ticks_per_domain, n_domains)
            if fell:
                record.outcome = falls.outcome((tick + 1) * tm.dt)
                break
        if loop.actuation_delay and record.ticks > 1:  # tick 0 holds the first tracked COM, as the log's record
            record.com[0], record.com_ref[0] = record.com[1], record.com_ref[1]
        record.events = [e for per_domain in zip(*(p.events for p in planners), strict=True) for e in per_domain]
        wall = time.perf_counter() - wall0
        final = np.array([agents[i].measure(*states[i], with_load=False).position for i in range(n)])
        saturation = [world.saturation_counts(i) for i in range(n)]
        summary = summarize(scenario, record, team(scenario).targets(), final, falls.fell, wall, tolerance_m,
                            n_domains, saturation, [a.qp_failures for a in agents],
                            summarize_events(record.events))  # fmt: skip
        return FullOrderResult(scenario, record.trimmed(), summary)
    finally:
        world.close()


class _BusPlanning:
    """The planners' side of :attr:`LoopTiming.bus_planning`: COM reports heard a tick after they were sent,
    a leader's plans delivered a tick after they were solved (what the bus does over ideal links)."""

    def __init__(self, planners: list[EventPlanner], agents: list[LocomotionAgent], homogeneous: bool,
                 com_period: int):  # fmt: skip
        self.planners, self.agents, self.homogeneous, self.com_period = planners, agents, homogeneous, com_period
        self._reports: list[tuple[int, float, MeasuredCom]] = []  # sent this tick, heard the next
        self._plans: list[Plan] = []  # the leader's, sent this tick, delivered the next

    def report_due(self, tick: int) -> bool:
        """Is a COM report due at this tick (the agents' rule, :func:`~coloco.agents.plan_follower.com_report_due`)?"""
        return com_report_due(tick, self.com_period)

    def report(self, i: int, t: float, com: MeasuredCom) -> None:
        """Agent ``i``'s COM report of time ``t`` (s), heard from the next tick on."""
        self._reports.append((i, t, com))

    def before_agents(self, tick: int, t: float, states: list[tuple[Array, Array]], record: FullOrderRecord,
                      fresh: bool) -> None:  # fmt: skip
        """Tick ``tick``'s deliveries and planning events, before the agents' ticks; ``fresh``: the agents
        hold a state of this tick (not so at tick 0 behind the onboard link)."""
        for plan in self._plans:
            for agent in self.agents:
                agent.book.hold(plan.sample, plan.states, plan.cops)
        self._plans = []
        for i, t_sent, com in self._reports:
            for p, planner in enumerate(self.planners):
                if not self.homogeneous or p != i:
                    planner.observe(i, t_sent, com.position, com.velocity)
        self._reports = []
        if self.homogeneous and fresh:  # each agent's own state of this tick, before its own event
            for p, planner in enumerate(self.planners):
                own = self.agents[p].measure(*states[p])
                planner.observe(p, t, own.position, own.velocity)
        if not self.planners[0].is_event(tick):
            return
        solved = [planner.plan(tick) for planner in self.planners]
        held = self.planners[0]
        record.measured_states.append(np.concatenate([held.com.ravel(), held.com_vel.ravel()]))
        record.plans.append(solved[0])
        for p, plan in enumerate(solved):
            if plan is not None and self.homogeneous:
                self.agents[p].book.hold(plan.sample, plan.states, plan.cops)
            elif plan is not None:
                self._plans.append(plan)


def _plan(planner: EventPlanner | DelayedEvents, tick: int, t: float, com: list[MeasuredCom]) -> Plan | None:
    """``planner``'s plan at event ``tick`` from the COM states measured at time ``t`` (s), or None if
    its QP failed (recorded in its events)."""
    for i, c in enumerate(com):
        planner.observe(i, t, c.position, c.velocity)
    return planner.plan(tick)


def summarize(scenario: Scenario, record: FullOrderRecord, targets: Array, final: Array, fell: list[str | None],
              wall_s: float, tolerance_m: float, n_domains: int, saturation: list[NDArray[np.int64]],
              qp_failures: list[int], planner: dict[str, Any]) -> dict[str, Any]:  # fmt: skip
    """The run's figures (see :func:`run_fullorder`); lengths in m, torques in N·m, times in ms/s.
    ``planner``: the planners' events as :func:`~coloco.supervisor.event_planner.summarize_events` gives them."""
    n = record.ticks
    errors = np.linalg.norm(final - targets, axis=1)
    fell_flags = [r is not None for r in fell]
    walked_all = n_domains == scenario.domains + scenario.settle_domains
    tau = np.abs(record.tau[:n])
    peak = {name: float(tau[:, :, list(idx)].max()) if n else 0.0 for name, idx in JOINT_GROUPS.items()}
    com_err = np.linalg.norm(record.y[:n, :, :3], axis=2) if n else np.zeros((1, scenario.n_agents))
    progress = np.linalg.norm(final - record.com[0, :, :2], axis=1) if n else np.zeros(scenario.n_agents)
    bar_force = np.linalg.norm(record.bar_forces[:n], axis=-1)
    sim_s = n * record.dt
    return {
        "scenario": scenario.name,
        "n_agents": scenario.n_agents,
        "controller": scenario.controller,
        "deployment": scenario.deployment,
        "domains": n_domains,
        "outcome": record.outcome,
        "success": bool(walked_all and not any(fell_flags) and np.all(errors <= tolerance_m)),
        "tolerance_m": tolerance_m,
        "fell": fell_flags,
        "fall_reasons": [r or "" for r in fell],
        "targets_m": targets.tolist(),
        "final_com_m": final.tolist(),
        "final_error_m": errors.tolist(),
        "progress_m": progress.tolist(),
        "peak_torque_nm": peak,
        "torque_limits_nm": {"leg": scenario.robot.gear_ratio * scenario.robot.motor_torque_limit},
        "saturated_joint_ticks": [int(s.sum()) for s in saturation],
        "peak_delta_norm": float(np.nanmax(record.delta_norm[:n])) if n else 0.0,
        "median_delta_norm": float(np.nanmedian(record.delta_norm[:n])) if n else 0.0,
        "com_rms_error_m": np.sqrt(np.mean(com_err**2, axis=0)).tolist(),
        "com_max_error_m": com_err.max(axis=0).tolist(),
        "peak_bar_force_n": float(bar_force.max()) if bar_force.size else 0.0,
        **coupling_metrics(record.com[:n], record.bar_forces[:n], scenario.edges()),
        "agent_tick_ms": summary_stats(record.tick_ms[:n]),
        "qp_solve_ms": summary_stats(record.solve_ms[:n]),
        "model_ms": summary_stats(record.model_ms[:n]),
        "world_step_ms": summary_stats(record.world_ms[:n]),
        "event_ms": planner["event_ms"],
        "plan_failures": planner["qp_failures"],
        "qp_failures": int(sum(qp_failures)),
        "sim_s": sim_s,
        "wall_s": wall_s,
        "rtf": sim_s / wall_s if wall_s > 0 else float("nan"),
    }
