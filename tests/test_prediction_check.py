# SPDX-License-Identifier: Apache-2.0
"""``coloco predictions``: the leader's stale-state predictions checked from the run log alone."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from coloco.cli import main as coloco_main
from coloco.deploy.launch import LaunchOptions, launch
from coloco.deploy.prediction_check import PREDICTORS, Report, _truth, check_predictions, format_check
from coloco.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
SHORT = Path(__file__).resolve().parent / "fixtures" / "short-n2.yaml"


@pytest.fixture(scope="module")
def lossy_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The reduced-order paper scenario over 20 ms ± 5 ms links with 5 % loss (planned 30 ms ahead)."""
    out = tmp_path_factory.mktemp("pred") / "run"
    summary, out = launch(ROOT / "deploy/scenarios/paper-n2.yaml", LaunchOptions(
        transport="memory", out=out, net=ROOT / "deploy/net/lossy.yaml", plots=False))  # fmt: skip
    assert summary["converged"]
    return out / "log.mcap"


@pytest.mark.slow
def test_the_lip_predicts_the_reduced_world_exactly_and_reproduces_the_plans_first_state(lossy_log: Path) -> None:
    check = check_predictions(lossy_log)
    assert check.events >= 15 and check.skipped == 0
    assert np.median(check.ages_ms) > 40  # 20 ms link + the 30 ms lead
    pos, vel = check.position_m, check.velocity_mps
    # The run's planner predicted with the same held reports: its plans start where predict_to lands.
    np.testing.assert_allclose(pos["planned"], pos["lip"], atol=1e-9)
    np.testing.assert_allclose(vel["planned"], vel["lip"], atol=1e-9)
    # The LIP is the plant here: what remains is the truth's interpolation between reports.
    assert np.median(pos["lip"]) < 1e-5 and np.median(vel["lip"]) < 2e-3
    assert np.median(pos["held"]) > 100 * np.median(pos["lip"])
    assert np.median(vel["const_acc"]) > 2 * np.median(vel["lip"])
    text = format_check(check, lossy_log)
    assert all(name in text for name in PREDICTORS) and "planning events" in text


@pytest.mark.slow
def test_the_command_prints_json_statistics(lossy_log: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert coloco_main(["predictions", str(lossy_log), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["predictors"]) == set(PREDICTORS)
    assert data["predictors"]["held"]["position_mm"]["count"] == 2 * data["events"]
    assert data["state_age_ms"]["max"] <= 100


def test_the_truth_is_the_hermite_curve_through_the_reports_around_the_event() -> None:
    # A COM moving as x(t) = t³ (a cubic: the Hermite curve through two exact samples is exact).
    reports = [Report(0, t, np.array([t**3, 0.0]), np.array([3 * t**2, 0.0]), None) for t in (0.0, 0.01, 0.02)]
    com, vel = _truth(reports, 0.011, max_gap=0.002)  # type: ignore[misc]
    assert com[0] == pytest.approx(0.011**3, rel=1e-12) and vel[0] == pytest.approx(3 * 0.011**2, rel=1e-12)
    assert _truth(reports, 0.015, max_gap=0.002) is None  # 5 ms from either report
    assert _truth(reports, 0.025, max_gap=0.01) is None  # after the last report
    com, _ = _truth(reports, 0.02, max_gap=0.0)  # type: ignore[misc]
    assert com[0] == pytest.approx(0.02**3)


@pytest.mark.slow
def test_a_homogeneous_log_is_refused_by_name(tmp_path: Path) -> None:
    scenario = tmp_path / "homogeneous.yaml"
    scenario.write_text(SHORT.read_text() + "\ndeployment: homogeneous\n")
    _, out = launch(scenario, LaunchOptions(transport="memory", out=tmp_path / "run", plots=False))
    with pytest.raises(ConfigError) as err:
        check_predictions(out / "log.mcap")
    assert err.value.field == "deployment" and "leader" in err.value.reason
    assert coloco_main(["predictions", str(tmp_path / "missing.mcap")]) == 2
