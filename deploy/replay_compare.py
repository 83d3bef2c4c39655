# SPDX-License-Identifier: Apache-2.0
"""Compare a replayed message body with the recorded one, field by field, and keep the largest deviations.

Each message type states how closely a replayed field must match (``Message.REPLAY_TOLERANCE``,
:class:`~coloco.bus.messages.Tolerance`): strings, integers and booleans match exactly; float
fields within their bound; wall-clock fields are never compared; solver-work counters
(``SOLVER_PATH``) are reported and compared only in an exact replay. A :class:`DeviationLedger`
keeps, per (message type, field), the largest deviation over the whole replay, so a user sees
"identical", "equal within the solver's accuracy" or "behaviour changed at tick T".
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from coloco.bus import protocol as _protocol  # noqa: F401  (registers the domain message types)
from coloco.bus.messages import REGISTRY, Message, Tolerance

Array = NDArray[np.float64]
#: A projector for a ``Tolerance.modulo`` name: (recorded body, difference) → the difference without
#: the left-out subspace (same shape).
Projector = Callable[[dict[str, Any], Array], Array]

#: Suffix of the report-only row that holds the left-out part of a ``modulo`` field.
LEFT_OUT = " (left out)"


@dataclass
class FieldDeviation:
    """The largest deviation of one field of one message type over a replay."""

    type: str
    field: str
    unit: str
    tolerance: float  # math.inf for report-only rows
    max_abs: float = 0.0
    at: str = ""  # "tick T, key#seq, element i" of the largest deviation
    compared: int = 0
    exceeded: int = 0
    first_exceeded_tick: int = -1

    @property
    def verdict(self) -> str:
        if self.exceeded:
            return f"CHANGED from tick {self.first_exceeded_tick}"
        if self.max_abs == 0.0:
            return "identical"
        return "report only" if math.isinf(self.tolerance) else "within tolerance"

    def add(self, diff: Array, tick: int, where: str) -> bool:
        """Fold one message's differences into the row; True if they exceed its bound."""
        self.compared += 1
        if not diff.size:
            return False
        err = np.abs(diff).ravel()
        i = int(np.argmax(err))
        if err[i] > self.max_abs:
            self.max_abs, self.at = float(err[i]), f"tick {tick}, {where}, element {i}"
        if err[i] > self.tolerance:
            self.exceeded += 1
            if self.first_exceeded_tick < 0:
                self.first_exceeded_tick = tick
            return True
        return False


@dataclass
class DeviationLedger:
    """Every compared field's largest deviation; the first mismatch beyond its bound."""

    exact: bool = False
    projectors: dict[str, Projector] = field(default_factory=dict)
    rows: dict[tuple[str, str], FieldDeviation] = field(default_factory=dict)
    first_mismatch: str | None = None

    def compare(self, type_name: str, recorded: dict[str, Any], replayed: dict[str, Any], tick: int,
                where: str) -> str | None:  # fmt: skip
        """Compare one message; return the first field beyond its bound (``where.field: …``), or None."""
        cls = REGISTRY.get(type_name, Message)
        first: str | None = None
        for name in sorted(set(recorded) | set(replayed)):
            if name in cls.WALL_CLOCK:
                continue
            if name not in recorded or name not in replayed:
                return f"{where}.{name} present in only one"
            problem = self._compare_field(cls, name, recorded, replayed[name], tick, where)
            first = first or problem
        if first and self.first_mismatch is None:
            self.first_mismatch = f"tick {tick}: {first}"
        return first

    def _compare_field(self, cls: type[Message], name: str, recorded: dict[str, Any], replayed: Any, tick: int,
                       where: str) -> str | None:  # fmt: skip
        rec = recorded[name]
        if not _numeric(rec) or not _numeric(replayed):
            return None if rec == replayed else f"{where}.{name}: recorded {rec!r}, replayed {replayed!r}"
        x, y = np.asarray(replayed, float), np.asarray(rec, float)
        if x.shape != y.shape:
            return f"{where}.{name}: shape {y.shape} recorded, {x.shape} replayed"
        tol = cls.REPLAY_TOLERANCE.get(name)
        if self.exact or (tol is None and name not in cls.SOLVER_PATH):
            tol = Tolerance(0.0, tol.unit if tol else "")
        elif tol is None:  # a solver-work count: reported only
            tol = Tolerance(math.inf, "count")
        diff = x - y
        if tol.modulo and not self.exact:
            kept = self.projectors[tol.modulo](recorded, diff)
            self._row(cls.TYPE, name + LEFT_OUT, tol.unit, math.inf).add(diff - kept, tick, where)
            diff = kept
        row = self._row(cls.TYPE, name, tol.unit, tol.abs_tol)
        if row.add(diff, tick, where):
            i = int(np.argmax(np.abs(diff)))
            return (f"{where}.{name}: element {i} recorded {y.ravel()[i]!r}, replayed {x.ravel()[i]!r} "
                    f"(bound {tol.abs_tol:g} {tol.unit})")  # fmt: skip
        return None

    def _row(self, type_name: str, name: str, unit: str, tolerance: float) -> FieldDeviation:
        key = (type_name, name)
        if key not in self.rows:
            self.rows[key] = FieldDeviation(type_name, name, unit, tolerance)
        return self.rows[key]

    @property
    def identical(self) -> bool:
        return all(r.max_abs == 0.0 for r in self.rows.values())

    def table(self) -> list[FieldDeviation]:
        """The rows sorted by message type and field."""
        return [self.rows[k] for k in sorted(self.rows)]


def _numeric(value: Any) -> bool:
    return isinstance(value, (list, float, int)) and not isinstance(value, bool)


def bounds_table() -> list[str]:
    """Every coloco message type's replay bounds as Markdown table lines (docs/LOGS.md holds this table)."""
    lines = ["| message type | field: bound (unit) |", "| --- | --- |"]
    for type_name, cls in sorted(REGISTRY.items()):
        if not type_name.startswith("coloco/"):
            continue
        cells = [f"`{name}`: {tol.abs_tol:g} {tol.unit}" + (" (without the shifts along the bars)"
                 if tol.modulo == "bars" else "") for name, tol in cls.REPLAY_TOLERANCE.items()]  # fmt: skip
        cells += [f"`{name}`: reported only" for name in sorted(cls.SOLVER_PATH)]
        lines.append(f"| `{type_name}` | {'; '.join(cells) or 'integers and strings only: exact'} |")
    return lines
