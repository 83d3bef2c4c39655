# SPDX-License-Identifier: Apache-2.0
"""The locomotion pattern (paper Fig. 3): domains, stance schedule, footholds, COM reference.

A walk has ``m_d ≥ 3`` continuous-time domains of ``n_g`` samples of ``T_s`` seconds each:
domain 1 is the *start* domain (four feet down), domains 2 … m_d − 1 are *trot* domains in which
the diagonal pairs FL+RR and FR+RL alternate, and domain m_d is the *stop* domain (four feet).
The domain indicator is ζ(k) = ⌊k / n_g⌋ + 1 for 0 ≤ k < m_d n_g and m_d afterwards.

Footholds (Remark 3) lie on the straight line from an agent's start along its step vector s
(metres per trot step, world frame): foothold index n stands for ``start + n s``, to which each
foot adds its offset of the nominal layout (rotated by the agent's yaw). The pair standing in
trot domain d is at index d − 2; a swing in domain d lands on index d − 1, except the last swing
(domain m_d − 1), which closes the stance square on index m_d − 3. The body therefore advances
m_d − 3 steps, and the target — the centre of the stop domain's contacts — is
``start + (m_d − 3) s``.

A walk may change direction: ``turns`` lists (domain D, step s_D) pairs, meaning that every trot step
that lands in domain D or later (until the next turn) is s_D. Foothold index n lands in domain n + 1,
so index n stands for ``start + s_(1) + … + s_(n)`` with s_(k) the step in force in domain k + 1.
The COM reference then follows the polyline through those points at the straight walk's pace (one
foothold index per (m_d − 2)/(m_d − 3) domains). Without turns everything is the straight walk above,
computed by the same expressions.

Feet are ordered FL, FR, RL, RR everywhere (front/rear, left/right in the agent's heading frame:
x forward, y left).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
DomainKind = Literal["start", "trot", "stop"]

#: Foot names in coloco's canonical order.
FEET: tuple[str, ...] = ("fl", "fr", "rl", "rr")
#: The two diagonal pairs, as indices into :data:`FEET`.
DIAGONALS: tuple[tuple[int, int], tuple[int, int]] = ((0, 3), (1, 2))


@dataclass(frozen=True)
class GaitSchedule:
    """Timing and stance sequence of one walk.

    Attributes:
        n_domains: m_d, number of domains including start and stop (≥ 3).
        samples_per_domain: n_g, grid points per domain.
        sample_time: T_s in seconds.
        phase: which diagonal stands in the first trot domain: 0 → FL+RR, 1 → FR+RL.
    """

    n_domains: int
    samples_per_domain: int = 4
    sample_time: float = 0.08
    phase: int = 0

    def __post_init__(self) -> None:
        if self.n_domains < 3:
            raise ValueError(f"a walk needs at least 3 domains (start, trot, stop), got {self.n_domains}")
        if self.samples_per_domain < 1:
            raise ValueError(f"samples_per_domain must be ≥ 1, got {self.samples_per_domain}")
        if not self.sample_time > 0:
            raise ValueError(f"sample_time must be positive, got {self.sample_time}")
        if self.phase not in (0, 1):
            raise ValueError(f"phase must be 0 or 1, got {self.phase}")

    @property
    def domain_duration(self) -> float:
        """Duration of one domain, n_g T_s (s)."""
        return self.samples_per_domain * self.sample_time

    @property
    def n_samples(self) -> int:
        """Samples of the whole walk, m_d n_g."""
        return self.n_domains * self.samples_per_domain

    @property
    def duration(self) -> float:
        """Duration of the whole walk (s)."""
        return self.n_domains * self.domain_duration

    def domain(self, k: int) -> int:
        """ζ(k): the 1-based domain index of sample k (stays m_d after the walk)."""
        if k < 0:
            raise ValueError(f"sample index must be ≥ 0, got {k}")
        return min(k // self.samples_per_domain + 1, self.n_domains)

    def kind(self, d: int) -> DomainKind:
        """Kind of domain d (1-based; domains past m_d are stop domains)."""
        if d <= 1:
            return "start"
        return "stop" if d >= self.n_domains else "trot"

    def stance(self, d: int) -> tuple[bool, bool, bool, bool]:
        """Which feet (FL, FR, RL, RR) are on the ground during domain d."""
        if self.kind(d) != "trot":
            return (True, True, True, True)
        pair = DIAGONALS[(self.phase + d - 2) % 2]
        return tuple(i in pair for i in range(4))  # type: ignore[return-value]

    def foothold_index(self, foot: int, d: int) -> tuple[int, int]:
        """Foothold indices (lift-off, touch-down) of ``foot`` in domain d; equal when in stance."""
        last = self.n_domains
        if d <= 1:
            return (0, 0)
        if d >= last:
            return (last - 3, last - 3)
        if self.stance(d)[foot]:
            return (d - 2, d - 2)
        liftoff = 0 if d - 1 == 1 else d - 3
        touchdown = last - 3 if d + 1 == last else d - 1
        return (liftoff, touchdown)


@dataclass(frozen=True)
class FootLayout:
    """Nominal foot positions around the COM in the agent's heading frame (x forward, y left), m."""

    half_length: float = 0.30
    half_width: float = 0.15

    def __post_init__(self) -> None:
        if not (self.half_length > 0 and self.half_width > 0):
            raise ValueError("foot layout half_length and half_width must be positive")

    def offsets(self, yaw: float = 0.0) -> Array:
        """Offsets (4, 2) of FL, FR, RL, RR in the world frame for heading ``yaw`` (rad)."""
        a, b = self.half_length, self.half_width
        local = np.array([[a, b], [a, -b], [-a, b], [-a, -b]])
        c, s = np.cos(yaw), np.sin(yaw)
        return local @ np.array([[c, s], [-s, c]])


