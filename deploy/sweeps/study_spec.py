# SPDX-License-Identifier: Apache-2.0
"""Study spec files of kind ``bisect``: per case, the largest value of one variable that still succeeds.

A case is a scenario file, optional overrides and a label; the variable is ``payload`` (an unknown
torso mass, ``mode: one`` = all on agent 0, ``split`` = equal shares on every agent's
``payload_kg``) or a numeric scenario path such as ``bars.mass_kg``. The bracket ``lo``–``hi`` is
searched on the grid lo + k · resolution (:mod:`coloco.deploy.sweeps.study_bisect`). The ``quick:``
section is a smaller variant of the same study (``coloco study --quick``). Every key is in
docs/STUDIES.md. Example::

    kind: bisect
    name: payload
    overrides: {domains: 50}
    variable: payload
    mode: split
    unit: kg
    lo: 0
    hi: 70
    resolution: 1
    cases:
      - {label: N=2, scenario: ../scenarios/full-n2.yaml, paper: {value: 20, source: Sec. 6.1.1}}
    quick: {cases: [N=2], overrides: {domains: 4}, resolution: 10}
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from coloco.deploy.config.schema import build, load_yaml, require
from coloco.deploy.sweeps.sweep_grid import resolve
from coloco.deploy.sweeps.sweep_spec import AxisValue, GridPoint, RunSpec, SweepSpec, check_scenario_path
from coloco.errors import ConfigError

#: The variable that means "an unknown torso payload" (rather than a scenario path).
PAYLOAD = "payload"
#: Most grid steps a bracket may have (lo + k · resolution, k = 0 … steps).
MAX_STEPS = 1_000_000


@dataclass(frozen=True)
class PaperValue:
    """What the paper reports for a case: a value in the study's unit and/or a claim in words."""

    value: float | None = None
    text: str = ""
    source: str = ""

    def validate(self, file: str, path: str) -> None:
        require(self.value is not None or bool(self.text.strip()), file, path, "give a value, a text, or both")


@dataclass(frozen=True)
class _CaseOptions:
    label: str
    scenario: str
    paper: PaperValue | None = None
    hi: float | None = None


@dataclass(frozen=True)
class Case:
    """One bisection: its label, absolute scenario file, overrides (dotted path, value) and paper value."""

    label: str
    scenario: str
    overrides: tuple[tuple[str, Any], ...]
    paper: PaperValue | None
    n_agents: int
    #: This case's upper end of the bracket, if not the spec's ``hi`` (the quick variant's ``hi`` wins).
    hi: float | None = None


@dataclass(frozen=True)
class _QuickOptions:
    cases: tuple[str, ...] = ()
    lo: float | None = None
    hi: float | None = None
    resolution: float | None = None


@dataclass(frozen=True)
class _Options:
    kind: Literal["bisect"]
    name: str
    variable: str
    lo: float
    hi: float
    resolution: float
    description: str = ""
    mode: Literal["one", "split"] | None = None
    unit: str = ""
    seed: int = 0
    keep_logs: bool = False

    def validate(self, file: str, path: str) -> None:
        require(bool(self.name.strip()), file, "name", "must not be empty")
        require(0 <= self.seed < 2**63, file, "seed", f"must be in [0, 2**63), got {self.seed}")


@dataclass(frozen=True)
class BisectSpec:
    """A validated bisect study (``quick`` = the spec's quick variant was applied)."""

    file: str
    name: str
    description: str
    variable: str
    mode: Literal["one", "split"] | None
    unit: str
    lo: float
    hi: float
    resolution: float
    seed: int
    keep_logs: bool
    overrides: tuple[tuple[str, Any], ...]
    cases: tuple[Case, ...]
    quick: bool = False

    @property
    def steps(self) -> int:
        """Grid steps of the widest bracket: values lo + k · resolution, k = 0 … steps."""
        return round((self.top - self.lo) / self.resolution)

    @property
    def top(self) -> float:
        """The highest upper end of any case's bracket."""
        return max(self.case_hi(c) for c in self.cases)

    def case_hi(self, case: Case) -> float:
        """The upper end of ``case``'s bracket: its own ``hi`` or the spec's."""
        return self.hi if case.hi is None or self.quick else case.hi

    @property
    def variable_label(self) -> str:
        """``payload (kg, split equally)``, ``bars.mass_kg (kg)``: the variable axis title."""
        extra = [self.unit] if self.unit else []
        if self.mode is not None:
            extra.append("all on agent 0" if self.mode == "one" else "split equally")
        return f"{self.variable} ({', '.join(extra)})" if extra else self.variable


