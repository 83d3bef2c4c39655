# SPDX-License-Identifier: Apache-2.0
"""``coloco sweep``: spec validation, grid expansion and run keys, the network template, a tiny
sweep of the short scenario (tables, resume, failing and crashing runs), and the run metrics."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import procfs
import pytest
import yaml
from cli_stop import sigterm_after_first_result

from coloco.bus.profile_loader import parse_profile
from coloco.cli import main as coloco_main
from coloco.deploy import assemble
from coloco.deploy.config.scenario import load_scenario
from coloco.deploy.sweeps.sweep import run_sweep, seed_major
from coloco.deploy.sweeps.sweep_executors import DaskExecutor, InlineExecutor, LocalPoolExecutor
from coloco.deploy.sweeps.sweep_grid import expand, grid_points
from coloco.deploy.sweeps.sweep_metrics import arrival_time_s, com_reference, tracking_rms_m
from coloco.deploy.sweeps.sweep_net import template_profile
from coloco.deploy.sweeps.sweep_report import (
    outcome_class,
    pooled,
    wilson_interval,
    write_figures,
    write_report,
    write_results_csv,
)
from coloco.deploy.sweeps.sweep_run import execute_run
from coloco.deploy.sweeps.sweep_spec import default_figures, load_spec
from coloco.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
SHORT = Path(__file__).resolve().parent / "fixtures" / "short-n2.yaml"
STUDIES = ROOT / "deploy" / "studies"


def write_spec(folder: Path, body: dict[str, Any], name: str = "spec.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump({"name": "t", "scenario": str(SHORT), **body}, sort_keys=False))
    return path


def quiet() -> io.StringIO:
    return io.StringIO()


# -- spec validation -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("body", "field", "reason"),
    [
        ({"grid": {"comms.nope": [1]}}, "grid[0].comms.nope", "not a scenario field"),
        ({"grid": {"agents[0].weight": [1]}}, "grid[0].agents[0].weight", "not a scenario field"),
        ({"grid": {"deployment[0]": ["leader"]}}, "grid[0].deployment[0]", "not a list"),
        ({"grid": {"seed": [1, 2]}}, "grid[0].seed", "comes from 'seeds'"),
        ({"grid": {"net.latency": [1]}}, "grid[0].net.latency", "unknown template key"),
        ({"grid": {"deployment": "leader"}}, "grid[0].deployment", "must be a list"),
        ({"grid": {"deployment": []}}, "grid[0].deployment", "at least one value"),
        ({"grid": {"net.delay_ms": [10, 10.0]}}, "grid[0].net.delay_ms", "appears twice"),
        ({"grid": [{"scenario": ["missing.yaml"]}]}, "grid[0].scenario[0]", "file not found"),
        ({"grid": {"net.delay_ms": [1]}, "overrides": {"network": "x.yaml"}}, "overrides.network", "template"),
        ({"network": {"loss": 1.5}}, "network.loss", "[0, 1)"),
        ({"network": {"delay_ms": "fast"}}, "network.delay_ms", "expected a number"),
        ({"network": {"links": [{"from": "agent/*"}]}}, "network.links[0]", "from, to"),
        ({"seeds": []}, "seeds", "at least one seed"),
        ({"seeds": [1, 1]}, "seeds", "distinct"),
        ({"transport": "carrier-pigeon"}, "transport", "expected one of"),
        ({"colour": "blue"}, "colour", "unknown key"),
        ({"grid": {"deployment": ["leader"]}, "figures": [{"x": "deployment"}]}, "figures[0].x", "non-numeric"),
        ({"grid": {"net.loss": [0.1]}, "figures": [{"x": "net.delay_ms"}]}, "figures[0].x", "not an axis"),
        ({"grid": {"net.loss": [0.1]}, "figures": [{"x": "net.loss", "blocks": [1]}]}, "figures[0].blocks[0]",
         "no grid block 1"),
        ({"grid": {"net.loss": [0.1]}, "pools": [["controller"]]}, "pools[0][0]", "not an axis"),
        ({"grid": {"net.loss": [0.1]}, "pools": [[]]}, "pools[0]", "at least one axis"),
    ],
)
def test_spec_errors_name_the_field(tmp_path: Path, body: dict[str, Any], field: str, reason: str) -> None:
    path = write_spec(tmp_path, body)
    with pytest.raises(ConfigError) as err:
        load_spec(path)
    assert err.value.file == str(path)
    assert err.value.field == field
    assert reason in err.value.reason


def test_missing_base_scenario_and_bad_yaml_are_config_errors(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text("name: t\nscenario: nowhere.yaml\n")
    with pytest.raises(ConfigError) as err:
        load_spec(path)
    assert err.value.field == "scenario" and "file not found" in err.value.reason
    path.write_text("name: [t\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_spec(path)


def test_the_cli_reports_a_bad_spec_in_one_line_with_status_2(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    path = write_spec(tmp_path, {"grid": {"comms.nope": [1]}})
    assert coloco_main(["sweep", str(path), "--dry-run"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "grid[0].comms.nope" in err


def test_dry_run_lists_rows_to_run_identical_and_invalid(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    path = write_spec(tmp_path, {"grid": [{"net.loss_model": ["bernoulli", "gilbert_elliott"], "net.loss": [0]},
                                          {"agents[2].start": [[0.0, 2.0]]}]})  # fmt: skip
    assert coloco_main(["sweep", str(path), "--dry-run", "--out", str(tmp_path / "out")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].endswith("[to run]") and "[same as net.loss_model=bernoulli, net.loss=0, seed=0]" in lines[1]
    assert "[invalid: ConfigError:" in lines[2] and "agents has 2 entries" in lines[2]
    assert "3 rows = 3 grid points × 1 seeds; 1 to run, 0 already done" in lines[3]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", ["dask"])
def test_a_missing_cluster_package_is_one_clear_line(tmp_path: Path, capsys: pytest.CaptureFixture,
                                                     monkeypatch: pytest.MonkeyPatch, name: str) -> None:  # fmt: skip
    monkeypatch.setitem(sys.modules, name, None)  # `import name` raises ImportError, installed or not
    assert coloco_main(["sweep", str(write_spec(tmp_path, {})), "--executor", name, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"--executor {name} needs" in err and "not a coloco dependency" in err
    assert not (tmp_path / "o").exists()


def test_there_is_no_ray_executor(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """The untested Ray sketch was removed: ``--executor ray`` is an argument error, not a stub."""
    with pytest.raises(SystemExit) as exc:
        coloco_main(["sweep", str(write_spec(tmp_path, {})), "--executor", "ray", "--out", str(tmp_path / "o")])
    assert exc.value.code == 2 and "invalid choice: 'ray'" in capsys.readouterr().err


# -- grid and keys -------------------------------------------------------------------------------
def test_grid_expansion_counts_blocks_times_seeds_and_keys_ignore_axis_order_and_number_spelling(
    tmp_path: Path,
) -> None:
    grid = [{"deployment": ["leader", "homogeneous"], "net.delay_ms": [0, 10, 20]}, {"comms.plan_lead_ms": [0, 30]}]
    spec = load_spec(write_spec(tmp_path, {"seeds": [0, 1], "grid": grid}))
    runs = expand(spec, tmp_path / "out")
    assert len(grid_points(spec)) == 2 * 3 + 2
    assert len(runs) == (2 * 3 + 2) * 2
    assert len({r.key for r in runs}) == len(runs)
    assert all(len(r.key) == 12 and int(r.key, 16) >= 0 for r in runs)
    assert runs[0].label == "deployment=leader, net.delay_ms=0, seed=0"
    assert runs[0].run_dir == str(tmp_path / "out" / "runs" / runs[0].key)

    swapped = [{"net.delay_ms": [0.0, 10.0, 20.0], "deployment": ["leader", "homogeneous"]},
               {"comms.plan_lead_ms": [0, 30]}]  # fmt: skip
    again = expand(load_spec(write_spec(tmp_path, {"seeds": [0, 1], "grid": swapped}, "other.yaml")), tmp_path / "x")
    assert {r.key for r in again} == {r.key for r in runs}
    by_label = {r.label: r.key for r in runs}
    point = "deployment=leader, net.delay_ms=0"
    assert by_label[f"{point}, seed=0"] != by_label[f"{point}, seed=1"]


def test_run_keys_are_the_same_in_another_process(tmp_path: Path) -> None:
    spec_path = write_spec(tmp_path, {"seeds": [3], "grid": {"net.loss": [0.1, 0.2], "net.loss_model": ["bernoulli"]}})
    keys = [r.key for r in expand(load_spec(spec_path), tmp_path)]
    code = ("import sys; from pathlib import Path; from coloco.deploy.sweeps.sweep_grid import expand; "
            "from coloco.deploy.sweeps.sweep_spec import load_spec; "
            "print(' '.join(r.key for r in expand(load_spec(sys.argv[1]), Path('.'))))")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code, str(spec_path)], capture_output=True, text=True, check=True)
    assert out.stdout.split() == keys


def test_identical_runs_of_different_grid_points_share_one_key(tmp_path: Path) -> None:
    """Loss 0 is the same profile whatever the loss model: one run, reported under both points."""
    spec = load_spec(write_spec(tmp_path, {"grid": {"net.loss_model": ["bernoulli", "gilbert_elliott"],
                                                    "net.loss": [0, 0.1]}}))  # fmt: skip
    runs = {r.label: r.key for r in expand(spec, tmp_path)}

    def key(model: str, loss: str) -> str:
        return runs[f"net.loss_model={model}, net.loss={loss}, seed=0"]

    assert key("bernoulli", "0") == key("gilbert_elliott", "0")
    assert key("bernoulli", "0.1") != key("gilbert_elliott", "0.1")


def test_overrides_and_mapping_values_merge_into_the_scenario(tmp_path: Path) -> None:
    spec = load_spec(write_spec(tmp_path, {
        "overrides": {"comms.com_period_ms": 5, "agents[1].payload_kg": 2.5},
        "grid": {"comms": {"plain": {"predict_stale": False, "plan_lead_ms": 0}}},
    }))  # fmt: skip
    (run,) = expand(spec, tmp_path)
    assert run.error is None
    assert run.scenario["comms"] == {"com_period_ms": 5, "predict_stale": False, "plan_lead_ms": 0}
    assert run.scenario["agents"][1]["payload_kg"] == 2.5 and "payload_kg" not in run.scenario["agents"][0]
    assert run.label == "comms=plain, seed=0"


# -- network template ----------------------------------------------------------------------------
def test_template_gives_a_valid_profile_with_the_intended_loss_statistics() -> None:
    plain = template_profile({"delay_ms": 20, "jitter_ratio": 0.25, "loss": 0.1, "loss_model": "gilbert_elliott",
                              "burst_length": 4}, seed=7, file="spec.yaml")  # fmt: skip
    profile = parse_profile(plain)
    assert profile.seed == 7 and len(profile.links) == 3
    for rule in profile.links:
        assert rule.delay is not None and rule.loss is not None
        assert (rule.delay.base_ms, rule.delay.jitter_ms, rule.delay.distribution) == (20.0, 5.0, "normal")
        assert rule.loss.loss_rate == pytest.approx(0.1)  # p / (p + r)
        assert rule.loss.mean_bad_run == pytest.approx(4.0)  # 1 / r
    assert {(r.sender, r.receiver) for r in profile.links} == {("agent/*", "supervisor"), ("supervisor", "agent/*"),
                                                               ("agent/*", "agent/*")}  # fmt: skip
    bern = parse_profile(template_profile({"loss": 0.05}, seed=0, file="s"))
    assert bern.links[0].delay is None and bern.links[0].loss.loss_rate == 0.05
    with pytest.raises(ConfigError) as err:
        template_profile({"loss": 0.9, "loss_model": "gilbert_elliott", "burst_length": 2}, seed=0, file="s")
    assert err.value.field == "network.loss"


# -- metrics -------------------------------------------------------------------------------------
def test_arrival_time_is_the_last_entry_into_the_tolerance() -> None:
    dt, targets = 0.01, np.array([[1.0, 0.0], [1.0, 1.0]])
    pos = np.repeat(targets[None], 100, axis=0).copy()
    pos[:50, 0, 0] = 0.0  # agent 1 away until tick 49
    pos[60:70, 1, 1] += 0.02  # agent 2 leaves again for ticks 60 … 69
    assert arrival_time_s(pos, targets, 0.01, dt) == pytest.approx(0.70)
    pos[-1, 0, 0] = 0.5
    assert arrival_time_s(pos, targets, 0.01, dt) is None
    assert arrival_time_s(np.repeat(targets[None], 5, axis=0), targets, 0.01, dt) == 0.0


def test_tracking_rms_is_zero_on_the_reference_and_the_offset_beside_it() -> None:
    scenario = load_scenario(SHORT)
    dt = 1e-3
    t = np.arange(1281) * dt
    ref = com_reference(scenario, t)
    p0, p1, t1, t2 = assemble.team(scenario).agents[0].reference_line()
    assert np.allclose(ref[0, 0], p0) and np.allclose(ref[-1, 0], p1)
    k = round((t1 + t2) / 2 / dt)
    assert np.allclose(ref[k, 0], (p0 + p1) / 2, atol=1e-4)
    assert tracking_rms_m(scenario, ref, dt) == pytest.approx(0.0, abs=1e-12)
    shifted = ref.copy()
    shifted[:, :, 1] += 0.003
    assert tracking_rms_m(scenario, shifted, dt) == pytest.approx(0.003)


# -- the report ----------------------------------------------------------------------------------
def test_wilson_interval_matches_its_closed_form_values() -> None:
    assert wilson_interval(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)  # all succeeded: not [1, 1]
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)  # symmetric about 1/2
    assert wilson_interval(1, 1) == pytest.approx((0.2065, 1.0), abs=1e-4)
    assert wilson_interval(0, 0) == (None, None)
    low, high = wilson_interval(37, 100)
    assert low < 0.37 < high and high - low < 0.2


def test_outcome_map_figure_and_the_success_interval_in_the_table(tmp_path: Path) -> None:
    spec = load_spec(write_spec(tmp_path, {"seeds": [1, 2, 3], "grid": {"deployment": ["leader", "homogeneous"]},
                                           "figures": [{"kind": "outcomes", "name": "fig-map"}]}))  # fmt: skip
    runs = expand(spec, tmp_path)
    fates = [{"converged": True, "outcome": "completed"}, {"converged": False, "outcome": "completed"},
             {"converged": False, "outcome": "fell at t = 2 s (agent 1: ...)"}]  # fmt: skip
    rows = []
    for i, r in enumerate(runs):
        fate = fates[i % 3] if r.point.labels()["deployment"] == "leader" else fates[0]
        rows.append({"key": r.key, "label": r.label, "point": r.point.label, "block": r.point.block,
                     "axes": r.point.labels(), "values": {}, "seed": r.seed, "status": "ok", **fate})  # fmt: skip
    rows[-1] = {**rows[-1], "status": "crash", "converged": False}
    assert [outcome_class(r) for r in rows] == ["success", "off target", "fell or diverged", "success", "success",
                                                "error"]  # fmt: skip
    figures = write_report(tmp_path / "out", spec, rows, {})
    assert [f.name for f in figures] == ["fig-map.png"] and figures[0].stat().st_size > 5000
    table = (tmp_path / "out" / "results.md").read_text()
    assert "| leader | 3 | 33% (6–79) |" in table and "| homogeneous | 3 (1 failed) | 67% (21–94) |" in table
    assert "![fig-map](fig-map.png)" in table



def test_a_metrics_figure_needs_two_values_of_its_axis(tmp_path: Path) -> None:
    """One delay, even in two blocks, is a column of markers: no figure; so are the runs of one delay of two; the
    runs of both make one."""
    one = load_spec(write_spec(tmp_path, {"grid": [{"deployment": ["leader"], "net.delay_ms": [20]},
                                                   {"deployment": ["homogeneous"], "net.delay_ms": [20]}]}))
    assert default_figures(one) == ()
    grid = {"deployment": ["leader", "homogeneous"], "net.delay_ms": [20, 50]}
    spec = load_spec(write_spec(tmp_path, {"grid": grid}))
    assert [f.x for f in default_figures(spec)] == ["net.delay_ms"]
    rows = [{"key": r.key, "label": r.label, "point": r.point.label, "block": r.point.block, "axes": r.point.labels(),
             "values": {"net.delay_ms": float(r.point.labels()["net.delay_ms"])}, "seed": r.seed, "status": "ok",
             "converged": True, "outcome": "completed", "max_final_error_m": 0.002, "arrival_s": 15.0,
             "tracking_rms_m": 0.01}
            for r in expand(spec, tmp_path)]  # fmt: skip
    at_20 = [r for r in rows if r["values"]["net.delay_ms"] == 20.0]
    (tmp_path / "one").mkdir()
    (tmp_path / "two").mkdir()
    assert write_figures(tmp_path / "one", spec, at_20) == []
    assert [f.name for f in write_figures(tmp_path / "two", spec, rows)] == ["fig-net_delay_ms.png"]

def test_pooled_tables_rate_each_kept_combination_over_the_other_axes_with_its_interval(tmp_path: Path) -> None:
    grid = [{"deployment": ["leader", "homogeneous"], "comms.predict_stale": [True, False]},
            {"deployment": ["leader"], "net.loss": [0.1]}]  # the second block has no comms axis
    spec = load_spec(write_spec(tmp_path, {"seeds": [1, 2], "grid": grid,
                                           "pools": [["deployment"], ["deployment", "comms.predict_stale"]]}))
    rows = []
    for r in expand(spec, tmp_path):
        ok = r.point.labels()["deployment"] == "homogeneous" or r.seed == 1
        rows.append({"key": r.key, "label": r.label, "point": r.point.label, "block": r.point.block,
                     "axes": r.point.labels(), "values": {}, "seed": r.seed, "status": "ok", "converged": ok,
                     "max_final_error_m": 0.002 if ok else 0.2, "peak_leg_torque_nm": 50.0})  # fmt: skip
    by_deployment = {p["axes"]["deployment"]: p for p in pooled(rows, ("deployment",))}
    assert by_deployment["leader"]["runs"] == 6 and by_deployment["leader"]["success_rate"] == pytest.approx(0.5)
    assert by_deployment["leader"]["success_ci_low"] == pytest.approx(wilson_interval(3, 6)[0])
    assert by_deployment["homogeneous"]["runs"] == 4 and by_deployment["homogeneous"]["success_rate"] == 1.0
    assert by_deployment["leader"]["final_error_max_m"] == pytest.approx(0.2)
    write_report(tmp_path / "out", spec, rows, {}, figures=False)
    md = (tmp_path / "out" / "results.md").read_text()
    assert "## Pooled" in md and "| leader | 6 | 50% (19–81) | 101 / 200 |" in md
    assert "| leader |  | 2 | 50% (9–91) |" in md  # the block without the comms axis pools apart


def test_an_outcomes_figure_needs_no_axis_but_a_metrics_figure_does(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"figures\[0\]\.x: a metrics figure needs a numeric axis x"):
        load_spec(write_spec(tmp_path, {"grid": {"net.delay_ms": [0, 10]}, "figures": [{"name": "f"}]}))
    with pytest.raises(ConfigError, match=r"figures\[0\]\.blocks\[0\]: no grid block 3"):
        load_spec(write_spec(tmp_path, {"grid": {"net.delay_ms": [0, 10]}, "figures": [{"kind": "outcomes",
                                                                                         "blocks": [3]}]}))  # fmt: skip


# -- a tiny sweep --------------------------------------------------------------------------------
def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, int]:
    """``coloco sweep`` of 2 delays × 2 seeds of the short scenario plus one impossible override, 2 jobs."""
    folder = tmp_path_factory.mktemp("tiny")
    spec = write_spec(folder, {"seeds": [0, 1], "keep_trajectories": False, "grid": [
        {"deployment": ["leader"], "net.delay_ms": [0, 20]},
        {"agents[5].payload_kg": [1.0]},  # short-n2 has 2 agents: a row with its error
    ]})  # fmt: skip
    out = folder / "out"
    status = coloco_main(["sweep", str(spec), "--jobs", "2", "--out", str(out), "--quiet"])
    return spec, out, status


@pytest.mark.slow
def test_tiny_sweep_writes_one_row_per_run_with_axes_seed_metrics_and_commit(tiny: tuple[Path, Path, int]) -> None:
    spec, out, status = tiny
    assert status == 1  # a run failed (the impossible override); the others ran
    rows = read_csv(out / "results.csv")
    assert [(r["net.delay_ms"], r["seed"]) for r in rows] == [("0", "0"), ("0", "1"), ("20", "0"), ("20", "1"),
                                                              ("", "0"), ("", "1")]  # fmt: skip
    ok, bad = rows[:4], rows[4:]
    keys = {r.key: r.label for r in expand(load_spec(spec), out)}
    assert [keys[r["key"]] for r in rows] == [r["label"] for r in rows]
    for r in ok:
        assert r["status"] == "ok" and r["converged"] == "true" and r["deployment"] == "leader"
        assert 0 < float(r["max_final_error_m"]) < 0.01
        assert 0 < float(r["arrival_s"]) <= 1.28  # within the 4 domains of 320 ms
        assert 0 < float(r["tracking_rms_m"]) < 0.01
        assert r["qp_failures"] == "0" and r["dropped"] == "0"
        assert len(r["commit"].split("+")[0]) == 40
        assert r["scenario_name"] == "short-n2"
        assert Path(r["scenario_file"]).resolve() == SHORT.resolve()
        assert not Path(r["scenario_file"]).is_absolute() or not SHORT.resolve().is_relative_to(Path.cwd())
        summary = json.loads((Path(r["folder"]) / "summary.json").read_text())
        assert summary["sweep"]["key"] == r["key"]
        assert (Path(r["folder"]) / "log.mcap").exists() and not (Path(r["folder"]) / "trajectory.csv").exists()
    for r in bad:
        assert r["status"] == "error" and r["agents[5].payload_kg"] == "1"
        assert "agents[5].payload_kg" in r["error"] and "2 entries" in r["error"]
    md = (out / "results.md").read_text()
    assert all(f"`{r['key']}`" in md for r in rows)
    assert "## Per grid point (over seeds)" in md and "fig-net_delay_ms.png" in md
    assert (out / "fig-net_delay_ms.png").stat().st_size > 10_000
    points = read_csv(out / "points.csv")
    assert [(p["net.delay_ms"], p["runs"], p["success_rate"]) for p in points] == [("0", "2", "1"), ("20", "2", "1"),
                                                                                   ("", "2", "0")]  # fmt: skip


def test_the_template_delays_the_wireless_links_and_leaves_the_onboard_ones(tiny: tuple[Path, Path, int]) -> None:
    _, out, _ = tiny
    rows = read_csv(out / "results.csv")
    for r in rows[:4]:
        links = json.loads((Path(r["folder"]) / "summary.json").read_text())["links"]
        want = 20 if r["net.delay_ms"] == "20" else 1  # 0 ms = the bus's one tick
        for ln in links:
            d = ln["delay_ms"]
            expect = 1 if "simhost" in (ln["from"], ln["to"]) else want
            assert (d["min"], d["max"]) == (expect, expect), ln
        assert {(ln["from"], ln["to"]) for ln in links} >= {("agent/1", "supervisor"), ("supervisor", "agent/2")}
        assert float(r["wireless_delay_p50_ms"]) == want
        assert float(r["state_age_max_ms"]) >= want  # the planner's inputs are at least one delay old


@pytest.mark.slow
def test_resume_skips_finished_runs_and_redoes_only_a_missing_one(tiny: tuple[Path, Path, int]) -> None:
    spec_path, out, _ = tiny
    spec = load_spec(spec_path)
    rows = read_csv(out / "results.csv")
    ok = [r for r in rows if r["status"] == "ok"]
    mtimes = {r["key"]: (Path(r["folder"]) / "summary.json").stat().st_mtime_ns for r in ok}
    again = run_sweep(spec, out, InlineExecutor(), log=quiet())
    assert (again.skipped, again.executed, again.failed) == (4, 0, 2)  # the 2 invalid rows are re-resolved only
    assert all(r["resumed"] for r in again.rows if r["status"] == "ok")
    assert {r["key"]: (Path(r["folder"]) / "summary.json").stat().st_mtime_ns for r in ok} == mtimes
    redo = ok[1]
    (Path(redo["folder"]) / "summary.json").unlink()
    third = run_sweep(spec, out, InlineExecutor(), log=quiet())
    assert (third.skipped, third.executed) == (3, 1)
    assert [r["key"] for r in third.rows if r["status"] == "ok" and not r["resumed"]] == [redo["key"]]


def test_sweep_json_keeps_the_runs_worker_time_and_commits_across_a_resume(tiny: tuple[Path, Path, int],
                                                                          tmp_path: Path) -> None:  # fmt: skip
    spec_path, first_out, _ = tiny
    out = tmp_path / "copy"
    shutil.copytree(first_out, out)
    first = json.loads((out / "sweep.json").read_text())
    assert first["worker_s"] > 0 and first["rerun_s"] == pytest.approx(first["worker_s"] / 2)  # --jobs 2
    assert coloco_main(["sweep", str(spec_path), "--jobs", "1", "--out", str(out), "--quiet", "--no-figures"]) == 1
    again = json.loads((out / "sweep.json").read_text())
    assert (again["executed"], again["skipped"], again["failed"]) == (0, 4, 2)  # the 2 invalid rows: nothing to run
    summaries = [json.loads(f.read_text())["sweep"] for f in (out / "runs").glob("*/summary.json")]
    assert len(summaries) == 4
    worker_s = sum(s["wall_s"] for s in summaries)  # what the runs recorded (another test may redo one)
    assert again["worker_s"] == pytest.approx(worker_s) and again["rerun_s"] == pytest.approx(worker_s)  # --jobs 1
    assert sorted(again["commits"]) == sorted({s["commit"] for s in summaries})
    assert again["wall_s"] < first["wall_s"]


def test_runs_start_seed_by_seed_so_a_cut_off_sweep_holds_whole_seeds(tmp_path: Path) -> None:
    spec = load_spec(write_spec(tmp_path, {"seeds": [7, 3, 5], "grid": {"deployment": ["homogeneous", "leader"]}}))
    runs = expand(spec, tmp_path)
    assert [r.seed for r in runs] == [7, 3, 5, 7, 3, 5]  # expansion is grid-major
    ordered = seed_major(runs, spec.seeds)
    assert [r.seed for r in ordered] == [7, 7, 3, 3, 5, 5]
    assert [r.point.label for r in ordered[:2]] == [runs[0].point.label, runs[3].point.label]
    assert sorted(r.key for r in ordered) == sorted(r.key for r in runs)


@pytest.mark.slow
def test_sigterm_stops_the_sweep_with_the_tables_of_the_finished_runs_and_the_rerun_resumes(tmp_path: Path) -> None:
    spec = write_spec(tmp_path, {"seeds": [0, 1, 2, 3], "keep_logs": False, "grid": {"net.delay_ms": [0, 10]}})
    out = tmp_path / "out"
    command = [sys.executable, "-m", "coloco", "sweep", str(spec), "--jobs", "1", "--out", str(out), "--no-figures"]
    stopped = sigterm_after_first_result(command)
    stdout, stderr, workers = stopped.stdout, stopped.stderr, stopped.children
    assert stopped.returncode == 130, stderr
    assert "interrupted; waiting for the runs in flight" in stderr
    assert "INTERRUPTED:" in stdout and "of 8 runs finished; the same command resumes" in stdout
    finished = read_csv(out / "results.csv")
    assert 1 <= len(finished) < 8 and all(r["status"] == "ok" for r in finished)
    assert "**interrupted** with" in (out / "results.md").read_text()
    assert json.loads((out / "sweep.json").read_text())["interrupted"] is True
    assert procfs.wait_gone(workers, timeout=10) == []  # the pool's workers ended with the sweep
    again = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    resumed = re.search(r"(\d+) rows \(\d+ runs\) already finished", again.stderr)
    assert resumed and int(resumed.group(1)) >= len(finished)  # (the run in flight at the signal may have ended)
    assert len(read_csv(out / "results.csv")) == 8


def test_a_run_that_raises_is_an_error_result_not_an_exception(tmp_path: Path) -> None:
    spec = load_spec(write_spec(tmp_path, {}))
    (run,) = expand(spec, tmp_path)
    blocker = tmp_path / "file"
    blocker.write_text("")
    result = execute_run(dataclasses.replace(run, run_dir=str(blocker / "run")))  # a folder under a file
    assert result["status"] == "error" and result["error"].startswith(("FileExistsError", "NotADirectoryError"))


def test_an_interrupted_run_leaves_no_summary_so_the_next_invocation_runs_it(tmp_path: Path,
                                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    spec = load_spec(write_spec(tmp_path, {}))
    (run,) = expand(spec, tmp_path)

    def interrupted(_scenario: Path, options: Any) -> tuple[dict[str, Any], Path]:
        reason = "interrupted by the user during start-up (1 of 5 participants had joined)"
        return {"interrupted": "start-up", "failure": {"role": "", "tick": 0, "reason": reason}}, options.out

    monkeypatch.setattr("coloco.deploy.sweeps.sweep_run.launch", interrupted)
    result = execute_run(run)
    assert result["status"] == "error" and result["error"].startswith("interrupted by the user during start-up")
    assert not (Path(run.run_dir) / "summary.json").exists()


def crash_if_homogeneous(spec: Any) -> dict[str, Any]:
    """Worker for the crash test: the homogeneous run kills its worker process."""
    if "homogeneous" in spec.label:
        os._exit(3)
    return execute_run(spec)


@pytest.mark.slow
def test_a_worker_that_dies_is_a_crash_row_and_the_sweep_goes_on(tmp_path: Path) -> None:
    spec = load_spec(write_spec(tmp_path, {"keep_logs": False, "grid": {"deployment": ["homogeneous", "leader"]}}))
    result = run_sweep(spec, tmp_path / "out", LocalPoolExecutor(2, worker=crash_if_homogeneous), log=quiet())
    by_dep = {r["axes"]["deployment"]: r for r in result.rows}
    assert by_dep["homogeneous"]["status"] == "crash" and "worker died" in by_dep["homogeneous"]["error"]
    assert by_dep["leader"]["status"] == "ok" and by_dep["leader"]["converged"]
    assert result.crashed == 1


# -- the Dask executor ---------------------------------------------------------------------------
def dask_processes() -> list[int]:
    """This process's children (the nannies) and theirs (the workers)."""
    nannies = procfs.children(os.getpid())
    return [*nannies, *(w for n in nannies for w in procfs.children(n))]


