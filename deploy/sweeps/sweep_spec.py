# SPDX-License-Identifier: Apache-2.0
"""Sweep spec files: a base scenario, overrides, a grid of axes and seeds, strictly validated.

An axis is a dotted path with its values. Paths name a scenario field (``deployment``,
``comms.plan_lead_ms``, ``agents[0].payload_kg``; a mapping value is merged into a mapping field,
e.g. ``comms: {predict_stale: false, plan_lead_ms: 0}``), a field of the network template
(``net.delay_ms``, ``net.loss``, …; :mod:`coloco.deploy.sweeps.sweep_net`), or ``scenario`` (another
scenario file). Values are a list (labelled by their text) or a mapping label → value. A grid is
one block of axes or a list of blocks; each block is a Cartesian product and the grid is their
union, in order. Every key is in docs/SWEEPS.md. Example::

    name: delay-n2
    scenario: ../scenarios/paper-n2.yaml
    seeds: [0, 1, 2]
    network: {jitter_ratio: 0.2}
    grid:
      deployment: [leader, homogeneous]
      net.delay_ms: [0, 10, 20, 50]
"""

from __future__ import annotations

import copy
import dataclasses
import re
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args, get_origin, get_type_hints

from coloco.deploy.config.scenario import Scenario
from coloco.deploy.config.schema import build, load_yaml, require
from coloco.deploy.sweeps.sweep_net import NetTemplate, build_template
from coloco.errors import ConfigError

#: The axis that swaps the base scenario file.
SCENARIO_AXIS = "scenario"
#: Prefix of the axes into the network template.
NET_PREFIX = "net"
#: Scenario fields no override may set (the run's seed comes from ``seeds``; ``source`` is coloco's).
RESERVED_FIELDS = ("seed", "source")

_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")


@dataclass(frozen=True)
class AxisValue:
    """One value of an axis and its label (the text in tables, folder labels and legends)."""

    label: str
    value: Any


@dataclass(frozen=True)
class Axis:
    """A dotted path and its values, in order."""

    path: str
    values: tuple[AxisValue, ...]

    @property
    def numeric(self) -> bool:
        """Whether every value is a number (such an axis can be a figure's x axis)."""
        return all(isinstance(v.value, int | float) and not isinstance(v.value, bool) for v in self.values)


@dataclass(frozen=True)
class FigureSpec:
    """A figure: metrics versus the numeric axis ``x``, or (``kind: outcomes``) every run's outcome.

    Attributes:
        kind: ``metrics`` (success rate, final error, arrival, tracking versus ``x``) or ``outcomes``
            (one cell per grid point × seed, coloured by outcome: which seeds fail, and whether the
            same ones fail across grid points; ``x``, ``lines``, ``log_x`` do not apply).
        x: a numeric axis (``metrics``).
        lines: axes whose value combinations are the lines (default: every other axis that varies).
        columns: an axis with one column of panels per value (optional).
        name: file stem (default ``fig-<x>``).
        title: figure title (default: the sweep's name).
        log_x: logarithmic x axis (symlog, linear below the smallest positive x).
        blocks: indices of the grid blocks whose rows are used (default: every block with ``x``).
    """

    x: str = ""
    kind: Literal["metrics", "outcomes"] = "metrics"
    lines: tuple[str, ...] = ()
    columns: str | None = None
    name: str | None = None
    title: str = ""
    log_x: bool = False
    blocks: tuple[int, ...] = ()


