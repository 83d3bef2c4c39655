# SPDX-License-Identifier: Apache-2.0
"""Plottable numeric series (JSON messages with a JSON schema) and their schemas.

Every series message has ``t`` (simulated s) and numbers whose names are the plot paths, e.g.
``/agent/1/outputs.y_x`` or ``/links/agent1_to_supervisor/com/agent/1.delay_ms``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache


@dataclass(frozen=True)
class SeriesSchema:
    """A JSON schema by name: ``numbers`` are required numeric fields (besides ``t``); ``optional``
    numeric fields may be absent (e.g. a dropped message has no delay); ``strings`` are text fields."""

    name: str
    numbers: tuple[str, ...]
    optional: tuple[str, ...] = ()
    strings: tuple[str, ...] = ()
    description: str = ""

    def json_schema(self) -> dict:
        props: dict[str, dict] = {"t": {"type": "number", "description": "simulated time, s"}}
        props |= {n: {"type": "number"} for n in (*self.numbers, *self.optional)}
        props |= {n: {"type": "string"} for n in self.strings}
        return {"title": self.name, "description": self.description, "type": "object", "properties": props,
                "required": ["t", *self.numbers, *self.strings], "additionalProperties": False}

    def data(self) -> bytes:
        return json.dumps(self.json_schema(), sort_keys=True).encode()


OUTPUTS = SeriesSchema(
    "coloco.AgentOutputs", ("y_x", "y_y", "y_z", "delta_norm", "fallback", "domain", "iterations"),
    strings=("status",),
    description="Whole-body controller tick: COM virtual constraints y = h0(q) − hd(t) (m), ‖δ‖ (−1 on a fallback "
                "tick), fallback 1/0, QP iterations and PIQP status.")
LINK = SeriesSchema(
    "coloco.LinkFate", ("sent_tick", "dropped", "copies", "sent_total", "dropped_total"), optional=("delay_ms",),
    strings=("key",),
    description="One message on one emulated link: dropped 1/0, delay of its first copy (simulated ms; absent "
                "when dropped), copies delivered, and running totals; t is the send time.")
PLANNER = SeriesSchema(
    "coloco.PlannerEvent", ("sample", "solved", "event_ms", "solve_ms", "state_age_ms"), strings=("status",),
    description="One MPC event: solved 1/0, wall ms of the event and of the solver call, age of the oldest input "
                "state (simulated ms).")


@cache
def torques(joints: tuple[str, ...]) -> SeriesSchema:
    """Joint torques after the gearbox (N·m), one field per joint name."""
    return SeriesSchema("coloco.JointTorques", joints, description="Commanded joint torques, N·m, by joint name.")


@cache
def bars(n_bars: int) -> SeriesSchema:
    """Force each bar carries (N), ``bar_1`` … ``bar_B`` (full order: mean pivot force; reduced order:
    |λ| times the agents' distance)."""
    return SeriesSchema("coloco.BarForces", tuple(f"bar_{k + 1}" for k in range(n_bars)),
                        description="Force carried by each bar, N.")


def numbers(values: Iterable[tuple[str, float]]) -> dict[str, float]:
    """Plain-float fields (numpy scalars become floats)."""
    return {k: float(v) for k, v in values}