@pytest.mark.slow
def test_dask_local_cluster_runs_the_sweep_like_the_local_pool_on_loopback_only(tmp_path: Path) -> None:
    spec = load_spec(write_spec(tmp_path, {"keep_logs": False, "grid": {"net.delay_ms": [0, 20]}}))
    pool = LocalPoolExecutor(2)
    try:
        local = run_sweep(spec, tmp_path / "local", pool, log=quiet())
    finally:
        pool.shutdown()
    before = set(procfs.children(os.getpid()))
    executor = DaskExecutor(2)
    try:
        assert executor.capacity == 2 and len(executor.worker_pids) == 2
        on_dask = run_sweep(spec, tmp_path / "dask", executor, log=quiet())
        cluster = [os.getpid(), *dask_processes()]
        held = procfs.sockets_of(cluster)
        assert any(s.listening for _, s in held)  # the scheduler and the workers do listen ...
        assert procfs.exposure(cluster) == []  # ... on loopback only, and nothing is UDP
    finally:
        executor.shutdown()
    assert [r["status"] for r in on_dask.rows] == ["ok", "ok"]
    for a, b in zip(local.rows, on_dask.rows, strict=True):
        assert (a["key"], a["converged"], a["max_final_error_m"]) == (b["key"], b["converged"], b["max_final_error_m"])
    assert procfs.wait_gone(set(procfs.children(os.getpid())) - before, timeout=10) == []  # the cluster is gone


