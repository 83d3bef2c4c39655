# SPDX-License-Identifier: Apache-2.0
"""Which runs of a sweep one invocation starts, and in what order (``--only``, ``--order``; docs/SWEEPS.md).

``--only KEY=LABEL[,LABEL…]`` (repeatable) starts only the runs whose row matches every given key —
an axis path of the spec compared with the row's value *label* (empty = the row's block lacks the axis),
``block`` (the grid block index from 0, as in ``figures: blocks``) or ``seed`` — and any one of its
labels. It selects what runs, never what is reported: finished runs outside the selection are still
resumed into the tables, unfinished ones are left out of them (as in an interrupted sweep). The run
keys and folders are those of the full spec, so a later invocation without ``--only`` resumes them.

``--order seed`` (the default) starts every grid point's first seed, then the second, …
(:func:`coloco.deploy.sweeps.sweep.seed_major`); ``--order point`` starts all seeds of one grid point
before the next, in grid order, so a sweep cut off part-way holds whole points instead of whole seeds.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from coloco.deploy.sweeps.sweep_spec import RunSpec, SweepSpec

#: The keys of ``--only`` that are not axes.
BLOCK, SEED = "block", "seed"
ORDERS = ("seed", "point")


class SelectionError(ValueError):
    """An ``--only`` item that names no axis, block or seed of the spec, or a label it does not have."""


@dataclass(frozen=True)
class Selection:
    """Key → accepted labels; a run is selected iff, for every key, one of its rows has an accepted label.
    No keys = every run."""

    wanted: dict[str, frozenset[str]] = field(default_factory=dict)

    def row_matches(self, run: RunSpec) -> bool:
        """Whether this row (grid point × seed) matches every key."""
        return all(_value(run, key) in labels for key, labels in self.wanted.items())

    def __bool__(self) -> bool:
        return bool(self.wanted)


def _value(run: RunSpec, key: str) -> str:
    if key == BLOCK:
        return str(run.point.block)
    if key == SEED:
        return str(run.seed)
    return run.point.labels().get(key, "")


def parse_only(items: Sequence[str], spec: SweepSpec, runs: Iterable[RunSpec]) -> Selection:
    """The selection of ``--only`` items ``KEY=LABEL[,LABEL…]``; a key given twice accepts either's labels.

    Raises :class:`SelectionError` for a malformed item, a key that is neither an axis of ``spec`` nor
    ``block`` / ``seed``, or a label that no row of ``runs`` has for that key (a typo would otherwise
    select nothing).
    """
    runs = list(runs)
    wanted: dict[str, set[str]] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise SelectionError(f"--only {item!r}: expected KEY=LABEL[,LABEL…], e.g. deployment=leader")
        if key not in (BLOCK, SEED) and key not in spec.axes:
            known = ", ".join([*spec.axes, BLOCK, SEED])
            raise SelectionError(f"--only {item!r}: {key!r} is not an axis of {spec.name} (known: {known})")
        labels = {label.strip() for label in text.split(",")}
        present = {_value(r, key) for r in runs}
        unknown = sorted(labels - present)
        if unknown:
            raise SelectionError(f"--only {item!r}: no row has {key}={unknown[0]!r} (its labels: "
                                 f"{', '.join(sorted(present, key=_natural))})")  # fmt: skip
        wanted.setdefault(key, set()).update(labels)
    return Selection({k: frozenset(v) for k, v in wanted.items()})


def _natural(label: str) -> tuple[int, float | str]:
    try:
        return (0, float(label))
    except ValueError:
        return (1, label)


def selected_keys(runs: Iterable[RunSpec], selection: Selection) -> set[str]:
    """The keys of the runs to start: those with at least one matching row (rows sharing a run share its key)."""
    return {r.key for r in runs if selection.row_matches(r)}


def start_order(runs: Sequence[RunSpec], seeds: Sequence[int], order: str) -> list[RunSpec]:
    """``runs`` (given in grid order, each grid point's seeds together) in the order they should start."""
    if order not in ORDERS:
        raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
    if order == "point":
        return list(runs)
    rank = {seed: i for i, seed in enumerate(seeds)}
    return sorted(runs, key=lambda r: rank[r.seed])  # stable: grid order within a seed
