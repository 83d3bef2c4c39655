# SPDX-License-Identifier: Apache-2.0
"""Network profiles: which emulated delay, loss, duplication and reordering applies to which link.

The data model, with the closed-form expectations of each distribution and loss model. A link
is (sender role, receiver role, relative key); the first rule whose three patterns match it applies,
a link no rule matches is ideal. Times are in ms of simulated time (1 tick = 1 ms). Profiles are
read and validated by :mod:`coloco.bus.profile_loader`; the format is in docs/NETWORK.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from statistics import NormalDist
from typing import Any

from coloco.bus.keyexpr import matches as key_matches

#: Delay distributions, see :class:`Delay`.
DISTRIBUTIONS = ("constant", "uniform", "normal", "exponential", "pareto")

_STD_NORMAL = NormalDist()


@dataclass(frozen=True)
class Delay:
    """One-way delay d ≥ 0 of a link, ms, before rounding to ticks (b = ``base_ms``, j = ``jitter_ms``).

    - ``constant``: d = b.
    - ``uniform``: d ~ U[max(0, b − j), b + j].
    - ``normal``: d ~ N(b, j²) conditioned on d ≥ 0 (truncated and renormalised, not clamped).
    - ``exponential``: d = b + X, X ~ Exp with mean j (b is the minimum delay).
    - ``pareto``: d = b + X, X ~ Lomax (Pareto II) with shape α = ``pareto_shape`` > 2 and mean j,
      i.e. P(X > x) = (1 + x/s)^(−α) with s = j (α − 1).
    """

    base_ms: float = 0.0
    jitter_ms: float = 0.0
    distribution: str = "constant"
    pareto_shape: float = 3.0

    def sample_ms(self, u: float) -> float:
        """The delay for a uniform draw ``u`` in (0, 1) (inverse CDF), ms."""
        b, j = self.base_ms, self.jitter_ms
        if j == 0.0 or self.distribution == "constant":
            return b
        if self.distribution == "uniform":
            low = max(0.0, b - j)
            return low + u * (b + j - low)
        if self.distribution == "normal":  # W ~ N(0, 1) restricted to W ≤ b/j, d = b − j W ≥ 0
            return max(0.0, b - j * _STD_NORMAL.inv_cdf(u * _STD_NORMAL.cdf(b / j)))
        if self.distribution == "exponential":
            return b - j * math.log(u)
        alpha = self.pareto_shape
        return b + j * (alpha - 1.0) * (u ** (-1.0 / alpha) - 1.0)

    @property
    def mean_ms(self) -> float:
        """Expected delay, ms (closed form, before rounding to ticks)."""
        return self._moments()[0]

    @property
    def std_ms(self) -> float:
        """Standard deviation of the delay, ms (closed form, before rounding to ticks)."""
        return self._moments()[1]

    def _moments(self) -> tuple[float, float]:
        b, j = self.base_ms, self.jitter_ms
        if j == 0.0 or self.distribution == "constant":
            return b, 0.0
        if self.distribution == "uniform":
            low = max(0.0, b - j)
            return (low + b + j) / 2.0, (b + j - low) / math.sqrt(12.0)
        if self.distribution == "normal":
            a = -b / j
            lam = _STD_NORMAL.pdf(a) / _STD_NORMAL.cdf(-a)
            return b + j * lam, j * math.sqrt(1.0 + a * lam - lam * lam)
        if self.distribution == "exponential":
            return b + j, j
        alpha = self.pareto_shape
        return b + j, j * math.sqrt(alpha / (alpha - 2.0))

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"base_ms": self.base_ms, "jitter_ms": self.jitter_ms, "distribution": self.distribution}
        if self.distribution == "pareto":
            out["pareto_shape"] = self.pareto_shape
        return out


@dataclass(frozen=True)
class BernoulliLoss:
    """Each message lost independently with probability ``p``."""

    p: float

    @property
    def loss_rate(self) -> float:
        return self.p

    def to_dict(self) -> dict[str, Any]:
        return {"bernoulli": self.p}


@dataclass(frozen=True)
class GilbertElliottLoss:
    """Two-state Markov chain (good, bad) along a link's successive seq.

    ``p`` = P(good → bad), ``r`` = P(bad → good) per message; a message is lost with probability
    ``loss_bad`` in the bad state and ``loss_good`` in the good state. The chain starts in its
    stationary distribution, so the loss rate is the same at every seq.
    """

    p: float
    r: float
    loss_bad: float = 1.0
    loss_good: float = 0.0

    @property
    def stationary_bad(self) -> float:
        """P(bad) = p / (p + r)."""
        return self.p / (self.p + self.r)

    @property
    def loss_rate(self) -> float:
        """Long-run fraction of messages lost: (p·loss_bad + r·loss_good) / (p + r)."""
        return self.stationary_bad * self.loss_bad + (1.0 - self.stationary_bad) * self.loss_good

    @property
    def mean_bad_run(self) -> float:
        """Mean number of successive messages in the bad state, 1/r (the mean loss burst when
        loss_bad = 1 and loss_good = 0); ``inf`` when r = 0."""
        return math.inf if self.r == 0.0 else 1.0 / self.r

    @property
    def mean_good_run(self) -> float:
        """Mean number of successive messages in the good state, 1/p; ``inf`` when p = 0."""
        return math.inf if self.p == 0.0 else 1.0 / self.p

    def to_dict(self) -> dict[str, Any]:
        return {"gilbert_elliott": {"p": self.p, "r": self.r, "loss_bad": self.loss_bad, "loss_good": self.loss_good}}


Loss = BernoulliLoss | GilbertElliottLoss


@dataclass(frozen=True)
class LinkRule:
    """Link model for the links (sender, receiver, key) its three patterns match.

    The patterns are key expressions (:mod:`coloco.bus.keyexpr`): ``/``-separated chunks, a ``*``
    chunk matches exactly one chunk (``agent/*`` matches ``agent/1``), a ``**`` chunk any number,
    zero included (``plan/**`` matches ``plan`` and ``plan/a/b``).
    """

    sender: str
    receiver: str
    key: str = "**"
    delay: Delay | None = None
    loss: Loss | None = None
    duplicate: float = 0.0
    reorder: float = 0.0

    def matches(self, sender: str, receiver: str, key: str) -> bool:
        return key_matches(self.sender, sender) and key_matches(self.receiver, receiver) and key_matches(self.key, key)

    @property
    def loss_rate(self) -> float:
        return 0.0 if self.loss is None else self.loss.loss_rate

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"from": self.sender, "to": self.receiver, "key": self.key}
        if self.delay is not None:
            out["delay"] = self.delay.to_dict()
        if self.loss is not None:
            out["loss"] = self.loss.to_dict()
        if self.duplicate:
            out["duplicate"] = self.duplicate
        if self.reorder:
            out["reorder"] = self.reorder
        return out


@dataclass(frozen=True)
class NetworkProfile:
    """A seed and the ordered link rules; the first matching rule applies, no match = ideal link."""

    links: tuple[LinkRule, ...] = ()
    seed: int = 0
    name: str = ""
    description: str = ""

    def rule_for(self, sender: str, receiver: str, key: str) -> tuple[int, LinkRule] | None:
        """The index and rule that applies to a link, or None (ideal link)."""
        for index, rule in enumerate(self.links):
            if rule.matches(sender, receiver, key):
                return index, rule
        return None

    def with_seed(self, seed: int) -> NetworkProfile:
        """The same profile with another seed (e.g. for a sweep)."""
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
            raise ValueError(f"seed must be an integer in [0, 2**64), got {seed!r}")
        return replace(self, seed=seed)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form that :func:`parse_profile` reads back to an equal profile."""
        links = [rule.to_dict() for rule in self.links]
        return {"name": self.name, "description": self.description, "seed": self.seed, "links": links}
