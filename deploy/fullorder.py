# SPDX-License-Identifier: Apache-2.0
"""The full-order closed loop in one process: N 22-DOF agents in PyBullet, bars, payloads, terrain.

Per 1 ms tick every agent's :class:`~coloco.agents.agent.LocomotionAgent` reads its own state,
solves its QP (19) and applies its torques; then the world steps. At every domain start
(every n_g T_s = 0.32 s) the planner — the supervisory MPC over the interconnected LIP
network, or the individual baseline — plans from the measured reduced-order state: each
agent's COM x-y position and velocity from its own kinematic model (payloads and bars are
unknown to every controller). Each agent then rebuilds its references from its part of the plan
(:mod:`coloco.agents.references`). This is the paper's idealised loop (no communication delay).

Footholds: the team's walks use a :class:`~coloco.models.gait.FootLayout` derived from the
robot's nominal stance (:func:`robot_foot_layout`: the mean |x| and |y| of the foot-sphere centres
relative to the COM, 0.340 × 0.1925 m for the default agent), not the reduced-order default
0.30 × 0.15 m, so the footholds are where the robot's feet actually stand. The default agent's
COM sits 0.45 mm ahead of the centre of its feet; the layout is symmetric, so the first
footholds are 0.45 mm off the initial feet (negligible).

Success: no agent fell and every agent's final COM x-y is within ``tolerance_m`` (5 cm) of its
target (the centre of its stop-domain footholds). The final COM is the robot's own (payload and
estimated end-effector load excluded), as the bus runs measure it (:mod:`coloco.deploy.log_record`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from coloco.agents.agent import LocomotionAgent
from coloco.agents.references import ReferenceSettings
from coloco.agents.wbc import WbcGains, WbcSettings
from coloco.deploy.scenario import FeetSpec, Scenario
from coloco.models.gait import FootLayout
from coloco.models.robot import RobotDescription, RobotParams
from coloco.simhost.pybullet_world import PyBulletWorld, WorldConfig
from coloco.simhost.terrain import TerrainConfig
from coloco.stats import summary_stats
from coloco.supervisor.mpc import Plan, PlanningError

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


def world_config(scenario: Scenario, description: RobotDescription) -> WorldConfig:
    """The PyBullet world of ``scenario``: torso origins placed so that each COM starts at its start."""
    torso = description.nominal_offsets[description.torso_frame][:2]
    starts = tuple((a.start[0] + float(torso[0]), a.start[1] + float(torso[1])) for a in scenario.agents)
    payloads = tuple(a.payload_kg for a in scenario.agents)
    t = scenario.terrain
    seed = t.seed if t.seed is not None else scenario.seed
    terrain = TerrainConfig(kind=t.kind, cell_length=t.cell_m, heights=tuple(h / 100.0 for h in t.heights_cm),
                            seed=seed, start_x=t.start_x, length=t.length_m)  # fmt: skip
    return WorldConfig(starts=starts, payloads=payloads if any(payloads) else (), bars=scenario.bars.enabled,
                       bar_mass=scenario.bars.mass_kg, terrain=terrain, foot_friction=scenario.robot.foot_friction,
                       params=description.params)  # fmt: skip


def controller_parts(scenario: Scenario) -> tuple[WbcGains, WbcSettings, ReferenceSettings]:
    """Gains, QP settings and reference settings of the scenario's ``wbc`` section."""
    w = scenario.wbc
    gains = WbcGains(w.com, w.torso, w.end_effector, w.wrist, w.swing_foot)
    settings = WbcSettings(defect_weight=w.defect_weight, friction=scenario.mpc.friction,
                           min_normal_force=w.min_normal_force, ee_relative_to_com=w.ee_relative_to_com,
                           load_filter_time=w.load_filter_time_s, load_com_shift=w.load_com_shift,
                           load_in_qp=w.load_in_qp)  # fmt: skip
    refs = ReferenceSettings(swing_apex=w.swing_apex_m, touchdown_offset=w.touchdown_offset_m,
                             com_height=scenario.lip.height)  # fmt: skip
    return gains, settings, refs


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
    events: list[dict[str, Any]] = field(default_factory=list)
    #: Per domain: the measured network state x (4N,) (before :meth:`InterconnectedLIP.project_velocities`)
    #: and the leader's (or agent 0's) plan, if that event was solved.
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