def load_study(path: str | Path, quick: bool = False) -> BisectSpec:
    """Read and validate a bisect spec (and its ``quick:`` section); ``quick`` applies that section.

    Every problem is a ConfigError naming the file and the field.
    """
    file = str(path)
    data = load_yaml(path)
    spec_dir = Path(path).resolve().parent
    overrides = _overrides(data.pop("overrides", None), file, "overrides")
    cases_raw = data.pop("cases", None)
    quick_raw = data.pop("quick", None)
    require("kind" in data, file, "kind", "required key is missing (the study kind: bisect)")
    opts = build(_Options, data, file)
    if opts.variable == PAYLOAD:
        require(opts.mode is not None, file, "mode", "the payload variable needs mode: one or split")
    else:
        check_scenario_path(opts.variable, file, "variable")
        require(opts.mode is None, file, "mode", "only the payload variable takes a mode")
    require(isinstance(cases_raw, list) and bool(cases_raw), file, "cases", "must be a non-empty list of cases")
    cases = tuple(_case(c, file, f"cases[{i}]", spec_dir) for i, c in enumerate(cases_raw))
    labels = [c.label for c in cases]
    dup = next((lab for lab in labels if labels.count(lab) > 1), None)
    require(dup is None, file, "cases", f"label {dup!r} appears twice")
    lo, hi, resolution = opts.lo, opts.hi, opts.resolution
    _check_bracket(lo, hi, resolution, file, "")

    quick_opts, quick_overrides = _quick(quick_raw, file, labels)
    name = opts.name
    if quick:
        require(quick_raw is not None, file, "quick", "the spec has no quick: section")
        name = f"{name}-quick"
        if quick_opts.cases:
            cases = tuple(c for c in cases if c.label in quick_opts.cases)
        overrides = _merged(overrides, quick_overrides)
        lo = quick_opts.lo if quick_opts.lo is not None else lo
        hi = quick_opts.hi if quick_opts.hi is not None else hi
        resolution = quick_opts.resolution if quick_opts.resolution is not None else resolution
    if quick_raw is not None:
        _check_bracket(quick_opts.lo if quick_opts.lo is not None else opts.lo,
                       quick_opts.hi if quick_opts.hi is not None else opts.hi,
                       quick_opts.resolution if quick_opts.resolution is not None else opts.resolution,
                       file, "quick.")  # fmt: skip
    spec = BisectSpec(
        file=file, name=name, description=opts.description, variable=opts.variable, mode=opts.mode, unit=opts.unit,
        lo=lo, hi=hi, resolution=resolution, seed=opts.seed, keep_logs=opts.keep_logs, overrides=overrides,
        cases=cases, quick=quick,
    )  # fmt: skip
    for i, case in enumerate(spec.cases):  # a case whose bracket ends do not resolve would fail every trial
        _check_bracket(spec.lo, spec.case_hi(case), spec.resolution, file, f"cases[{i}].")
        for value in (spec.lo, spec.case_hi(case)):
            error = trial_run(spec, case, value, Path(".")).error
            require(error is None, file, "cases", f"case {case.label!r} at {spec.variable} = {value:g}: "
                    f"{(error or '').removeprefix('ConfigError: ')}")  # fmt: skip
    return spec


def _check_bracket(lo: float, hi: float, resolution: float, file: str, prefix: str) -> None:
    require(lo >= 0, file, f"{prefix}lo", f"must be ≥ 0, got {lo:g}")
    require(hi > lo, file, f"{prefix}hi", f"must be greater than lo ({lo:g}), got {hi:g}")
    require(resolution > 0, file, f"{prefix}resolution", f"must be > 0, got {resolution:g}")
    steps = (hi - lo) / resolution
    require(math.isclose(steps, round(steps), abs_tol=1e-6) and steps <= MAX_STEPS, file, f"{prefix}resolution",
            f"hi - lo ({hi - lo:g}) must be a whole number (≤ {MAX_STEPS}) of steps of {resolution:g}")  # fmt: skip


