# SPDX-License-Identifier: Apache-2.0
"""What every agent role does with plans on the bus, whatever its world: the part shared by the
reduced-order COP follower and the full-order whole-body controller.

- puts the plans it receives into its :class:`~coloco.agents.plan_book.PlanBook` (the full-order
  agent's is its :class:`~coloco.agents.agent.LocomotionAgent`'s own);
- in the homogeneous deployment (Remark 4) runs its own planner at every event on its own
  state and the other agents' reported states, publishing the plan and the event for the log;
- reports its COM state every ``com_period`` ticks, one tick before the period boundary so that on
  an ideal link it reaches the planners at the boundary.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from coloco.agents.plan_book import HeldPlan, PlanBook
from coloco.bus.protocol import ComState, PlanMessage, agent_role, com_key, sent_by_agent
from coloco.bus.role import Delivery, Publish
from coloco.supervisor.event_planner import EventPlanner
from coloco.supervisor.plan_messages import event_message, plan_message

Array = NDArray[np.float64]


def com_report_due(tick: int, com_period: int) -> bool:
    """Is an agent's COM report due at ``tick``: the last tick of every ``com_period`` ticks (so it is heard at
    the period boundary over a one-tick link)?"""
    return (tick + 1) % com_period == 0


class PlanFollower:
    """Plan bookkeeping of agent ``index`` (1-based) of ``n_agents``; ``events`` is its own planner in the
    homogeneous deployment (None: it follows the supervisor's plans)."""

    def __init__(self, index: int, n_agents: int, ticks_per_sample: int, com_period: int,
                 events: EventPlanner | None = None, book: PlanBook | None = None):  # fmt: skip
        if not 1 <= index <= n_agents:
            raise ValueError(f"agent index {index} outside 1 … {n_agents}")
        self.index = index
        self.n_agents = n_agents
        self.name = agent_role(index)
        self.ticks_per_sample = ticks_per_sample
        self.com_period = com_period
        self.homogeneous = events is not None
        self.events = events
        self.book = book if book is not None else PlanBook()
        #: The agent's columns of the COPs of the plans in its book (team plans: its pair of the 2N).
        self.own_cols = slice(2 * (index - 1), 2 * index)

    def take(self, inbox: Sequence[Delivery]) -> None:
        """Absorb the plans and (homogeneous) the other agents' COM states of a tick's inbox."""
        for d in inbox:
            m = d.message
            if isinstance(m, PlanMessage) and not self.homogeneous:
                self.book.hold(m.sample, m.states, m.cops)
            elif (isinstance(m, ComState) and self.events is not None and m.agent != self.index
                  and sent_by_agent(d.envelope.sender, m.agent, self.n_agents)):  # fmt: skip
                self.events.observe(m.agent - 1, m.t, m.com, m.com_vel)

    def plan_if_event(self, tick: int, own: tuple[float, Array, Array] | None = None) -> list[Publish]:
        """Homogeneous deployment: at an event tick, plan on the own state ``own = (t, com, com_vel)``
        and the others' reported ones.

        ``own`` is None before the world's first state has arrived (tick 0): the first domain is then
        planned from the scenario's starts, as the leader's supervisor plans it.
        """
        if self.events is None:
            return []
        if own is not None:
            self.events.observe(self.index - 1, *own)
        if not self.events.is_event(tick):
            return []
        plan = self.events.plan(tick)
        out = [event_message(self.name, self.events)]
        if plan is not None:
            self.book.hold(plan.sample, plan.states, plan.cops)
            age = self.events.events[-1].state_age_ms
            out.append(Publish(f"plan/{self.name}", plan_message(self.name, plan, self.n_agents, age)))
        return out

    def plans_at(self, tick: int) -> bool:
        """Does the agent need its own state at this tick to plan (every tick for the homogeneous planner,
        which observes it; never when following the supervisor)?"""
        return self.events is not None

    def covering(self, sample: int) -> HeldPlan | None:
        """The newest plan held that covers ``sample``, if any."""
        return self.book.covering(sample)

    def report_due(self, tick: int) -> bool:
        """Is a COM report due at this tick (every ``com_period`` ticks)?"""
        return com_report_due(tick, self.com_period)

    def next_report_tick(self, after: int) -> int:
        """The first tick later than ``after`` at which a COM report is due."""
        return (after + 1) // self.com_period * self.com_period + self.com_period - 1

    def com_report(self, tick: int, t: float, com: Array, com_vel: Array) -> list[Publish]:
        """The COM report due at this tick, if any (state of time ``t``)."""
        if not self.report_due(tick):
            return []
        return [Publish(com_key(self.index), ComState(agent=self.index, t=t, com=com, com_vel=com_vel))]

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"plans_received": self.book.received, "stale_plans": self.book.stale}
        if self.events is not None:
            out["planner"] = self.events.summary()
        return out