@dataclass
class FullOrderResult:
    """A full-order run: the scenario actually simulated, its record and summary."""

    scenario: Scenario
    record: FullOrderRecord
    summary: dict[str, Any]


def _plan_samples(plan: Plan, i: int, n: int, k: int, n_g: int, T_s: float) -> tuple[Array, Array, Array]:
    """Agent ``i``'s planned COM samples covering samples k … k + n_g: times from sample k (s), x-y, velocities.

    A plan made at an earlier event (the current one failed) is read from its sample k on; samples
    it does not cover hold its last state with zero velocity.
    """
    j = np.clip(np.arange(k, k + n_g + 1) - plan.sample, 0, plan.horizon)
    states = plan.states[j]
    pos = states[:, 2 * i : 2 * i + 2]
    vel = states[:, 2 * n + 2 * i : 2 * n + 2 * i + 2].copy()
    vel[np.arange(k, k + n_g + 1) - plan.sample > plan.horizon] = 0.0
    return np.arange(n_g + 1) * T_s, pos, vel


def run_fullorder(
    scenario: Scenario,
    *,
    domains: int | None = None,
    tolerance_m: float = TOLERANCE_M,
    fall_check_ticks: int = 10,
    progress: Callable[[int, int], None] | None = None,
) -> FullOrderResult:
    """Simulate ``scenario`` in PyBullet (its ``domains`` plus ``settle_domains``, or only the first
    ``domains`` if given) and summarise; ``progress(done, total)`` after each domain."""
    desc = RobotDescription(robot_params(scenario))
    scenario = fullorder_scenario(scenario, desc)
    team = scenario.team()
    n = scenario.n_agents
    n_g, T_s = scenario.gait.samples_per_domain, scenario.gait.sample_time
    world = PyBulletWorld(world_config(scenario, desc))
    try:
        dt = world.config.time_step
        ticks_per_domain = round(n_g * T_s / dt)
        total_domains = scenario.domains + scenario.settle_domains
        n_domains = total_domains if domains is None else min(domains, total_domains)
        gains, settings, ref_settings = controller_parts(scenario)
        agents = [LocomotionAgent(i, team.agents[i], desc, gains, settings, ref_settings) for i in range(n)]
        homogeneous = scenario.deployment == "homogeneous"
        planners = [scenario.planner() for _ in range(n if homogeneous else 1)]
        plans: list[Plan | None] = [None] * len(planners)
        network = planners[0].model if scenario.controller == "supervisory" else None
        record = FullOrderRecord.allocate(n_domains * ticks_per_domain, n, len(world.bars), dt)
        fell: list[str | None] = [None] * n
        u_prev: Array | None = None
        wall0 = time.perf_counter()
        states = [world.state(i) for i in range(n)]
        tick = 0
        for d in range(1, n_domains + 1):
            k = (d - 1) * n_g
            t0 = tick * dt
            com = [agents[i].measure(*states[i]) for i in range(n)]
            x = np.concatenate([np.concatenate([c.position for c in com]), np.concatenate([c.velocity for c in com])])
            if u_prev is None:
                u_prev = x[: 2 * n].copy()
            record.measured_states.append(x)
            x_plan = x if network is None else network.project_velocities(x)
            for p, planner in enumerate(planners):
                try:
                    plans[p] = planner.solve(k, x_plan, u_prev)
                    record.events.append({"domain": d, "sample": k, "planner": p, "status": "solved",
                                          "event_ms": plans[p].event_ms, "solve_ms": plans[p].solve_ms})  # fmt: skip
                except PlanningError as exc:
                    record.events.append({"domain": d, "sample": k, "planner": p, "status": exc.status,
                                          "event_ms": float("nan"), "solve_ms": float("nan")})  # fmt: skip
            record.plans.append(plans[0] if plans[0] is not None and plans[0].sample == k else None)
            for i, agent in enumerate(agents):
                plan = plans[i if homogeneous else 0]
                if plan is None:
                    raise RuntimeError(f"domain {d}: no plan available (the first supervisory MPC event failed)")
                times, pos, vel = _plan_samples(plan, i, n, k, n_g, T_s)
                pos, vel = pos.copy(), vel.copy()
                pos[0], vel[0] = com[i].position, com[i].velocity  # continuity with the measured COM
                agent.start_domain(d, t0, times, pos, vel, *states[i])
            for _ in range(ticks_per_domain):
                t = tick * dt
                for i, agent in enumerate(agents):
                    q, v = states[i]
                    diag = agent.step(q, v, t)
                    world.apply_torques(i, diag.tau)
                    record.store(tick, i, diag, agent.dynamics.com, agent.reference.position[:3])  # type: ignore[union-attr]
                    record.tau[tick, i] = diag.tau
                t_world = time.perf_counter()
                world.step()
                states = [world.state(i) for i in range(n)]
                record.world_ms[tick] = (time.perf_counter() - t_world) * 1e3
                record.t[tick] = t
                if world.bars:
                    record.bar_forces[tick] = world.bar_forces()
                tick += 1
                record.ticks = tick
                if tick % fall_check_ticks == 0:
                    for i in range(n):
                        fell[i] = fell[i] or world.fall_reason(i)
                    if any(fell):
                        break
            # COPs of the last sample of this domain: the linearisation point of the next event.
            last = plans[0]
            if last is not None:
                j = min(max(k + n_g - 1 - last.sample, 0), last.horizon - 1)
                u_prev = last.cops[j].copy()
            if progress is not None:
                progress(d, n_domains)
            if any(fell):
                who = ", ".join(f"agent {i}: {r}" for i, r in enumerate(fell) if r)
                record.outcome = f"fell at t = {tick * dt:.3f} s ({who})"
                break
        wall = time.perf_counter() - wall0
        final = np.array([agents[i].measure(*states[i], with_load=False).position for i in range(n)])
        saturation = [world.saturation_counts(i) for i in range(n)]
        summary = summarize(scenario, record, team.targets(), final, fell, wall, tolerance_m, n_domains, saturation,
                            [a.qp_failures for a in agents])  # fmt: skip
        return FullOrderResult(scenario, record.trimmed(), summary)
    finally:
        world.close()