def _overrides(raw: Any, file: str, where: str) -> tuple[tuple[str, Any], ...]:
    if raw is None:
        return ()
    if not isinstance(raw, dict):
        raise ConfigError(file, where, "must be a mapping of dotted scenario path → value")
    for p in raw:
        check_scenario_path(str(p), file, f"{where}.{p}")
        require(str(p).split(".")[0].split("[")[0] != "network", file, f"{where}.{p}",
                "trials run on the ideal network (use coloco sweep for network studies)")  # fmt: skip
    return tuple((str(p), v) for p, v in raw.items())


def _merged(base: tuple[tuple[str, Any], ...], extra: tuple[tuple[str, Any], ...]) -> tuple[tuple[str, Any], ...]:
    out = dict(base)
    out.update(extra)
    return tuple(out.items())


def _case(raw: Any, file: str, where: str, spec_dir: Path) -> Case:
    if not isinstance(raw, dict):
        raise ConfigError(file, where, "must be a mapping with label, scenario and optional overrides, paper")
    raw = dict(raw)
    overrides = _overrides(raw.pop("overrides", None), file, f"{where}.overrides")
    opts = build(_CaseOptions, raw, file, where)
    require(bool(opts.label.strip()), file, f"{where}.label", "must not be empty")
    scenario = Path(opts.scenario)
    scenario = scenario if scenario.is_absolute() else (spec_dir / scenario).resolve()
    try:
        agents = load_yaml(scenario).get("agents")
    except ConfigError as exc:
        raise ConfigError(file, f"{where}.scenario", f"cannot use scenario {scenario}: {exc.reason}") from None
    require(isinstance(agents, list) and bool(agents), file, f"{where}.scenario", f"{scenario} has no agents list")
    return Case(opts.label, str(scenario), overrides, opts.paper, len(agents), opts.hi)


def _quick(raw: Any, file: str, labels: list[str]) -> tuple[_QuickOptions, tuple[tuple[str, Any], ...]]:
    if raw is None:
        return _QuickOptions(), ()
    if not isinstance(raw, dict):
        raise ConfigError(file, "quick", "must be a mapping (cases, overrides, lo, hi, resolution)")
    raw = dict(raw)
    overrides = _overrides(raw.pop("overrides", None), file, "quick.overrides")
    opts = build(_QuickOptions, raw, file, "quick")
    for i, label in enumerate(opts.cases):
        require(label in labels, file, f"quick.cases[{i}]", f"no case labelled {label!r} (cases: {', '.join(labels)})")
    return opts, overrides


# -- trials --------------------------------------------------------------------------------------
def trial_choices(spec: BisectSpec, case: Case, value: float) -> tuple[tuple[str, AxisValue], ...]:
    """The scenario paths a trial at ``value`` sets: the variable, or each agent's payload share."""
    if spec.variable != PAYLOAD:
        return ((spec.variable, AxisValue(f"{value:g}", value)),)
    n = case.n_agents
    shares = [value / n] * n if spec.mode == "split" else [value] + [0.0] * (n - 1)
    return tuple((f"agents[{i}].payload_kg", AxisValue(f"{s:g}", s)) for i, s in enumerate(shares))


def trial_run(spec: BisectSpec, case: Case, value: float, out: Path, commit: str = "unknown") -> RunSpec:
    """The run of ``case`` at ``value``: a sweep run (key, folder ``out/runs/<key>``) on the ideal network.

    ``extra`` holds ``case`` and ``value``; ``error`` is set if the resolved scenario is invalid.
    """
    sweep = SweepSpec(
        file=spec.file, name=spec.name, scenario=case.scenario, description="", seeds=(spec.seed,), transport="memory",
        keep_logs=spec.keep_logs, keep_trajectories=False, plots=False, overrides=(*spec.overrides, *case.overrides),
        network=None, blocks=(), figures=(),
    )  # fmt: skip
    run = resolve(sweep, GridPoint(0, trial_choices(spec, case, value)), spec.seed, out, commit)
    label = f"{case.label}, {spec.variable}={value:g}"
    return dataclasses.replace(run, label=label, extra={"case": case.label, "value": value})