@pytest.mark.slow
def test_a_run_that_kills_its_dask_worker_is_a_crash_row_and_the_sweep_goes_on(tmp_path: Path) -> None:
    cloudpickle = pytest.importorskip("cloudpickle")  # a dependency of dask.distributed
    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import this test module
    spec = load_spec(write_spec(tmp_path, {"keep_logs": False, "grid": {"deployment": ["homogeneous", "leader"]}}))
    executor = DaskExecutor(2, worker=crash_if_homogeneous)
    try:
        result = run_sweep(spec, tmp_path / "out", executor, log=quiet())
    finally:
        executor.shutdown()
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    by_dep = {r["axes"]["deployment"]: r for r in result.rows}
    assert by_dep["homogeneous"]["status"] == "crash" and "worker died" in by_dep["homogeneous"]["error"]
    assert by_dep["leader"]["status"] == "ok" and by_dep["leader"]["converged"]
    assert result.crashed == 1


# -- the shipped studies -------------------------------------------------------------------------
@pytest.mark.slow
def test_the_study_specs_load_and_expand_to_their_documented_sizes() -> None:
    full = load_spec(STUDIES / "comms-reduced.yaml")
    runs = expand(full, Path("unused"))
    assert len(runs) == (2 * 2 * 2 * (6 + 2 * 5) + 2 * 4 * 4) * 3
    # loss 0 of both models = delay 0, and plan lead 30 = 'compensated': run once
    assert len({r.key for r in runs}) == (2 * 2 * 2 * (6 + 4 * 2) + 2 * 3 * 4) * 3
    assert all(r.error is None for r in runs)
    quick = expand(load_spec(STUDIES / "comms-reduced-quick.yaml"), Path("unused"))
    assert 3 <= len({r.key for r in quick}) <= 8 and all(r.error is None for r in quick)