Turn = tuple[int, tuple[float, float]]


@dataclass(frozen=True)
class AgentGait:
    """Everything about one agent's planned walk: schedule, footholds, support, COM reference.

    Attributes:
        start: initial COM position (x, y), m, world frame.
        step: advance per trot step (x, y), m, world frame (until the first turn).
        schedule: the gait schedule.
        layout: nominal foot layout.
        yaw: heading of the foot layout, rad (0 = facing +x; kept through turns).
        turns: direction changes ((domain D, step (x, y) m), …), D strictly increasing in
            3 … m_d − 2: the trot steps landing in domain D or later use the new step.
    """

    start: tuple[float, float]
    step: tuple[float, float]
    schedule: GaitSchedule
    layout: FootLayout = FootLayout()
    yaw: float = 0.0
    turns: tuple[Turn, ...] = ()

    def __post_init__(self) -> None:
        domains = [d for d, _ in self.turns]
        last = self.schedule.n_domains - 2
        if any(not 3 <= d <= last for d in domains) or domains != sorted(set(domains)):
            raise ValueError(f"turn domains must increase strictly within 3 … {last} (m_d − 2), got {domains}")

    def step_in(self, d: int) -> Array:
        """The step (x, y) m of the swing that lands in domain d: the last turn at or before d, else ``step``."""
        step = self.step
        for domain, s in self.turns:
            if domain <= d:
                step = s
        return np.asarray(step, float)

    def knots(self) -> Array:
        """COM positions (m_d − 2, 2) m of foothold indices 0 … m_d − 3 (the walk's polyline)."""
        n = self.schedule.n_domains - 3
        steps = np.array([self.step_in(k + 1) for k in range(1, n + 1)]).reshape(n, 2)
        return np.asarray(self.start, float) + np.vstack([np.zeros((1, 2)), np.cumsum(steps, axis=0)])

    @property
    def target(self) -> Array:
        """Target COM position: centre of the stop domain's contacts, start + (m_d − 3) step (m)."""
        if self.turns:
            return self.knots()[-1]
        return np.asarray(self.start, float) + (self.schedule.n_domains - 3) * np.asarray(self.step, float)

    def foothold(self, foot: int, index: int) -> Array:
        """World position (x, y) of ``foot`` on foothold ``index``, m."""
        if self.turns:
            base = self.knots()[index]
        else:
            base = np.asarray(self.start, float) + index * np.asarray(self.step, float)
        return base + self.layout.offsets(self.yaw)[foot]

    def feet(self, d: int) -> tuple[Array, Array]:
        """Lift-off and touch-down positions (4, 2) of every foot in domain d (equal in stance)."""
        lift = np.empty((4, 2))
        touch = np.empty((4, 2))
        for f in range(4):
            i0, i1 = self.schedule.foothold_index(f, d)
            lift[f], touch[f] = self.foothold(f, i0), self.foothold(f, i1)
        return lift, touch

    def support(self, d: int) -> tuple[Array, Array]:
        """Support polygon of domain d: vertices (4, 2) = foot positions, and which are active.

        The polygon is the convex hull of the active vertices: the rectangle of four feet in the
        start and stop domains, the stance diagonal's segment in trot domains.
        """
        lift, _ = self.feet(d)
        return lift, np.array(self.schedule.stance(d))

    def reference_line(self) -> tuple[Array, Array, float, float]:
        """The COM reference line: from ``p0`` at time ``t1`` to ``p1`` at ``t2`` (m, s).

        With turns the reference bends (:meth:`com_references`); this is then its chord."""
        T = self.schedule.domain_duration
        return np.asarray(self.start, float), self.target, T, (self.schedule.n_domains - 1) * T

    def com_reference(self, t: float) -> tuple[Array, Array]:
        """Desired COM position (2,) and velocity (2,) at time t (s).

        A constant-velocity line from the start (at the end of the start domain) to the target
        (at the beginning of the stop domain); at rest before and after. Aiming straight at the
        target from t = 0 diverges (docs/SUPERVISOR.md). With turns, the polyline of :meth:`knots`.
        """
        if self.turns:
            p, v = self.com_references(np.array([t]))
            return p[0], v[0]
        p0, p1, t1, t2 = self.reference_line()
        if t <= t1 or t2 <= t1:
            return (p0.copy() if t <= t1 else p1.copy()), np.zeros(2)
        if t >= t2:
            return p1.copy(), np.zeros(2)
        v = (p1 - p0) / (t2 - t1)
        return p0 + v * (t - t1), v

    def com_references(self, times: Array) -> tuple[Array, Array]:
        """Desired COM positions and velocities (len(times), 2) at ``times`` (s), as the planners use them.

        Straight walks: ``p0 + s (p1 − p0)`` with s = clip((t − t1) / (t2 − t1), 0, 1), velocity
        (p1 − p0) / (t2 − t1) strictly between t1 and t2. With turns: the polyline through :meth:`knots`,
        passed at the same pace (σ = (m_d − 3) s foothold indices), velocity its segment's slope.
        """
        p0, p1, t1, t2 = self.reference_line()
        t = np.asarray(times, float)[:, None]
        span = max(t2 - t1, 1e-12)
        s = np.clip((t - t1) / span, 0.0, 1.0)
        moving = (t > t1) & (t < t2)
        if not self.turns:
            return p0 + s * (p1 - p0), np.where(moving, (p1 - p0) / span, 0.0)
        knots = self.knots()
        n = len(knots) - 1
        sigma = s[:, 0] * n
        seg = np.minimum(np.floor(sigma).astype(int), n - 1)
        slope = knots[seg + 1] - knots[seg]
        pos = knots[seg] + (sigma - seg)[:, None] * slope
        return pos, np.where(moving, slope * n / span, 0.0)


@dataclass(frozen=True)
class TeamGait:
    """The walks of all agents of a team; all share one timing (n_g, T_s, m_d)."""

    agents: tuple[AgentGait, ...]

    def __post_init__(self) -> None:
        if not self.agents:
            raise ValueError("a team needs at least one agent")
        def timing(s: GaitSchedule) -> tuple[int, int, float]:
            return (s.n_domains, s.samples_per_domain, s.sample_time)

        for a in self.agents[1:]:
            if timing(a.schedule) != timing(self.agents[0].schedule):
                raise ValueError("all agents of a team must share n_domains, samples_per_domain and sample_time")

    @property
    def n_agents(self) -> int:
        return len(self.agents)

    @property
    def schedule(self) -> GaitSchedule:
        """The shared timing (phase of agent 1)."""
        return self.agents[0].schedule

    def targets(self) -> Array:
        """Targets (N, 2), m."""
        return np.array([a.target for a in self.agents])

    def starts(self) -> Array:
        """Start positions (N, 2), m."""
        return np.array([a.start for a in self.agents], float)
