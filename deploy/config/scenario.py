# SPDX-License-Identifier: Apache-2.0
"""Scenario files: what a run simulates, as validated frozen dataclasses.

A scenario names the agents (start COM positions, optional per-agent step, gait phase and
yaw), the step per trot step, the number of domains and, optionally, every model and planner
parameter; everything not given takes the paper's value (or the documented coloco default
where the paper's diverges, docs/SUPERVISOR.md). docs/SCENARIOS.md lists every key.

Example (the paper's N = 3 reduced-order scenario)::

    name: paper-n3
    agents:
      - {start: [0.2, 1.0]}
      - {start: [0.0, 0.0]}
      - {start: [-0.5, -1.0]}
    step: [0.03, 0.0]     # step length per trot step, m
    domains: 20           # m_d
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from coloco.agents.controller_settings import FollowSettings, LatePlan
from coloco.deploy.config.schema import build, load_yaml, require
from coloco.deploy.config.world_spec import BarSpec, RobotSpec, TerrainSpec, WbcSpec
from coloco.errors import ConfigError
from coloco.models.gait import AgentGait, FootLayout, GaitSchedule
from coloco.models.lip import PAPER_LIP, Edge, path_graph, validate_graph
from coloco.supervisor.planner_settings import (
    AGREEMENT_WEIGHT,
    AGREEMENT_WEIGHT_WITHOUT_FORCES,
    DUAL_CARRY_FULL_ORDER,
    EVENT_SAMPLES,
    ADMMSettings,
    EventSettings,
    MPCSettings,
    PredictModel,
)

Vec2 = tuple[float, float]


@dataclass(frozen=True)
class TurnSpec:
    """A direction change: the trot steps landing in domain ``domain`` or later use ``step`` (x, y) m, world."""

    domain: int
    step: Vec2


@dataclass(frozen=True)
class AgentSpec:
    """One agent: start COM (x, y) in m (world), optional own step (m) and turns, phase (0 / 1), yaw (rad)."""

    start: Vec2
    step: Vec2 | None = None
    turns: tuple[TurnSpec, ...] | None = None
    phase: int = GaitSchedule.phase
    yaw: float = AgentGait.yaw
    payload_kg: float = 0.0

    def validate(self, file: str, path: str) -> None:
        require(self.phase in (0, 1), file, f"{path}.phase", f"must be 0 or 1, got {self.phase}")
        require(self.payload_kg >= 0, file, f"{path}.payload_kg", f"must be ≥ 0, got {self.payload_kg}")


@dataclass(frozen=True)
class LipSpec:
    """Reduced-order model: agent mass (kg), COM height ℓ (m), gravity (m/s²)."""

    mass: float = PAPER_LIP.mass
    height: float = PAPER_LIP.height
    g: float = PAPER_LIP.g

    def validate(self, file: str, path: str) -> None:
        for name in ("mass", "height", "g"):
            v = getattr(self, name)
            require(v > 0, file, f"{path}.{name}" if path else name, f"must be positive, got {v}")


@dataclass(frozen=True)
class GaitSpec:
    """Timing: sample time T_s (s) and samples per domain n_g."""

    sample_time: float = GaitSchedule.sample_time
    samples_per_domain: int = GaitSchedule.samples_per_domain

    def validate(self, file: str, path: str) -> None:
        require(self.sample_time > 0, file, f"{path}.sample_time", f"must be positive, got {self.sample_time}")
        require(self.samples_per_domain >= 1, file, f"{path}.samples_per_domain",
                f"must be ≥ 1, got {self.samples_per_domain}")  # fmt: skip
        ticks = self.sample_time * 1000.0
        require(abs(ticks - round(ticks)) < 1e-9, file, f"{path}.sample_time",
                f"must be a whole number of 1 ms ticks, got {self.sample_time}")  # fmt: skip


@dataclass(frozen=True)
class FeetSpec:
    """Nominal foot layout around the COM: half length and half width (m), heading frame."""

    half_length: float = FootLayout.half_length
    half_width: float = FootLayout.half_width

    def validate(self, file: str, path: str) -> None:
        for name in ("half_length", "half_width"):
            v = getattr(self, name)
            require(0 < v <= 1.0, file, f"{path}.{name}", f"must be in (0, 1] m, got {v}")


@dataclass(frozen=True)
class MPCSpec:
    """Supervisory MPC settings: :class:`coloco.supervisor.mpc.MPCSettings` (which holds the defaults) and
    the planner network's link hold."""

    horizon_domains: int = MPCSettings.horizon_domains
    state_weight: float = MPCSettings.state_weight
    terminal_weight: float = MPCSettings.terminal_weight
    input_weight: float = MPCSettings.input_weight
    friction: float = MPCSettings.friction
    discretization: Literal["euler", "rk4", "zoh"] = MPCSettings.discretization
    substeps: int = MPCSettings.substeps
    #: The supervisory QP's stages: ``dense`` (λ eliminated) or ``banded`` (λ as stage variables; docs/SUPERVISOR.md).
    formulation: Literal["dense", "banded"] = MPCSettings.formulation
    #: ω_h (rad/s) of the planner's link hold: its network pulls each link back to its length at the
    #: start (InterconnectedLIP ``link_hold``; docs/EQUATIONS.md). 0 = the paper's network.
    link_hold: float = 0.0
    #: ρ (1/m²) of the distributed deployment's agreement term on the shared bars; None: the world's default
    #: (:meth:`Scenario.agreement_weight`: :data:`coloco.supervisor.planner_settings.AGREEMENT_WEIGHT` where the
    #: agents plan with their bar forces, ``AGREEMENT_WEIGHT_WITHOUT_FORCES`` in full order; docs/SUPERVISOR.md).
    agreement_weight: float | None = None
    #: Samples between two events of the distributed deployment's agents (1: every sample; ``samples_per_domain``:
    #: once per domain as the centralised MPC, which diverges on coupled-n4); None: the world's default
    #: (:meth:`Scenario.distributed_event_samples`; :data:`coloco.supervisor.planner_settings.EVENT_SAMPLES`,
    #: docs/SUPERVISOR.md).
    distributed_event_samples: int | None = None
    #: ``deployment: admm``: iterations per event K and the penalties ρ_r (1/m²) and ρ_τ (s⁴/m²)
    #: (:class:`coloco.supervisor.admm.ADMMSettings`, which holds the defaults).
    admm_iterations: int = ADMMSettings.iterations
    admm_rho_position: float = ADMMSettings.rho_position
    admm_rho_force: float = ADMMSettings.rho_force
    #: ``deployment: admm``: samples between two events (:attr:`coloco.supervisor.admm.ADMMSettings.event_samples`,
    #: every sample in both worlds; in full order once per domain lost the triangle: docs/SUPERVISOR.md).
    admm_event_samples: int = ADMMSettings.event_samples
    #: ``deployment: admm``: the share of the duals an event carries over (:attr:`coloco.supervisor.admm.
    #: ADMMSettings.dual_carry`; 1 warm-starts them, 0 resets them at every event); None: the world's default,
    #: 1 in the reduced order, 0 in full order, where carried duals grew until the triangle fell
    #: (:meth:`Scenario.admm`, docs/SUPERVISOR.md).
    admm_dual_carry: float | None = None
    #: ``deployment: admm``: send a target again when its iterate is overdue (twice the longest round trip seen),
    #: and an iterate again when its target comes again (:attr:`coloco.supervisor.admm.ADMMSettings.resend`).
    admm_resend: bool = ADMMSettings.resend

    def validate(self, file: str, path: str) -> None:
        require(1 <= self.admm_iterations <= 1000, file, f"{path}.admm_iterations",
                f"must be 1 … 1000, got {self.admm_iterations}")  # fmt: skip
        require(self.admm_event_samples >= 1, file, f"{path}.admm_event_samples",
                f"must be ≥ 1, got {self.admm_event_samples}")  # fmt: skip
        for name in ("admm_rho_position", "admm_rho_force"):
            v = getattr(self, name)
            require(v > 0, file, f"{path}.{name}", f"must be positive, got {v}")
        require(self.admm_dual_carry is None or 0.0 <= self.admm_dual_carry <= 1.0, file, f"{path}.admm_dual_carry",
                f"must be in [0, 1], got {self.admm_dual_carry}")  # fmt: skip
        require(self.distributed_event_samples is None or self.distributed_event_samples >= 1, file,
                f"{path}.distributed_event_samples",
                f"must be ≥ 1, got {self.distributed_event_samples}")  # fmt: skip
        require(self.agreement_weight is None or self.agreement_weight >= 0, file, f"{path}.agreement_weight",
                f"must be ≥ 0, got {self.agreement_weight}")  # fmt: skip
        require(self.horizon_domains >= 1, file, f"{path}.horizon_domains", f"must be ≥ 1, got {self.horizon_domains}")
        require(0 <= self.link_hold <= 100, file, f"{path}.link_hold",
                f"must be in [0, 100] rad/s, got {self.link_hold}")  # fmt: skip
        require(self.substeps >= 1, file, f"{path}.substeps", f"must be ≥ 1, got {self.substeps}")
        for name in ("state_weight", "terminal_weight", "input_weight", "friction"):
            v = getattr(self, name)
            require(v > 0, file, f"{path}.{name}", f"must be positive, got {v}")

    def settings(self) -> MPCSettings:
        return MPCSettings(**{k: getattr(self, k) for k in MPCSettings.__dataclass_fields__})