@dataclass(frozen=True)
class _Options:
    """The plain keys of a spec file (``overrides``, ``network`` and ``grid`` are read separately)."""

    name: str
    scenario: str
    description: str = ""
    seeds: tuple[int, ...] = (0,)
    transport: Literal["memory", "processes"] = "memory"
    keep_logs: bool = True
    keep_trajectories: bool = True
    plots: bool = False
    figures: tuple[FigureSpec, ...] = ()
    pools: tuple[tuple[str, ...], ...] = ()

    def validate(self, file: str, path: str) -> None:
        require(bool(self.name.strip()), file, "name", "must not be empty")
        require(bool(self.seeds), file, "seeds", "needs at least one seed")
        require(len(set(self.seeds)) == len(self.seeds), file, "seeds", "seeds must be distinct")
        for i, s in enumerate(self.seeds):
            require(0 <= s < 2**63, file, f"seeds[{i}]", f"must be in [0, 2**63), got {s}")


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep spec. Paths are absolute; ``network`` is the raw template mapping or None."""

    file: str
    name: str
    scenario: str
    description: str
    seeds: tuple[int, ...]
    transport: Literal["memory", "processes"]
    keep_logs: bool
    keep_trajectories: bool
    plots: bool
    overrides: tuple[tuple[str, Any], ...]
    network: dict[str, Any] | None
    blocks: tuple[tuple[Axis, ...], ...]
    figures: tuple[FigureSpec, ...]
    #: Pooled tables: each lists the axes it keeps; its rows pool every run over the other axes and the seeds
    #: (e.g. the success rate of a planner × arm stiffness over all scenarios and ground profiles).
    pools: tuple[tuple[str, ...], ...] = ()

    @property
    def axes(self) -> tuple[str, ...]:
        """Every axis path of every block, in order of first appearance."""
        seen: dict[str, None] = {}
        for block in self.blocks:
            for axis in block:
                seen.setdefault(axis.path, None)
        return tuple(seen)

    def axis(self, path: str) -> list[Axis]:
        """The blocks' axes called ``path``."""
        return [a for block in self.blocks for a in block if a.path == path]

    @property
    def uses_template(self) -> bool:
        """Whether runs get their profile from the network template (rather than the scenario's)."""
        return self.network is not None or any(p.split(".")[0] == NET_PREFIX for p in self.axes)

    @property
    def spec_dir(self) -> Path:
        return Path(self.file).resolve().parent