def committed_runs(study: str, rows: int) -> tuple[dict, list[dict]]:
    """The study's spec expanded (``rows`` rows, unique keys), by key, and the sweep record of every finished run
    committed under studies/<study>/runs/."""
    runs = expand(load_spec(STUDIES / f"{study}.yaml"), Path("unused"))
    assert len(runs) == rows and len({r.key for r in runs}) == len(runs)
    folders = (ROOT / "studies" / study / "runs").glob("*/summary.json")
    return {r.key: r for r in runs}, [json.loads(f.read_text())["sweep"] for f in folders]


def test_comms_full_spec_keeps_the_keys_and_labels_of_its_finished_runs() -> None:
    """Blocks appended to comms-full.yaml (the distributed deployment, issue 14) add rows without moving the
    committed runs: every finished run's key is still a row of the spec, under the same label, and the earlier
    blocks keep their indices (the figures name them)."""
    by_key, finished = committed_runs("comms-full", 115 * 5)
    runs = list(by_key.values())
    assert len(finished) == len(runs)  # every row has run (sessions 12, 13)
    for s in finished:
        assert s["key"] in by_key and by_key[s["key"]].label == s["label"], s["label"]
    deployments = {b: {r.scenario["deployment"] for r in runs if r.point.block == b} for b in range(22)}
    assert deployments[0] == {"leader", "homogeneous"} and deployments[13] == {"leader"}
    assert all(deployments[b] == {"distributed"} for b in (9, 10, 11, 12, 14, 15, 16))
    assert all(deployments[b] == {"admm"} for b in (17, 18, 19, 20, 21))  # sessions 13, 14