@dataclass(frozen=True)
class CommsSpec:
    """What the agents send over the wireless links and how the planners treat stale states.

    Attributes:
        com_period_ms: every agent reports its COM state every this many ms (1 tick = 1 ms).
        predict_stale: planners predict the received states to the event time.
        plan_lead_ms: planners solve each domain's event this many ms before the domain starts,
            predicting the states to it, so that the plan arrives in time. Implies prediction.
            ``{predict_stale: false, plan_lead_ms: 0}`` is the paper's plain scheme (plan at the
            domain start from the latest states as they are); it diverges once the links between
            the agents and the supervisor delay by ~20 ms (docs/COSIM.md). Default (None): 30 ms
            in the reduced-order world, where the model predicts the plant exactly; 0 in the
            full-order world, where predicting 30 ms ahead with the LIP from measured robot states
            leaves a gap between plan and robot (final error 45 mm vs 1.4 mm, docs/COSIM.md);
            full-order agents instead rebuild their references when a late plan arrives. In the
            ``distributed`` deployment the default is 1 ms: each agent predicts its own state with its
            LIP and its last event's bar-force estimates, which on a triangle is off enough over 30 ms
            to diverge (a 1 ms lead reaches 3.6 mm); ``admm`` runs its iterations inside the lead.
        late_plan: what a full-order agent does with a plan for the current domain that arrives
            after the domain started: ``rebuild`` its references and swing-foot targets at once, from
            the state measured at the domain start (default); or ``keep`` walking the domain on the
            previous plan (which covers it: the horizon is two domains), using the new one from the
            next domain on (a domain no plan covered at its start takes the late plan at once). The
            reduced-order agents apply every plan's COPs as they arrive.
        predict_model: how ``predict_stale`` carries a stale state to the event time: ``lip``, the
            planner's LIP network with the planned COPs (default; exact in the reduced-order world),
            or ``const_acc``, each agent's last two states' acceleration held constant.
    """

    com_period_ms: int = FollowSettings.com_period_ticks
    predict_stale: bool = EventSettings.predict_stale
    plan_lead_ms: int | None = None
    late_plan: LatePlan = FollowSettings.late_plan
    predict_model: PredictModel = EventSettings.predict_model

    def validate(self, file: str, path: str) -> None:
        require(1 <= self.com_period_ms <= 10_000, file, f"{path}.com_period_ms",
                f"must be 1 … 10000 ms, got {self.com_period_ms}")  # fmt: skip
        require(self.plan_lead_ms is None or self.plan_lead_ms >= 0, file, f"{path}.plan_lead_ms",
                f"must be ≥ 0 ms, got {self.plan_lead_ms}")  # fmt: skip


