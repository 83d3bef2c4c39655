# SPDX-License-Identifier: Apache-2.0
"""A sweep's grid expanded into runs: grid points × seeds, each resolved to a scenario and a profile.

A run's key is the first 12 hex digits of the SHA-256 of its resolved scenario mapping, network
profile and seed (10 and 10.0 alike, mapping keys sorted), so it does not depend on the
order of the axes, on labels or on the output folder; two grid points that resolve to the same run
share one key (the run is done once and reported under both).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from pathlib import Path
from typing import Any

from coloco.bus.links import IDEAL, load_profile
from coloco.deploy.config.scenario import parse_scenario
from coloco.deploy.config.schema import load_yaml
from coloco.deploy.sweeps.sweep_net import template_profile
from coloco.deploy.sweeps.sweep_spec import (
    NET_PREFIX,
    SCENARIO_AXIS,
    GridPoint,
    RunSpec,
    SweepSpec,
    merge,
    parse_path,
    set_path,
)
from coloco.errors import ConfigError

KEY_DIGITS = 12


def grid_points(spec: SweepSpec) -> list[GridPoint]:
    """Every grid point: each block's Cartesian product in order (a grid with no axes: one point)."""
    if not spec.blocks:
        return [GridPoint(0, ())]
    points = []
    for b, block in enumerate(spec.blocks):
        for combo in itertools.product(*(axis.values for axis in block)):
            points.append(GridPoint(b, tuple((axis.path, v) for axis, v in zip(block, combo, strict=True))))
    return points


def expand(spec: SweepSpec, out: Path, commit: str = "unknown") -> list[RunSpec]:
    """Every run of the sweep (grid points × seeds), with its run folder ``out/runs/<key>``."""
    return [resolve(spec, point, seed, out, commit) for point in grid_points(spec) for seed in spec.seeds]


def resolve(spec: SweepSpec, point: GridPoint, seed: int, out: Path, commit: str = "unknown") -> RunSpec:
    """The run of ``point`` with ``seed``; a point that does not resolve gets ``error`` set."""
    choices = dict(point.choices)
    scenario_file = choices[SCENARIO_AXIS].value if SCENARIO_AXIS in choices else spec.scenario
    label = f"{point.label}, seed={seed}"
    scenario = _base_mapping(Path(scenario_file))
    template = copy.deepcopy(spec.network) if spec.uses_template else None
    profile: dict[str, Any] | None = None
    error = None
    try:
        for path, value in [*spec.overrides, *((p, v.value) for p, v in point.choices)]:
            tokens = parse_path(path)
            if tokens[0] == SCENARIO_AXIS:
                continue
            if tokens[0] == NET_PREFIX:
                template = template if template is not None else {}
                if len(tokens) > 1:
                    set_path(template, tokens[1:], value)
                else:
                    template = merge(template, value)
            else:
                try:
                    set_path(scenario, tokens, value)
                except ValueError as exc:
                    raise ConfigError(spec.file, path, f"cannot apply to {Path(scenario_file).name}: {exc}") from None
        scenario["seed"] = seed
        profile = _profile(spec, scenario, template, seed)
        scenario.pop("network", None)  # the run gets its profile explicitly
        parse_scenario(copy.deepcopy(scenario), f"{scenario_file} [{point.label}]")
    except ConfigError as exc:
        error = f"ConfigError: {exc}"
        scenario.pop("network", None)
    key = run_key(scenario, profile if profile is not None else {"template": template}, seed)
    return RunSpec(
        key=key, label=label, point=point, seed=seed, scenario_file=str(scenario_file), scenario=scenario,
        profile=profile, transport=spec.transport, run_dir=str(out / "runs" / key), keep_logs=spec.keep_logs,
        keep_trajectories=spec.keep_trajectories, plots=spec.plots, commit=commit, error=error,
    )  # fmt: skip


def _base_mapping(path: Path) -> dict[str, Any]:
    """The scenario file's mapping with its ``network`` file made absolute."""
    data = load_yaml(path)
    net = data.get("network")
    if isinstance(net, str) and not Path(net).is_absolute():
        data["network"] = str((path.resolve().parent / net).resolve())
    return data


def _profile(spec: SweepSpec, scenario: dict[str, Any], template: dict[str, Any] | None, seed: int) -> dict[str, Any]:
    """The run's canonical profile: the template's, else the scenario's ``network`` file, else ideal."""
    if template is not None:
        return template_profile(template, seed, spec.file, str(spec.spec_dir))
    net = scenario.get("network")
    if net is not None and not isinstance(net, str):
        raise ConfigError(spec.file, "network", f"must be a profile file path, got {net!r}")
    profile = load_profile(net) if net is not None else IDEAL
    return profile.with_seed(seed).to_dict()


def run_key(scenario: dict[str, Any], profile: dict[str, Any], seed: int) -> str:
    """Short stable hash of a run's resolved inputs."""
    text = json.dumps(_canonical({"scenario": scenario, "profile": profile, "seed": seed}), sort_keys=True,
                      separators=(",", ":"))  # fmt: skip
    return hashlib.sha256(text.encode()).hexdigest()[:KEY_DIGITS]


def _canonical(value: Any) -> Any:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, float) and value.is_integer():
        return int(value)  # 10 and 10.0 are the same value
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_canonical(v) for v in value]
    return str(value)