@dataclass(frozen=True)
class GridPoint:
    """One combination of axis values: ``choices`` = (axis path, value) in the block's order."""

    block: int
    choices: tuple[tuple[str, AxisValue], ...]

    @property
    def label(self) -> str:
        """``axis=label, …`` (``base`` for a grid without axes)."""
        return ", ".join(f"{p}={v.label}" for p, v in self.choices) or "base"

    def labels(self) -> dict[str, str]:
        return {p: v.label for p, v in self.choices}


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs, picklable: the resolved scenario mapping, profile and seed.

    ``error`` is set (and nothing is run) when the grid point does not resolve to a valid scenario
    or profile. ``key`` is a short hash of (scenario, profile, seed).
    """

    key: str
    label: str
    point: GridPoint
    seed: int
    scenario_file: str
    scenario: dict[str, Any]
    profile: dict[str, Any] | None
    transport: Literal["memory", "processes"] = "memory"
    run_dir: str = ""
    keep_logs: bool = True
    keep_trajectories: bool = True
    plots: bool = False
    commit: str = "unknown"
    error: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)


# -- paths ---------------------------------------------------------------------------------------
def parse_path(path: str) -> list[str | int]:
    """``agents[0].payload_kg`` → ``["agents", 0, "payload_kg"]``; ValueError if malformed."""
    tokens: list[str | int] = []
    for part in path.split("."):
        m = _TOKEN.fullmatch(part)
        if m is None:
            raise ValueError(f"malformed path {path!r}: use names, dots and [index], e.g. agents[0].payload_kg")
        tokens.append(m.group(1))
        tokens += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return tokens


def check_scenario_path(path: str, file: str, where: str) -> list[str | int]:
    """The tokens of dotted ``path`` if it names a scenario field; else ConfigError(file, where, …)."""
    try:
        tokens = parse_path(path)
    except ValueError as exc:
        raise ConfigError(file, where, str(exc)) from None
    _check_scenario_path(tokens, file, where)
    return tokens


def _check_scenario_path(tokens: list[str | int], file: str, where: str) -> None:
    """Raise ConfigError unless ``tokens`` name a field of the scenario schema."""
    hint: Any = Scenario
    for i, tok in enumerate(tokens):
        hint = _strip_optional(hint)
        if isinstance(tok, str):
            if not dataclasses.is_dataclass(hint):
                raise ConfigError(file, where, f"{_show(tokens[:i])} is not a mapping, it has no field {tok!r}")
            names = [f.name for f in dataclasses.fields(hint)]
            if tok not in names:
                raise ConfigError(file, where, f"{_show(tokens[: i + 1])} is not a scenario field (known: "
                                  f"{', '.join(n for n in names if n not in RESERVED_FIELDS)})")  # fmt: skip
            if i == 0 and tok in RESERVED_FIELDS:
                raise ConfigError(file, where, f"{tok!r} cannot be overridden" +
                                  (" (each run's seed comes from 'seeds')" if tok == "seed" else ""))  # fmt: skip
            hint = get_type_hints(hint)[tok]
        else:
            if get_origin(hint) is not tuple:
                raise ConfigError(file, where, f"{_show(tokens[:i])} is not a list, it cannot take [{tok}]")
            args = get_args(hint)
            if len(args) == 2 and args[1] is Ellipsis:
                hint = args[0]
            elif tok < len(args):
                hint = args[tok]
            else:
                raise ConfigError(file, where, f"{_show(tokens[:i])} has {len(args)} entries, no [{tok}]")


def _strip_optional(hint: Any) -> Any:
    """``X | None`` → ``X``; anything else unchanged."""
    if get_origin(hint) not in (typing.Union, types.UnionType):
        return hint
    (inner,) = [a for a in get_args(hint) if a is not type(None)]
    return inner


def _show(tokens: list[str | int]) -> str:
    out = ""
    for tok in tokens:
        out += f"[{tok}]" if isinstance(tok, int) else (f".{tok}" if out else tok)
    return out or "the scenario"


def set_path(data: dict[str, Any], tokens: list[str | int], value: Any) -> None:
    """Set ``value`` at ``tokens`` in nested ``data`` (in place); a mapping merges into a mapping.

    Missing mappings on the way are created; a list index out of range raises ValueError.
    """
    node: Any = data
    for i, tok in enumerate(tokens):
        last = i == len(tokens) - 1
        if isinstance(tok, int):
            if not isinstance(node, list) or not 0 <= tok < len(node):
                size = len(node) if isinstance(node, list) else 0
                raise ValueError(f"{_show(tokens[:i])} has {size} entries, no [{tok}]")
            if last:
                node[tok] = merge(node[tok], value)
            else:
                node = node[tok]
            continue
        if not isinstance(node, dict):
            raise ValueError(f"{_show(tokens[:i])} is not a mapping")
        if last:
            node[tok] = merge(node.get(tok), value)
        else:
            if node.get(tok) is None:
                node[tok] = [] if isinstance(tokens[i + 1], int) else {}
            node = node[tok]


def merge(old: Any, new: Any) -> Any:
    """``new`` deep-merged into a copy of ``old`` when both are mappings, else a copy of ``new``."""
    if isinstance(old, dict) and isinstance(new, dict):
        out = copy.deepcopy(old)
        for k, v in new.items():
            out[k] = merge(out.get(k), v)
        return out
    return copy.deepcopy(new)


# -- loading -------------------------------------------------------------------------------------
def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep spec; every problem is a ConfigError naming the file and the field."""
    file = str(path)
    data = load_yaml(path)
    spec_dir = Path(path).resolve().parent
    overrides_raw = data.pop("overrides", {}) or {}
    network_raw = data.pop("network", None)
    grid_raw = data.pop("grid", [])
    opts = build(_Options, data, file)
    base = _resolve_file(opts.scenario, spec_dir)
    _load_scenario_file(base, file, "scenario")

    if network_raw is not None:
        if not isinstance(network_raw, dict):
            raise ConfigError(file, "network", "must be a mapping of template keys (docs/SWEEPS.md)")
        build_template(network_raw, file)
    if not isinstance(overrides_raw, dict):
        raise ConfigError(file, "overrides", "must be a mapping of dotted path → value")
    overrides = []
    for p, value in overrides_raw.items():
        _check_axis_path(str(p), file, f"overrides.{p}", network_raw is not None, allow_scenario=False)
        overrides.append((str(p), _absolute_paths(str(p), value, spec_dir)))

    if isinstance(grid_raw, dict):
        grid_raw = [grid_raw]
    if not isinstance(grid_raw, list):
        raise ConfigError(file, "grid", "must be a mapping of axes or a list of such mappings")
    template_axes = any(str(p).split(".")[0] == NET_PREFIX for b in grid_raw if isinstance(b, dict) for p in b)
    uses_template = network_raw is not None or template_axes
    if uses_template and any(p.split(".")[0] == "network" for p, _ in overrides):
        raise ConfigError(file, "overrides.network", "the network template sets every run's profile")
    blocks = tuple(_block(b, file, f"grid[{i}]", spec_dir, uses_template) for i, b in enumerate(grid_raw))

    spec = SweepSpec(
        file=file, name=opts.name, scenario=str(base), description=opts.description, seeds=opts.seeds,
        transport=opts.transport, keep_logs=opts.keep_logs, keep_trajectories=opts.keep_trajectories,
        plots=opts.plots, overrides=tuple(overrides), network=network_raw, blocks=blocks, figures=opts.figures,
        pools=opts.pools,
    )  # fmt: skip
    for i, fig in enumerate(spec.figures):
        _check_figure(spec, fig, f"figures[{i}]")
    for i, pool in enumerate(spec.pools):
        require(bool(pool), file, f"pools[{i}]", "must keep at least one axis")
        for j, name in enumerate(pool):
            require(name in spec.axes, file, f"pools[{i}][{j}]",
                    f"{name!r} is not an axis of the grid (axes: {', '.join(spec.axes)})")  # fmt: skip
    return spec


