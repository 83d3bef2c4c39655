# SPDX-License-Identifier: Apache-2.0
"""The one-step-delay team (:class:`~coloco.supervisor.distributed.DelayedTeam`) on the call shape of
:class:`~coloco.supervisor.event_planner.EventPlanner`, for a one-process loop that plans from measured
states: ``is_event(tick)``, ``observe(i, t, com, com_vel)``, ``plan(tick) -> Plan | None`` and ``events``.

An event falls every ``event_samples`` samples on the sample's first tick (no lead: the loop measures the
states at that tick and the torques act at once); every agent plans its own QP from its own observed state
and the predictions its neighbours sent at the previous event (delivered with no further delay). The plan
returned is the team's (:func:`~coloco.supervisor.distributed.team_plan`): each agent's own prediction in its
columns, an agent whose QP failed keeping its previous plan (recorded as the event's status).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from coloco.supervisor.distributed import DelayedTeam
from coloco.supervisor.event_planner import EventRecord
from coloco.supervisor.mpc import Plan

Array = NDArray[np.float64]


class DelayedEvents:
    """``team``'s events for a loop of ``ticks_per_sample`` ticks of ``dt`` s per sample over ``n_samples``."""

    def __init__(self, team: DelayedTeam, ticks_per_sample: int, n_samples: int, dt: float):
        self.team = team
        self.ticks_per_sample, self.n_samples, self.dt = ticks_per_sample, n_samples, dt
        self.ticks_per_event = ticks_per_sample * team.event_samples
        n = team.model.n_agents
        self._com, self._vel = np.zeros((n, 2)), np.zeros((n, 2))
        self._t = np.zeros(n)
        self.events: list[EventRecord] = []

    def event_sample(self, tick: int) -> int | None:
        """The sample planned at this tick: every ``event_samples`` samples within the walk, else None."""
        k = tick // self.ticks_per_sample
        return k if tick % self.ticks_per_event == 0 and k < self.n_samples else None

    def is_event(self, tick: int) -> bool:
        return self.event_sample(tick) is not None

    def observe(self, agent: int, t: float, com: Array, com_vel: Array) -> None:
        """Agent ``agent``'s (0-based) measured COM x-y position (m) and velocity (m/s) at time ``t`` (s)."""
        self._t[agent], self._com[agent], self._vel[agent] = t, np.asarray(com)[:2], np.asarray(com_vel)[:2]

    def plan(self, tick: int) -> Plan | None:
        """Every agent's event at ``tick`` from the states observed; the team plan (None only off an event)."""
        k = self.event_sample(tick)
        if k is None:
            raise ValueError(f"tick {tick} is not a planning tick")
        failed = len(self.team.failures)
        plan = self.team.solve(k, np.concatenate([self._com.ravel(), self._vel.ravel()]))
        new = self.team.failures[failed:]
        status = new[0][2] if new else "solved"
        age_ms = float(np.max(k * self.ticks_per_sample * self.dt - self._t)) * 1e3
        self.events.append(EventRecord(k, tick, status, plan.event_ms, plan.solve_ms, age_ms))
        return plan