def test_coupling_full_spec_keeps_the_keys_and_labels_of_its_finished_runs() -> None:
    """Blocks appended to coupling-full.yaml (the distributed deployment, issue 15) add rows without moving the
    committed runs: every finished run's key is still a row of the spec, under the same label, and the earlier
    blocks keep their indices (the figures name them)."""
    by_key, finished = committed_runs("coupling-full", 74 + 2 * (6 * 3 + 10) + 3 * 3 * 3)
    runs = list(by_key.values())
    assert len(finished) == len(runs)  # every row has run (session 12)
    for s in finished:
        assert s["key"] in by_key and by_key[s["key"]].label == s["label"], s["label"]
    blocks = range(16)
    deployments = {b: {r.scenario.get("deployment", "leader") for r in runs if r.point.block == b} for b in blocks}
    controllers = {b: {r.scenario["controller"] for r in runs if r.point.block == b} for b in blocks}
    assert all(deployments[b] == {"leader"} for b in (*range(10), 14, 15))
    assert all(deployments[b] == {"distributed"} for b in (10, 11, 12, 13))
    assert controllers[0] == controllers[2] == controllers[10] == {"supervisory"}
    assert controllers[1] == controllers[3] == controllers[9] == {"individual"}
    terrain = {b: {r.scenario["terrain"]["kind"] for r in runs if r.point.block == b} for b in blocks}
    assert terrain[0] == terrain[1] == terrain[11] == terrain[13] == {"steps"}
    assert terrain[2] == terrain[10] == terrain[12] == {"flat"}
    rho = {b: {r.scenario["mpc"].get("agreement_weight") for r in runs if r.point.block == b} for b in (10, 12)}
    assert rho == {10: {None}, 12: {1000.0}}  # 10, 11: the full-order default; 12, 13: the sensitivity
    more = {r.scenario["name"] for r in runs if r.point.block in (14, 15)}  # session 13
    assert more == {"coupled-full-steps-n3", "heavy-full-n2", "heavy-full-n4"} and controllers[15] == {"individual"}