def _block(raw: Any, file: str, where: str, spec_dir: Path, uses_template: bool) -> tuple[Axis, ...]:
    if not isinstance(raw, dict):
        raise ConfigError(file, where, "must be a mapping of axis path → values")
    axes = []
    for p, values in raw.items():
        sub = f"{where}.{p}"
        _check_axis_path(str(p), file, sub, uses_template, allow_scenario=True)
        axes.append(Axis(str(p), _axis_values(str(p), values, file, sub, spec_dir)))
    return tuple(axes)


def _check_axis_path(path: str, file: str, where: str, uses_template: bool, allow_scenario: bool) -> None:
    try:
        tokens = parse_path(path)
    except ValueError as exc:
        raise ConfigError(file, where, str(exc)) from None
    head = tokens[0]
    if head == SCENARIO_AXIS:
        require(allow_scenario and len(tokens) == 1, file, where,
                "'scenario' swaps the base scenario file: a grid axis of its own, with no sub-path")  # fmt: skip
        return
    if head == NET_PREFIX:
        names = [f.name for f in dataclasses.fields(NetTemplate)] + ["links"]
        require(len(tokens) <= 2 and all(isinstance(t, str) for t in tokens), file, where,
                f"network template axes are 'net' or net.<key>, key one of {', '.join(names)}")  # fmt: skip
        if len(tokens) == 2:
            require(tokens[1] in names, file, where, f"unknown template key (known: {', '.join(names)})")
        return
    if head == "network" and uses_template:
        raise ConfigError(file, where, "the network template (network: / net.* axes) sets every run's profile")
    _check_scenario_path(tokens, file, where)


