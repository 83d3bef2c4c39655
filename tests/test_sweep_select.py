# SPDX-License-Identifier: Apache-2.0
"""``coloco sweep --only`` and ``--order point``: which runs one invocation starts, in what order, and that
the runs it makes are the full spec's (same keys and folders, resumed by a sweep without the options)."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import pytest
import yaml

from coloco.cli import main as coloco_main
from coloco.deploy.sweeps.sweep import run_sweep
from coloco.deploy.sweeps.sweep_executors import InlineExecutor
from coloco.deploy.sweeps.sweep_grid import expand
from coloco.deploy.sweeps.sweep_select import SelectionError, parse_only, start_order
from coloco.deploy.sweeps.sweep_spec import RunSpec, SweepSpec, load_spec

SHORT = Path(__file__).resolve().parent / "fixtures" / "short-n2.yaml"


def _spec(folder: Path) -> SweepSpec:
    grid = [{"deployment": ["leader", "homogeneous"], "net.delay_ms": [0, 20]}, {"net.loss": [0.2]}]
    body = {"name": "t", "scenario": str(SHORT), "seeds": [0, 1, 2], "grid": grid}
    path = folder / "spec.yaml"
    path.write_text(yaml.safe_dump(body, sort_keys=False))
    return load_spec(path)


class FakeRuns:
    """A worker that records the order of the runs it is given and leaves a finished summary, as execute_run does."""

    def __init__(self) -> None:
        self.started: list[RunSpec] = []

    def __call__(self, spec: RunSpec) -> dict[str, Any]:
        self.started.append(spec)
        folder = Path(spec.run_dir)
        folder.mkdir(parents=True, exist_ok=True)
        summary = {"converged": True, "final_error_m": [0.001], "sweep": {"key": spec.key, "wall_s": 1.0}}
        (folder / "summary.json").write_text(json.dumps(summary))
        return {"key": spec.key, "status": "ok", "summary": summary, "wall_s": 1.0}


def test_only_starts_the_matching_runs_point_by_point_in_the_full_specs_folders(tmp_path: Path) -> None:
    spec, out = _spec(tmp_path), tmp_path / "out"
    full = {r.label: r for r in expand(spec, out)}
    select = parse_only(["deployment=leader", "net.delay_ms=0,20", "block=0"], spec, full.values())
    worker = FakeRuns()
    result = run_sweep(spec, out, InlineExecutor(worker), log=io.StringIO(), select=select, order="point")
    labels = [r.label for r in worker.started]
    assert labels == [f"deployment=leader, net.delay_ms={d}, seed={s}" for d in (0, 20) for s in (0, 1, 2)]
    assert all(r.run_dir == full[r.label].run_dir for r in worker.started)  # the full spec's keys and folders
    assert (result.executed, result.not_selected, len(result.rows)) == (6, 9, 6)
    # the full spec resumes them and runs only the rest, seed by seed
    rest = FakeRuns()
    again = run_sweep(spec, out, InlineExecutor(rest), log=io.StringIO())
    assert (again.skipped, again.executed, again.not_selected, len(again.rows)) == (6, 9, 0, 15)
    assert [r.seed for r in rest.started] == [0, 0, 0, 1, 1, 1, 2, 2, 2]
    assert not {r.key for r in rest.started} & {r.key for r in worker.started}


def test_only_reports_finished_runs_outside_it_and_force_reruns_only_the_selected(tmp_path: Path) -> None:
    spec, out = _spec(tmp_path), tmp_path / "out"
    run_sweep(spec, out, InlineExecutor(FakeRuns()), log=io.StringIO())
    select = parse_only(["seed=0", "block=1"], spec, expand(spec, out))
    worker = FakeRuns()
    result = run_sweep(spec, out, InlineExecutor(worker), log=io.StringIO(), select=select, force=True)
    assert [r.label for r in worker.started] == ["net.loss=0.2, seed=0"]
    assert (result.executed, result.skipped, len(result.rows)) == (1, 14, 15)


def test_point_order_keeps_grid_order_and_seed_order_is_seed_major(tmp_path: Path) -> None:
    spec = _spec(tmp_path)
    runs = expand(spec, tmp_path)
    assert start_order(runs, spec.seeds, "point") == runs
    assert [r.seed for r in start_order(runs, spec.seeds, "seed")] == [0] * 5 + [1] * 5 + [2] * 5
    with pytest.raises(ValueError, match="order must be one of"):
        start_order(runs, spec.seeds, "random")


@pytest.mark.parametrize(
    ("item", "reason"),
    [("deployment", "expected KEY=LABEL"), ("colour=red", "not an axis"), ("net.delay_ms=10", "no row has"),
     ("seed=7", "no row has"), ("block=2", "no row has")],
)  # fmt: skip
def test_only_refuses_what_would_select_nothing_by_mistake(tmp_path: Path, item: str, reason: str) -> None:
    spec = _spec(tmp_path)
    with pytest.raises(SelectionError, match=reason):
        parse_only([item], spec, expand(spec, tmp_path))


def test_an_absent_axis_is_selected_by_an_empty_label(tmp_path: Path) -> None:
    spec = _spec(tmp_path)
    runs = expand(spec, tmp_path)
    select = parse_only(["net.loss="], spec, runs)
    assert {r.point.block for r in runs if select.row_matches(r)} == {0}


def test_the_cli_dry_run_marks_unselected_runs_and_a_bad_item_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = _spec(tmp_path)
    args = ["sweep", spec.file, "--out", str(tmp_path / "out"), "--dry-run", "--only", "net.loss=0.2"]
    assert coloco_main(args) == 0
    text = capsys.readouterr().out
    assert text.count("[to run]") == 3 and text.count("[not selected]") == 12
    assert "12 not selected by --only" in text
    assert coloco_main([*args[:-1], "net.loss=0.3"]) == 2
    assert "no row has net.loss='0.3'" in capsys.readouterr().err