def test_comms_distributed_spec_keeps_the_keys_and_labels_of_its_finished_runs() -> None:
    """Blocks appended to comms-distributed.yaml (session 12: more delays and losses, fewer ADMM iterations, the
    graph shapes) add rows without moving the committed runs: every finished run that the spec still has is a row
    under the same key and label, the 65 runs of blocks 0-3 among them, and the blocks keep their indices."""
    by_key, finished = committed_runs("comms-distributed", 64 * 5)
    runs = list(by_key.values())
    assert all(r.error is None for r in runs)
    # every finished run is a row (session 14 removed ten folders of an older ADMM block that no row had any more)
    kept = [s for s in finished if s["key"] in by_key]
    assert len(kept) >= 65 and len(finished) == len(kept)
    for s in kept:
        assert by_key[s["key"]].label == s["label"], s["label"]
    first = [r for r in runs if r.point.block <= 3]
    assert len(first) == 65 and all(r.key in {s["key"] for s in kept} for r in first)
    blocks = {b: {r.scenario["deployment"] for r in runs if r.point.block == b} for b in range(13)}
    assert blocks[0] == blocks[4] == blocks[5] == blocks[6] == {"distributed"}
    assert all(blocks[b] == {"admm"} for b in (1, 2, 7, 8, 9, 10)) and blocks[3] == blocks[11] == blocks[12]
    names = {r.scenario["name"] for r in runs if r.point.block in (11, 12)}
    assert names == {"triangle-n3", "star-n5", "ring-n6", "coupled-n4"}
    assert {r.scenario["name"] for r in runs if r.point.block <= 10} == {"paper-n2"}