def _axis_values(path: str, raw: Any, file: str, where: str, spec_dir: Path) -> tuple[AxisValue, ...]:
    if isinstance(raw, dict):
        items = [(str(k), v) for k, v in raw.items()]
    elif isinstance(raw, list):
        items = [(_label(v), v) for v in raw]
    else:
        raise ConfigError(file, where, "values must be a list, or a mapping of label → value")
    require(bool(items), file, where, "needs at least one value")
    labels = [lab for lab, _ in items]
    dup = next((lab for lab in labels if labels.count(lab) > 1), None)
    require(dup is None, file, where, f"label {dup!r} appears twice (name the values: a mapping label → value)")
    out = []
    for i, (lab, v) in enumerate(items):
        v = _absolute_paths(path, v, spec_dir)
        if path == SCENARIO_AXIS:
            require(isinstance(v, str), file, f"{where}[{i}]", f"must be a scenario file path, got {v!r}")
            _load_scenario_file(Path(v), file, f"{where}[{i}]")
        out.append(AxisValue(lab, v))
    return tuple(out)


def _absolute_paths(path: str, value: Any, spec_dir: Path) -> Any:
    """File values (``scenario``, ``network``, ``net.base``) relative to the spec's folder → absolute."""
    if path in (SCENARIO_AXIS, "network", f"{NET_PREFIX}.base") and isinstance(value, str):
        return str(_resolve_file(value, spec_dir))
    if path == NET_PREFIX and isinstance(value, dict) and isinstance(value.get("base"), str):
        return {**value, "base": str(_resolve_file(value["base"], spec_dir))}
    return value


def _resolve_file(value: str, spec_dir: Path) -> Path:
    p = Path(value)
    return p if p.is_absolute() else (spec_dir / p).resolve()


def _load_scenario_file(path: Path, file: str, where: str) -> None:
    try:
        load_yaml(path)
    except ConfigError as exc:
        raise ConfigError(file, where, f"cannot use scenario {path}: {exc.reason}") from None


def _label(value: Any) -> str:
    """The text of a value: numbers as %g, booleans as true/false, files by their stem."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return f"{value:g}"
    if isinstance(value, str):
        return Path(value).stem if value.endswith((".yaml", ".yml")) else value
    if isinstance(value, dict):
        return ",".join(f"{k}={_label(v)}" for k, v in value.items())
    if isinstance(value, list):
        return "[" + ",".join(_label(v) for v in value) + "]"
    return str(value)


def _check_figure(spec: SweepSpec, fig: FigureSpec, where: str) -> None:
    axes = spec.axes
    for i, b in enumerate(fig.blocks):
        require(0 <= b < len(spec.blocks), spec.file, f"{where}.blocks[{i}]",
                f"no grid block {b} (the grid has {len(spec.blocks)})")  # fmt: skip
    if fig.kind == "outcomes":
        return
    require(bool(fig.x), spec.file, f"{where}.x", "a metrics figure needs a numeric axis x")
    require(fig.x in axes, spec.file, f"{where}.x", f"{fig.x!r} is not an axis of the grid (axes: {', '.join(axes)})")
    require(all(a.numeric for a in spec.axis(fig.x)), spec.file, f"{where}.x", f"axis {fig.x!r} has non-numeric values")
    for i, name in enumerate(fig.lines):
        require(name in axes and name != fig.x, spec.file, f"{where}.lines[{i}]", f"{name!r} is not another axis")
    for i, b in enumerate(fig.blocks):
        require(any(a.path == fig.x for a in spec.blocks[b]), spec.file, f"{where}.blocks[{i}]",
                f"grid block {b} has no axis {fig.x!r}")  # fmt: skip
    if fig.columns is not None:
        require(fig.columns in axes and fig.columns != fig.x and fig.columns not in fig.lines, spec.file,
                f"{where}.columns", f"{fig.columns!r} is not another axis (nor a lines axis)")  # fmt: skip


def default_figures(spec: SweepSpec) -> tuple[FigureSpec, ...]:
    """The spec's figures, or one per numeric axis with more than one value (over all its blocks)."""
    if spec.figures:
        return spec.figures
    return tuple(FigureSpec(x=p) for p in spec.axes if all(a.numeric for a in spec.axis(p))
                 and len({float(v.value) for a in spec.axis(p) for v in a.values}) > 1)  # fmt: skip