@dataclass(frozen=True)
class Scenario:
    """A whole scenario file (docs/SCENARIOS.md)."""

    name: str
    agents: tuple[AgentSpec, ...]
    step: Vec2
    domains: int
    description: str = ""
    #: Direction changes of agents without their own ``turns`` (models/gait.py); () = straight walks.
    turns: tuple[TurnSpec, ...] = AgentGait.turns
    world: Literal["lip", "pybullet"] = "lip"
    controller: Literal["supervisory", "individual"] = "supervisory"
    deployment: Literal["leader", "homogeneous", "distributed", "admm"] = "leader"
    seed: int = 0
    tolerance_m: float = 0.01
    settle_domains: int = 0
    lip: LipSpec = field(default_factory=LipSpec)
    gait: GaitSpec = field(default_factory=GaitSpec)
    feet: FeetSpec = field(default_factory=FeetSpec)
    mpc: MPCSpec = field(default_factory=MPCSpec)
    comms: CommsSpec = field(default_factory=CommsSpec)
    network: str | None = None
    #: Team graph: the bars as 1-based agent pairs, e.g. ``[[1, 2], [2, 3], [3, 1]]``; None = the path 1–2–…–N.
    graph: tuple[tuple[int, int], ...] | None = None
    #: Full-order world only (``world: pybullet``): bars, terrain, robot and controller parameters.
    bars: BarSpec = field(default_factory=BarSpec)
    terrain: TerrainSpec = field(default_factory=TerrainSpec)
    robot: RobotSpec = field(default_factory=RobotSpec)
    wbc: WbcSpec = field(default_factory=WbcSpec)
    source: str = field(default="<scenario>", compare=False)

    def validate(self, file: str, path: str) -> None:
        require(bool(self.name.strip()), file, "name", "must not be empty")
        require(len(self.agents) >= 2, file, "agents", f"needs at least 2 agents, got {len(self.agents)}")
        require(self.domains >= 3, file, "domains", f"needs at least 3 (start, trot, stop), got {self.domains}")
        require(self.tolerance_m > 0, file, "tolerance_m", f"must be positive, got {self.tolerance_m}")
        require(self.settle_domains >= 0, file, "settle_domains", f"must be ≥ 0, got {self.settle_domains}")
        domain_ms = round(self.gait.sample_time * 1000) * self.gait.samples_per_domain
        require(self.plan_lead_ms() < domain_ms, file, "comms.plan_lead_ms",
                f"must be shorter than a domain ({domain_ms} ms), got {self.comms.plan_lead_ms}")  # fmt: skip
        if self.deployment in ("distributed", "admm"):
            d = self.deployment
            require(self.controller == "supervisory", file, "controller",
                    f"the {d} deployment plans with local QPs: controller must be supervisory")  # fmt: skip
            require(self.mpc.link_hold == 0.0, file, "mpc.link_hold",
                    f"the {d} deployment's local QPs have no link hold: must be 0")  # fmt: skip
        if self.mpc.formulation == "banded":
            require(self.controller == "supervisory" and self.deployment in ("leader", "homogeneous"), file,
                    "mpc.formulation", "banded is a formulation of the centralised supervisory MPC: it needs "
                    "controller: supervisory and deployment: leader or homogeneous")  # fmt: skip
        self._validate_turns(file)
        if self.deployment == "distributed":
            every, n_g = self.distributed_event_samples(), self.gait.samples_per_domain
            require(every <= n_g, file, "mpc.distributed_event_samples",
                    f"must be at most the samples per domain ({n_g}), got {every}")  # fmt: skip
            event_ms, lead = round(self.gait.sample_time * 1000) * every, self.plan_lead_ms()
            require(lead < event_ms, file, "comms.plan_lead_ms",
                    f"must be shorter than the distributed event period ({event_ms} ms), got {lead}")  # fmt: skip
        if self.deployment == "admm":
            every, n_g = self.mpc.admm_event_samples, self.gait.samples_per_domain
            require(every <= n_g, file, "mpc.admm_event_samples",
                    f"must be at most the samples per domain ({n_g}), got {every}")  # fmt: skip
            event_ms, lead = round(self.gait.sample_time * 1000) * every, self.plan_lead_ms()
            require(lead < event_ms, file, "comms.plan_lead_ms",
                    f"must be shorter than the ADMM event period ({event_ms} ms: mpc.admm_event_samples = {every}), "
                    f"got {lead}")  # fmt: skip
        edges = path_graph(self.n_agents)
        if self.graph is not None:
            try:
                edges = validate_graph(self.n_agents, [(a - 1, b - 1) for a, b in self.graph], self.starts())
            except ValueError as exc:
                raise ConfigError(file, "graph", str(exc)) from None
        for a, b in edges:
            gap = math.dist(self.agents[a].start, self.agents[b].start)
            reason = f"coincides with agents[{min(a, b)}].start: linked agents must not share a COM (Theorem 1)"
            require(gap > 1e-6, file, f"agents[{max(a, b)}].start", reason)

    def _validate_turns(self, file: str) -> None:
        last = self.domains - 2
        lists = [("turns", self.turns)] + [(f"agents[{i}].turns", a.turns) for i, a in enumerate(self.agents)]
        for path, turns in lists:
            previous = 2
            for k, turn in enumerate(turns or ()):
                require(previous < turn.domain <= last, file, f"{path}[{k}].domain",
                        f"must be after {previous} and ≤ {last} (m_d − 2: the last domain a trot step lands in),"
                        f" got {turn.domain}")  # fmt: skip
                previous = turn.domain

    def agent_turns(self, i: int) -> tuple[tuple[int, Vec2], ...]:
        """Agent i's (0-based) direction changes as (domain, step) pairs: its own, else the team's."""
        own = self.agents[i].turns
        return tuple((t.domain, t.step) for t in (own if own is not None else self.turns))

    # -- derived values (deploy/assemble.py builds the models, planners and roles) -------------
    def plan_lead_ms(self) -> int:
        """The planners' lead (ms): ``comms.plan_lead_ms``, or the default: 1 in the distributed deployment
        (its plans use the neighbours' previous predictions, so it needs no lead for the links; one tick
        lets the first COP act at the domain start), 30 in the ADMM deployment in either world (its K iterations
        run inside the lead, two link hops each), else the world's (30 lip, 0 pybullet)."""
        lead = self.comms.plan_lead_ms
        if lead is not None:
            return lead
        return {"distributed": 1, "admm": 30}.get(self.deployment, 30 if self.world == "lip" else 0)

    def agreement_weight(self) -> float:
        """The distributed agents' agreement weight ρ (1/m²): ``mpc.agreement_weight``, or the default: the
        reduced-order agents plan with their estimated bar forces (:data:`~coloco.supervisor.planner_settings.
        AGREEMENT_WEIGHT`), the full-order ones without, the agreement their only coupling
        (``AGREEMENT_WEIGHT_WITHOUT_FORCES``; docs/SUPERVISOR.md)."""
        rho = self.mpc.agreement_weight
        if rho is not None:
            return rho
        return AGREEMENT_WEIGHT_WITHOUT_FORCES if self.world == "pybullet" else AGREEMENT_WEIGHT

    def distributed_event_samples(self) -> int:
        """Samples between the distributed agents' events: ``mpc.distributed_event_samples``, or the default:
        every sample in the reduced-order world (:data:`~coloco.supervisor.planner_settings.EVENT_SAMPLES`), once
        per domain in the full-order one, whose agents follow the plan of their domain start only (a prediction
        made mid-domain is not what the agent walks; docs/SUPERVISOR.md)."""
        every = self.mpc.distributed_event_samples
        if every is not None:
            return every
        return self.gait.samples_per_domain if self.world == "pybullet" else EVENT_SAMPLES

    def admm(self) -> ADMMSettings:
        """The ADMM agents' settings (``mpc.admm_*``): events every sample by default in both worlds (in full order
        once per domain held the chains' links closer but let the triangle fall); the duals carried over from event
        to event in the reduced order and reset at every event in full order, where carrying them let the
        triangle's grow until it fell (docs/SUPERVISOR.md, "Full order")."""
        m = self.mpc
        carry = m.admm_dual_carry
        if carry is None:
            carry = DUAL_CARRY_FULL_ORDER if self.world == "pybullet" else ADMMSettings.dual_carry
        return ADMMSettings(m.admm_iterations, m.admm_rho_position, m.admm_rho_force, m.admm_event_samples, carry,
                            m.admm_resend)

    @property
    def n_agents(self) -> int:
        return len(self.agents)

    def edges(self) -> tuple[Edge, ...]:
        """The team graph's bars as 0-based agent pairs (a, b), ``e_k = r_a − r_b`` (default: the path)."""
        if self.graph is None:
            return path_graph(self.n_agents)
        return tuple((a - 1, b - 1) for a, b in self.graph)

    def starts(self) -> np.ndarray:
        """Start COM positions (N, 2) m, world frame."""
        return np.array([a.start for a in self.agents], float)


def parse_scenario(data: dict[str, Any], file: str = "<scenario>") -> Scenario:
    """Validate a parsed scenario mapping (``source`` is set from ``file``, not from the data)."""
    if "source" in data:
        raise ConfigError(file, "source", "unknown key (it is set by coloco)")
    return dataclasses.replace(build(Scenario, data, file), source=file)


def network_profile_path(scenario: Scenario) -> Path | None:
    """The scenario's ``network`` profile file, relative to the scenario file's folder if not absolute."""
    if scenario.network is None:
        return None
    p = Path(scenario.network)
    if not p.is_absolute() and scenario.source != "<scenario>":
        p = Path(scenario.source).parent / p
    return p


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file; every problem is a one-line ConfigError."""
    return parse_scenario(load_yaml(path), str(path))
