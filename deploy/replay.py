# SPDX-License-Identifier: Apache-2.0
"""Replay: feed a component the inputs a log recorded and compare its outputs with the log's.

A fresh instance of the role (built from the scenario stored in the log's metadata) is driven
tick by tick with exactly the deliveries the log says it received — each message's recorded
delivery ticks to that receiver, duplicates included, in the transports' canonical order — and
every message it publishes is compared with what the original instance published at that tick:
same key, same type, same body. Fields that hold wall-clock timings (each message type's
``WALL_CLOCK`` fields, e.g. ``event_ms``) cannot repeat and are left out of the comparison. The first difference is
reported with its tick, key, sequence number and field.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from coloco.bus.envelope import Envelope
from coloco.bus.log_reader import LogReader, iter_sent
from coloco.bus.messages import REGISTRY, decode_message
from coloco.bus.role import Delivery
from coloco.deploy.assemble import build_role
from coloco.deploy.scenario import Scenario, parse_scenario
from coloco.errors import ConfigError


def wall_clock_fields(type_name: str) -> frozenset[str]:
    """The fields of message type ``type_name`` that hold wall-clock measurements (never compared)."""
    cls = REGISTRY.get(type_name)
    return cls.WALL_CLOCK if cls is not None else frozenset()


@dataclass
class ReplayResult:
    """Outcome of a replay: how much was compared and the first mismatch, if any."""

    component: str
    ticks: int
    inputs: int
    outputs_compared: int
    mismatch: str | None = None

    @property
    def ok(self) -> bool:
        return self.mismatch is None


def scenario_from_log(path: str | Path) -> Scenario:
    """The scenario stored in a log's run metadata (written by coloco launch)."""
    path = Path(path)
    reader = LogReader(path)
    for _ in reader.records():
        pass
    meta = reader.metadata.get("coloco.run")
    if not meta or not meta.get("scenario"):
        raise ConfigError(str(path), "metadata", "the log holds no scenario (was it written by coloco launch?)")
    return parse_scenario(yaml.safe_load(meta["scenario"]), f"{path}#scenario")


def _differs(a: Any, b: Any, tol: float, where: str, skip: frozenset[str] = frozenset()) -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in skip:
                continue
            if k not in a or k not in b:
                return f"{where}.{k} present in only one"
            d = _differs(a[k], b[k], tol, f"{where}.{k}")
            if d:
                return d
        return None
    if isinstance(a, (list, float, int)) and isinstance(b, (list, float, int)) and not isinstance(a, bool):
        x, y = np.asarray(a, float), np.asarray(b, float)
        if x.shape != y.shape:
            return f"{where}: shape {x.shape} vs {y.shape}"
        err = np.abs(x - y)
        if err.size and float(err.max()) > tol:
            i = int(np.argmax(err))
            return f"{where}: element {i} recorded {y.ravel()[i]!r}, replayed {x.ravel()[i]!r}"
        return None
    return None if a == b else f"{where}: recorded {b!r}, replayed {a!r}"


def replay(path: str | Path, component: str, tolerance: float = 0.0) -> ReplayResult:
    """Replay ``component`` (a role name such as ``supervisor`` or ``agent/2``) from the log at ``path``."""
    path = Path(path)
    scenario = scenario_from_log(path)
    try:
        role = build_role(scenario, component)
    except ValueError as exc:
        raise ConfigError(str(path), "component", str(exc)) from None
    inputs: dict[int, list[tuple[tuple, Envelope, int]]] = defaultdict(list)
    outputs: dict[int, list[Envelope]] = defaultdict(list)
    last_tick = 0
    for env, _raw, fates in iter_sent(path):
        last_tick = max(last_tick, env.tick)
        if env.sender == component:
            outputs[env.tick].append(env)
        for copy, tick in enumerate(fates.get(component, [])):
            inputs[tick].append(((env.tick, env.sender, env.key, env.seq, copy), env, copy))
    result = ReplayResult(component, 0, sum(len(v) for v in inputs.values()), 0)
    try:
        for tick in range(last_tick + 1):
            batch = sorted(inputs.pop(tick, []), key=lambda item: item[0])
            inbox = [Delivery(env, decode_message(env), tick, copy) for _, env, copy in batch]
            produced = role.on_tick(tick, inbox)
            recorded = sorted(outputs.pop(tick, []), key=lambda e: (e.key, e.seq))
            mine = sorted(((p.key, i, p) for i, p in enumerate(produced)), key=lambda kp: (kp[0], kp[1]))
            result.ticks = tick + 1
            if len(mine) != len(recorded):
                keys = sorted({p.key for _, _, p in mine} ^ {e.key for e in recorded})
                result.mismatch = (f"tick {tick}: replayed {len(mine)} messages, recorded {len(recorded)} "
                                   f"(keys differing: {', '.join(keys) or 'none, counts differ'})")  # fmt: skip
                return result
            for (key, _, pub), env in zip(mine, recorded, strict=True):
                if key != env.key or env.type != pub.message.TYPE:
                    result.mismatch = (f"tick {tick}: replayed {key} ({pub.message.TYPE}), "
                                       f"recorded {env.key} ({env.type})")  # fmt: skip
                    return result
                diff = _differs(pub.message.to_body(), env.body, tolerance, f"{env.key}#{env.seq}",
                                wall_clock_fields(env.type))  # fmt: skip
                if diff:
                    result.mismatch = f"tick {tick}: {diff}"
                    return result
                result.outputs_compared += 1
            if role.finished:
                break
    finally:
        role.close()
    return result
