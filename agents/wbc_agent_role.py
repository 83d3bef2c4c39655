# SPDX-License-Identifier: Apache-2.0
"""The ``agent/<i>`` role of full-order runs: a :class:`~coloco.agents.agent.LocomotionAgent` behind the bus.

Each tick the agent takes its own full state from the world (onboard link) and its plans
(:class:`~coloco.agents.plan_follower.PlanFollower`, into the agent's plan book), runs the
per-robot step (:meth:`LocomotionAgent.tick`) and sends the torques (applied by the world from
the next tick) with the tick's diagnostics; every ``com_period`` ticks it reports its COM x-y
state from its own kinematic model. In the homogeneous, distributed and ADMM deployments it plans first, on
the COM it measures at its planning ticks (distributed: its :class:`~coloco.agents.neighbour_follower.NeighbourFollower`
plans its own COPs with the neighbours' predictions and sends them its own; ADMM: its
:class:`~coloco.agents.admm_follower.ADMMFollower` starts an event there and moves its iterations on at every tick
of the lead with whatever targets and iterates arrived; no COM reports).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from coloco.agents.agent import LocomotionAgent
from coloco.agents.agent_role import FollowingAgentRole
from coloco.agents.plan_follower import PlanFollower
from coloco.bus.protocol import AgentDiagnostics, FullState, TorqueCommand, cmd_key, diag_key
from coloco.bus.role import Delivery, Publish


class WBCAgentRole(FollowingAgentRole):
    """Agent ``follower.index`` (1-based) of a full-order team; ``agent`` its controller (tick settings set)."""

    state_type = FullState

    def __init__(self, follower: PlanFollower, agent: LocomotionAgent, subscriptions: Sequence[str]):
        if follower.book is not agent.book:
            raise ValueError("the plan follower must fill the agent's own plan book")
        super().__init__(follower, subscriptions)
        self.agent = agent

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        self.absorb(inbox)
        f = self.follower
        if self.state is None:  # tick 0: no state yet; the homogeneous planner plans domain 1 from the starts
            return f.plan_if_event(tick)
        q, v, t = self.state.q, self.state.v, self.state.t
        out: list[Publish] = []
        planning = f.plans_at(tick)
        com = self.agent.measure(q, v) if planning or f.report_due(tick) else None
        # Every tick: an ADMM follower's iterations move on between its events (own state at the events only).
        out += f.plan_if_event(tick, (t, com.position, com.velocity) if com is not None and planning else None)
        diag = self.agent.tick(tick, q, v, t)
        dyn, ref = self.agent.dynamics, self.agent.reference
        out.append(Publish(cmd_key(self.index), TorqueCommand(agent=self.index, tick=self.state.tick, tau=diag.tau)))
        delta_norm = diag.delta_norm if np.isfinite(diag.delta_norm) else -1.0  # −1: no QP solution this tick
        out.append(Publish(diag_key(self.index), AgentDiagnostics(
            agent=self.index, tick=self.state.tick, domain=self.agent.domain, status=diag.status,
            fallback=diag.fallback, delta_norm=delta_norm, iterations=diag.iterations, solve_ms=diag.solve_ms,
            model_ms=diag.model_ms, tick_ms=diag.tick_ms, y=diag.y, ydot=diag.ydot, com=dyn.com,
            com_ref=ref.position[:3] if ref is not None else dyn.com,
            forces=_finite(diag.forces.ravel()))))  # fmt: skip
        if com is not None:
            out += f.com_report(tick, t, com.position, com.velocity)
        return out

    def summary(self) -> dict[str, Any]:
        a = self.agent
        return {**self.follower.summary(), "domains_without_plan": a.domains_without_plan,
                "late_rebuilds": a.late_rebuilds, "qp_failures": a.qp_failures}  # fmt: skip


def _finite(a: np.ndarray) -> np.ndarray:
    """``np.nan_to_num(a)``, skipped when every entry is finite already (every solved tick)."""
    return a if np.isfinite(a).all() else np.nan_to_num(a)
