# SPDX-License-Identifier: Apache-2.0
"""Settings of the planners — the only place their defaults live: the supervisory MPC
(:class:`MPCSettings`, :mod:`coloco.supervisor.mpc`), the distributed deployment's agreement weight
and the ADMM deployment's iterations and penalties (:mod:`coloco.supervisor.distributed`,
:mod:`coloco.supervisor.admm`). Plain values: importing this module loads no solver."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from coloco.models.lip import LINEARIZATIONS

Discretization = Literal["euler", "rk4", "zoh"]
PredictModel = Literal["lip", "const_acc"]
ForceEstimate = Literal["propagation", "jacobi"]
FORCE_ESTIMATES: tuple[str, ...] = ("propagation", "jacobi")
Formulation = Literal["dense", "banded"]


@dataclass(frozen=True)
class EventSettings:
    """How a planner treats the states it holds at an event (scenario section ``comms``).

    Attributes:
        predict_stale: predict the received states to the event time.
        predict_model: with what: ``lip``, the planner's network with the planned COPs, or ``const_acc``,
            each agent's last two states' acceleration held constant.
    """

    predict_stale: bool = True
    predict_model: PredictModel = "lip"


@dataclass(frozen=True)
class MPCSettings:
    """Tuning of the supervisory MPC (paper values except where docs/SUPERVISOR.md says why).

    Attributes:
        horizon_domains: n_h, domains in the horizon (N_h = n_h n_g). The paper uses 1; with a
            diagonal-segment trot support the COM offset across the diagonal is uncontrollable
            within one domain and a one-domain horizon diverges for elongated feet, so the
            default is 2.
        state_weight: Q = q I (stage cost on x − x_des).
        terminal_weight: P = p I (terminal cost).
        input_weight: R = r I (stage cost on u).
        friction: μ, ground friction coefficient.
        discretization: affine prediction model (:meth:`LIPNetwork.linearize`): ``euler`` (the
            paper's Eq. 7; it only predicts an Euler plant and diverges against continuous
            dynamics), ``rk4`` (Jacobian of the RK4 map) or ``zoh`` (default: exact
            discretisation of the continuous linearisation, as accurate in closed loop as
            ``rk4`` at a fraction of the cost; docs/SUPERVISOR.md has the measurements).
        substeps: integration substeps of the ``euler``/``rk4`` prediction map per sample.
        formulation: the QP's stages (``deploy/assemble.py`` picks the planner class): ``dense`` (default,
            :class:`~coloco.supervisor.mpc.SupervisoryMPC`: λ eliminated, ``discretization`` of the network,
            dense 4N × 4N dynamics blocks) or ``banded`` (:class:`~coloco.supervisor.banded_mpc.BandedSupervisoryMPC`:
            λ as stage variables, each agent's exact LIP flow with a midpoint interaction force, rows that touch
            only neighbours; ``discretization`` and ``substeps`` unused). docs/SUPERVISOR.md compares them.
    """

    horizon_domains: int = 2
    state_weight: float = 1.0
    terminal_weight: float = 1e3
    input_weight: float = 1e-10
    friction: float = 0.6
    discretization: Discretization = "zoh"
    substeps: int = 1
    formulation: Formulation = "dense"

    def __post_init__(self) -> None:
        if self.horizon_domains < 1:
            raise ValueError("horizon_domains must be ≥ 1")
        for name in ("state_weight", "terminal_weight", "input_weight", "friction"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive")
        if self.discretization not in LINEARIZATIONS:
            raise ValueError(f"discretization must be one of {LINEARIZATIONS}")
        if self.substeps < 1:
            raise ValueError("substeps must be ≥ 1")
        if self.formulation not in ("dense", "banded"):
            raise ValueError(f"formulation must be 'dense' or 'banded', got {self.formulation!r}")


#: Default agreement weight ρ (1/m²: the cost of 1 m bar-length deviation per stage, against Q = 1). With the
#: propagated bar forces every shape reaches ≤ 3 mm for ρ = 0 … 30 and chain-n16 ends 14 mm off at 100 (the
#: Jacobi estimate's default was 100): 10 sits in the middle of that range (docs/SUPERVISOR.md).
AGREEMENT_WEIGHT = 10.0
#: Default agreement weight ρ (1/m²) of agents that plan without their estimated bar forces (full order, whose
#: compliant arms let the bars carry a few newtons): there the agreement term is the only coupling, and the
#: distributed-full studies ran with 100 (docs/SUPERVISOR.md, "Full order").
AGREEMENT_WEIGHT_WITHOUT_FORCES = 100.0
#: Default bar-force estimate of the one-step-delay planner: ``propagation`` (Gaussian belief propagation of
#: Eq. 5 over the bars, exact on a tree once its messages have crossed it) or ``jacobi`` (one Jacobi step per
#: event with the neighbours' last forces; on the 15-bar chain its error decays by cos(π/16) ≈ 0.98 per event
#: and chain-n16 ends 43.5 mm off). docs/SUPERVISOR.md has the measurements.
FORCE_ESTIMATE: ForceEstimate = "propagation"
#: Default samples between two events of the one-step-delay planner: every sample (80 ms), so that the
#: neighbours' predictions an agent plans with are one sample old. With one event per domain (n_g = 4
#: samples, as the centralised MPC) they are a domain old and half of the two-domain horizon is
#: extrapolated: coupled-n4 and chain-n16 diverge, the star ends 32 mm off (docs/SUPERVISOR.md).
EVENT_SAMPLES = 1
#: Default share of the ADMM duals an event carries over in full order (:attr:`ADMMSettings.dual_carry`; the
#: reduced order keeps the dataclass's 1): none. Carried over, the triangle's duals grew about twofold every four
#: domains until it fell at 18–19.5 s; reset at every event its 100 domains arrive 3.5 mm off and the chains'
#: links hold closer (docs/SUPERVISOR.md, "Full order").
DUAL_CARRY_FULL_ORDER = 0.0


@dataclass(frozen=True)
class ADMMSettings:
    """ADMM tuning: iterations per event K, penalties ρ_r (1/m², on positions) and ρ_τ (s⁴/m², on forces), and
    ``event_samples``, the samples between two events: 1 (default) plans every sample, warm-started from the
    previous event's consensus shifted by one sample (7/8 of the horizon carried over); with one event per domain
    (n_g = 4) half of the horizon is extrapolated at every event and K = 10 cannot carry a correction along a long
    chain (the in-phase 16-chain ended 46.7 mm off, the 32-chain diverged; every sample: 0.3 mm; docs/SUPERVISOR.md).
    ``dual_carry`` ∈ [0, 1] is the share of the scaled duals (y, η) an event carries over from the previous one:
    1 (default; a scenario's in the reduced order) warm-starts them; 0 (a scenario's default in full order) starts
    every event's multipliers from zero, the consensus copies still warm-started: in full order the carried duals
    of the triangle grew about twofold every four domains until it fell (docs/SUPERVISOR.md). ``resend``: over the
    bus, a target whose iterate is overdue is sent again and a repeated target answered again
    (:mod:`coloco.agents.admm_follower`; the bus-free :class:`~coloco.supervisor.admm.ADMMTeam` iterates on with
    what it holds instead).
    """

    iterations: int = 10
    rho_position: float = 100.0
    rho_force: float = 1.0
    event_samples: int = 1
    dual_carry: float = 1.0
    resend: bool = True

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise ValueError(f"iterations must be ≥ 1, got {self.iterations}")
        if self.event_samples < 1:
            raise ValueError(f"event_samples must be ≥ 1, got {self.event_samples}")
        if not (self.rho_position > 0 and self.rho_force > 0):
            raise ValueError("rho_position and rho_force must be positive")
        if not 0.0 <= self.dual_carry <= 1.0:
            raise ValueError(f"dual_carry must be in [0, 1], got {self.dual_carry}")
