# SPDX-License-Identifier: Apache-2.0
"""Reading network profiles from YAML with strict validation.

A profile is a YAML mapping (every key, unit and formula in docs/NETWORK.md)::

    seed: 1
    links:
      - {from: "agent/*", to: "supervisor", delay: {base_ms: 20, jitter_ms: 5, distribution: normal},
         loss: {bernoulli: 0.05}}
      - {from: "supervisor", to: "agent/*", loss: {gilbert_elliott: {p: 0.02, r: 0.3}}}

Any unknown key, wrong type, value out of range, duplicate YAML key or unreadable file raises
:class:`~coloco.errors.ConfigError` naming the field by its dotted path, e.g.
``links[1].loss.gilbert_elliott.p`` (empty for file-level problems).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from coloco.bus.keyexpr import KeyExprError, check_expr
from coloco.bus.link_profile import (
    DISTRIBUTIONS,
    BernoulliLoss,
    Delay,
    GilbertElliottLoss,
    LinkRule,
    Loss,
    NetworkProfile,
)
from coloco.errors import ConfigError
from coloco.yaml_files import read_yaml


def load_profile(path: str | Path) -> NetworkProfile:
    """Read and validate a profile YAML file; any problem raises ConfigError naming the field."""
    source = str(path)
    data = read_yaml(path)
    if data is None:
        raise ConfigError(source, "", "empty file: a profile needs at least 'links'")
    return parse_profile(data, source)


def parse_profile(data: Any, source: str = "<profile>") -> NetworkProfile:
    """Validate plain data (as read from YAML) into a profile; ``source`` names it in errors."""
    top = _mapping(source, "", data, required=("links",), optional=("seed", "name", "description"))
    links = top["links"]
    if not isinstance(links, list):
        raise ConfigError(source, "links", f"must be a list of rules, got {_kind(links)}")
    return NetworkProfile(
        links=tuple(_rule(source, f"links[{i}]", item) for i, item in enumerate(links)),
        seed=_seed(source, "seed", top.get("seed", 0)),
        name=_string(source, "name", top.get("name", "")),
        description=_string(source, "description", top.get("description", "")),
    )


def _rule(src: str, path: str, value: Any) -> LinkRule:
    m = _mapping(src, path, value, required=("from", "to"), optional=("key", "delay", "loss", "duplicate", "reorder"))
    delay = _delay(src, f"{path}.delay", m["delay"]) if "delay" in m else None
    reorder = _probability(src, f"{path}.reorder", m.get("reorder", 0.0))
    if reorder > 0.0 and delay is None:
        raise ConfigError(src, f"{path}.reorder", "needs a delay (reordered messages skip the delay)")
    return LinkRule(
        sender=_pattern(src, f"{path}.from", m["from"]),
        receiver=_pattern(src, f"{path}.to", m["to"]),
        key=_pattern(src, f"{path}.key", m.get("key", "**")),
        delay=delay,
        loss=_loss(src, f"{path}.loss", m["loss"]) if "loss" in m else None,
        duplicate=_probability(src, f"{path}.duplicate", m.get("duplicate", 0.0)),
        reorder=reorder,
    )


def _delay(src: str, path: str, value: Any) -> Delay:
    m = _mapping(src, path, value, required=("base_ms",), optional=("jitter_ms", "distribution", "pareto_shape"))
    base = _number(src, f"{path}.base_ms", m["base_ms"])
    jitter = _number(src, f"{path}.jitter_ms", m.get("jitter_ms", 0.0))
    dist = m.get("distribution", "uniform" if jitter > 0.0 else "constant")
    if dist not in DISTRIBUTIONS:
        reason = f"unknown distribution {dist!r} (one of {', '.join(DISTRIBUTIONS)})"
        raise ConfigError(src, f"{path}.distribution", reason)
    if dist == "constant" and jitter > 0.0:
        raise ConfigError(src, f"{path}.jitter_ms", "must be 0 with distribution constant")
    if "pareto_shape" in m and dist != "pareto":
        raise ConfigError(src, f"{path}.pareto_shape", f"only allowed with distribution pareto, not {dist}")
    shape = _number(src, f"{path}.pareto_shape", m.get("pareto_shape", 3.0))
    if shape <= 2.0:
        raise ConfigError(src, f"{path}.pareto_shape", f"must be > 2 (finite variance), got {shape}")
    return Delay(base_ms=base, jitter_ms=jitter, distribution=dist, pareto_shape=shape)


def _loss(src: str, path: str, value: Any) -> Loss:
    m = _mapping(src, path, value, required=(), optional=("bernoulli", "gilbert_elliott"))
    if len(m) != 1:
        raise ConfigError(src, path, "needs exactly one of 'bernoulli', 'gilbert_elliott'")
    if "bernoulli" in m:
        return BernoulliLoss(_probability(src, f"{path}.bernoulli", m["bernoulli"]))
    path = f"{path}.gilbert_elliott"
    ge = m["gilbert_elliott"]
    for netem_name, ours in (("h", "loss_bad"), ("k", "loss_good")):
        if isinstance(ge, dict) and netem_name in ge:
            raise ConfigError(src, f"{path}.{netem_name}", f"unknown key; use {ours} (= 1 - {netem_name} in netem)")
    g = _mapping(src, path, ge, required=("p", "r"), optional=("loss_bad", "loss_good"))
    loss = GilbertElliottLoss(
        p=_probability(src, f"{path}.p", g["p"]),
        r=_probability(src, f"{path}.r", g["r"]),
        loss_bad=_probability(src, f"{path}.loss_bad", g.get("loss_bad", 1.0)),
        loss_good=_probability(src, f"{path}.loss_good", g.get("loss_good", 0.0)),
    )
    if loss.p + loss.r == 0.0:
        raise ConfigError(src, f"{path}.r", "p and r are both 0: the chain has no stationary state")
    return loss


def _mapping(src: str, path: str, value: Any, required: tuple[str, ...], optional: tuple[str, ...]) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ConfigError(src, path, f"must be a mapping, got {_kind(value)}")
    allowed = required + optional
    for key in value:
        if not isinstance(key, str) or key not in allowed:
            raise ConfigError(src, _join(path, str(key)), f"unknown key (allowed: {', '.join(allowed)})")
    for key in required:
        if key not in value:
            raise ConfigError(src, _join(path, key), "missing (required)")
    return value


def _number(src: str, path: str, value: Any) -> float:
    """A finite number ≥ 0."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        hint = " (YAML 1.1 needs a dot: write 1.0e-3, not 1e-3)" if isinstance(value, str) and _is_float(value) else ""
        raise ConfigError(src, path, f"must be a number, got {_kind(value)}{hint}")
    if not math.isfinite(value) or value < 0:
        raise ConfigError(src, path, f"must be a finite number >= 0, got {value}")
    return float(value)


def _probability(src: str, path: str, value: Any) -> float:
    p = _number(src, path, value)
    if p > 1.0:
        raise ConfigError(src, path, f"must be a probability in [0, 1], got {value}")
    return p


def _seed(src: str, path: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < 2**64:
        raise ConfigError(src, path, f"must be an integer in [0, 2**64), got {value!r}")
    return value


def _string(src: str, path: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ConfigError(src, path, f"must be a string, got {_kind(value)}")
    return value


def _pattern(src: str, path: str, value: Any) -> str:
    try:
        return check_expr(_string(src, path, value))
    except KeyExprError as exc:
        raise ConfigError(src, path, str(exc)) from None


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _kind(value: Any) -> str:
    names = {dict: "a mapping", list: "a list", str: "a string", bool: "a boolean", type(None): "nothing"}
    return f"{names.get(type(value), type(value).__name__)} {value!r}"[:80]


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