def test_results_columns_are_unique_with_a_scenario_axis(tmp_path: Path) -> None:
    """The grid's ``scenario`` axis (n2, n3, …) and the run's scenario name are two columns."""
    spec = load_spec(write_spec(tmp_path, {"grid": {"scenario": {"short": str(SHORT)}}}))
    assert "scenario" in spec.axes
    write_results_csv(tmp_path / "results.csv", spec, [])
    with (tmp_path / "results.csv").open() as fh:
        header = next(csv.reader(fh))
    assert len(header) == len(set(header)), header
    assert {"scenario", "scenario_name", "scenario_file"} <= set(header)


def test_full_order_coupling_columns_and_their_point_means() -> None:
    from coloco.deploy.sweeps.sweep import _coupling_columns
    from coloco.deploy.sweeps.sweep_report import aggregate

    summary = {"peak_bar_force_n": 30.0, "rms_bar_force_n": [4.0, 9.0], "link_drift_max_m": [0.002, 0.001],
               "peak_torque_nm": {"hip_roll": 10.0, "hip_pitch": 50.0, "knee": 70.0, "arm": 99.0}}
    cols = _coupling_columns(summary)
    assert cols == {"peak_bar_force_n": 30.0, "rms_bar_force_max_n": 9.0, "link_drift_max_m": 0.002,
                    "peak_leg_torque_nm": 70.0}  # the arm is not a leg
    assert set(_coupling_columns({"final_error_m": [0.0]}).values()) == {None}  # reduced order
    rows = [{"status": "ok", "converged": True, **cols},
            {"status": "ok", "converged": False, **cols, "peak_bar_force_n": 10.0, "link_drift_max_m": 0.004},
            {"status": "error", "converged": False}]
    agg = aggregate(rows)
    assert agg["peak_bar_force_mean_n"] == pytest.approx(20.0) and agg["rms_bar_force_mean_n"] == pytest.approx(9.0)
    assert agg["link_drift_mean_m"] == pytest.approx(0.003) and agg["peak_leg_torque_mean_nm"] == pytest.approx(70.0)
