# SPDX-License-Identifier: Apache-2.0
"""The network template of a sweep: a few numbers per grid point → a real network profile.

A template names the links it applies to (by default every wireless link: agents → supervisor,
supervisor → agents, agents → agents) and one link model for all of them::

    network:
      delay_ms: 20            # one-way delay b, ms (≥ 1 tick is always applied)
      jitter_ratio: 0.2       # jitter j = 0.2 · b (or jitter_ms: 4)
      distribution: normal    # of the delay when j > 0 (docs/NETWORK.md)
      loss: 0.1               # long-run loss rate
      loss_model: gilbert_elliott
      burst_length: 4         # mean burst of consecutive losses, messages (Gilbert–Elliott only)

:func:`template_profile` turns it into the plain-data profile that
:func:`~coloco.bus.profile_loader.parse_profile` validates; docs/SWEEPS.md has every key.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from coloco.bus.profile_loader import load_profile, parse_profile
from coloco.deploy.config.schema import build, require
from coloco.errors import ConfigError

#: The wireless links of both deployments (leader: via the supervisor; homogeneous: agent to agent).
WIRELESS_LINKS: tuple[dict[str, str], ...] = (
    {"from": "agent/*", "to": "supervisor", "key": "**"},
    {"from": "supervisor", "to": "agent/*", "key": "**"},
    {"from": "agent/*", "to": "agent/*", "key": "**"},
)


@dataclass(frozen=True)
class NetTemplate:
    """One link model applied to the template's links (ms of simulated time, probabilities in [0, 1]).

    Attributes:
        delay_ms: one-way delay b of every message, ms; 0 = the bus's minimum of 1 tick.
        jitter_ms: delay jitter j, ms (the std for ``normal``, the half-width for ``uniform``, …).
        jitter_ratio: alternatively j = ratio · b (then ``jitter_ms`` must stay 0).
        distribution: delay distribution when j > 0 (``constant`` is implied when j = 0).
        loss: long-run fraction of messages lost, [0, 1).
        loss_model: ``bernoulli`` (independent) or ``gilbert_elliott`` (bursts).
        burst_length: mean number of consecutive losses of a burst (Gilbert–Elliott), messages ≥ 1.
        duplicate: probability that a delivered message arrives twice.
        reorder: probability that a message skips the delay (needs delay_ms > 0).
        base: a profile file whose rules follow the template's (for links the template leaves alone).
    """

    delay_ms: float = 0.0
    jitter_ms: float = 0.0
    jitter_ratio: float | None = None
    distribution: Literal["uniform", "normal", "exponential", "pareto"] = "normal"
    loss: float = 0.0
    loss_model: Literal["bernoulli", "gilbert_elliott"] = "bernoulli"
    burst_length: float = 4.0
    duplicate: float = 0.0
    reorder: float = 0.0
    base: str | None = None

    def validate(self, file: str, path: str) -> None:
        def at(name: str) -> str:
            return f"{path}.{name}" if path else name

        for name in ("delay_ms", "jitter_ms"):
            require(getattr(self, name) >= 0, file, at(name), f"must be ≥ 0 ms, got {getattr(self, name)}")
        if self.jitter_ratio is not None:
            require(self.jitter_ratio >= 0, file, at("jitter_ratio"), f"must be ≥ 0, got {self.jitter_ratio}")
            require(self.jitter_ms == 0, file, at("jitter_ratio"), "give jitter_ms or jitter_ratio, not both")
        require(0 <= self.loss < 1, file, at("loss"), f"must be in [0, 1), got {self.loss}")
        require(self.burst_length >= 1, file, at("burst_length"), f"must be ≥ 1 message, got {self.burst_length}")
        if self.loss_model == "gilbert_elliott" and self.loss > 0:
            require(self.loss / (1 - self.loss) <= self.burst_length, file, at("loss"),
                    f"{self.loss} in bursts of {self.burst_length} needs P(good → bad) > 1")  # fmt: skip
        for name in ("duplicate", "reorder"):
            v = getattr(self, name)
            require(0 <= v <= 1, file, at(name), f"must be a probability in [0, 1], got {v}")

    @property
    def jitter(self) -> float:
        """The delay jitter j, ms."""
        return self.jitter_ms if self.jitter_ratio is None else self.jitter_ratio * self.delay_ms

    def link_model(self) -> dict[str, Any]:
        """The rule body (delay, loss, duplicate, reorder) in the profile format."""
        rule: dict[str, Any] = {}
        if self.delay_ms > 0 or self.jitter > 0:
            j = self.jitter
            dist = self.distribution if j else "constant"
            rule["delay"] = {"base_ms": self.delay_ms, "jitter_ms": j, "distribution": dist}
        if self.loss > 0:
            if self.loss_model == "bernoulli":
                rule["loss"] = {"bernoulli": self.loss}
            else:  # loss = p / (p + r), mean burst = 1 / r
                r = 1.0 / self.burst_length
                rule["loss"] = {"gilbert_elliott": {"p": self.loss * r / (1.0 - self.loss), "r": r}}
        if self.duplicate:
            rule["duplicate"] = self.duplicate
        if self.reorder:
            rule["reorder"] = self.reorder
        return rule

    def describe(self) -> str:
        """A short human-readable summary, e.g. ``20 ms ± 4 ms normal, 10 % gilbert_elliott (bursts of 4)``."""
        parts = [f"{self.delay_ms:g} ms" + (f" ± {self.jitter:g} ms {self.distribution}" if self.jitter else "")]
        if self.loss:
            burst = f" (bursts of {self.burst_length:g})" if self.loss_model == "gilbert_elliott" else ""
            parts.append(f"{100 * self.loss:g} % {self.loss_model}{burst}")
        return ", ".join(parts)


def build_template(data: dict[str, Any], file: str, path: str = "network") -> tuple[NetTemplate, list[dict[str, Any]]]:
    """The template and its links from a (merged) template mapping; ConfigError names ``path.field``."""
    data = dict(data)
    links = data.pop("links", [dict(link) for link in WIRELESS_LINKS])
    if not isinstance(links, list) or not links:
        raise ConfigError(file, f"{path}.links", "must be a non-empty list of {from, to, key} mappings")
    for i, link in enumerate(links):
        if not isinstance(link, dict) or not {"from", "to"} <= set(link) or not set(link) <= {"from", "to", "key"}:
            raise ConfigError(file, f"{path}.links[{i}]", "must be a mapping with from, to and optionally key")
    return build(NetTemplate, data, file, path), links


def template_profile(data: dict[str, Any], seed: int, file: str, spec_dir: str | None = None) -> dict[str, Any]:
    """The canonical profile mapping (as ``NetworkProfile.to_dict()``) of a template and a seed.

    Raises ConfigError naming ``network.<field>`` for a bad template. A relative ``base`` is read
    relative to ``spec_dir``.
    """
    template, links = build_template(data, file)
    rules = [{"from": ln["from"], "to": ln["to"], "key": ln.get("key", "**"), **template.link_model()} for ln in links]
    if template.base is not None:
        base = Path(template.base)
        if not base.is_absolute() and spec_dir is not None:
            base = Path(spec_dir) / base
        rules += load_profile(base).to_dict()["links"]
    plain = {"name": "sweep template", "description": template.describe(), "seed": seed, "links": rules}
    try:
        return parse_profile(plain, f"{file}: network").to_dict()
    except ConfigError as exc:
        raise ConfigError(file, f"network.{exc.field}", exc.reason) from None