def summarize(scenario: Scenario, record: FullOrderRecord, targets: Array, final: Array, fell: list[str | None],
              wall_s: float, tolerance_m: float, n_domains: int, saturation: list[NDArray[np.int64]],
              qp_failures: list[int]) -> dict[str, Any]:  # fmt: skip
    """The run's figures (see :func:`run_fullorder`); lengths in m, torques in N·m, times in ms/s."""
    n = record.ticks
    errors = np.linalg.norm(final - targets, axis=1)
    fell_flags = [r is not None for r in fell]
    walked_all = n_domains == scenario.domains + scenario.settle_domains
    tau = np.abs(record.tau[:n])
    peak = {name: float(tau[:, :, list(idx)].max()) if n else 0.0 for name, idx in JOINT_GROUPS.items()}
    com_err = np.linalg.norm(record.y[:n, :, :3], axis=2) if n else np.zeros((1, scenario.n_agents))
    progress = np.linalg.norm(final - record.com[0, :, :2], axis=1) if n else np.zeros(scenario.n_agents)
    bar_force = np.linalg.norm(record.bar_forces[:n], axis=-1)
    events = record.events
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
        "agent_tick_ms": summary_stats(record.tick_ms[:n]),
        "qp_solve_ms": summary_stats(record.solve_ms[:n]),
        "model_ms": summary_stats(record.model_ms[:n]),
        "world_step_ms": summary_stats(record.world_ms[:n]),
        "event_ms": summary_stats([e["event_ms"] for e in events]),
        "plan_failures": sum(e["status"] != "solved" for e in events),
        "qp_failures": int(sum(qp_failures)),
        "sim_s": sim_s,
        "wall_s": wall_s,
        "rtf": sim_s / wall_s if wall_s > 0 else float("nan"),
    }
