# SPDX-License-Identifier: Apache-2.0
"""The full-order co-simulation over the bus: PyBullet world, supervisor and whole-body QP agents
as roles; summary, figures and replay from the log."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from coloco.bus.protocol import WBC_TORQUE, TorqueCommand
from coloco.cli import main
from coloco.deploy.assemble import full_order
from coloco.deploy.config.scenario import load_scenario
from coloco.deploy.records.log_record import fullorder_from_log
from coloco.deploy.run import replay as replay_module
from coloco.deploy.run.launch import LaunchOptions, launch
from coloco.deploy.run.prediction_check import check_predictions
from coloco.deploy.run.replay import replay
from coloco.deploy.sweeps.sweep_metrics import tracking_rms_m

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow  # every test shares a full-order walk


@pytest.fixture(scope="module")
def short_full(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    """full-n2 (0.5 kg bar) cut to 4 domains, launched in-process with the lossy profile."""
    tmp = tmp_path_factory.mktemp("full")
    data = yaml.safe_load((ROOT / "deploy/scenarios/full-n2.yaml").read_text())
    data["domains"] = 4
    path = tmp / "full-n2-short.yaml"
    path.write_text(yaml.safe_dump(data))
    opts = LaunchOptions(transport="memory", out=tmp / "run", net=ROOT / "deploy/net/lossy.yaml", seed=2)
    return launch(path, opts)


def test_short_full_order_walk_over_the_bus(short_full) -> None:
    summary, out = short_full
    assert summary["ok"] and summary["log_complete"]
    assert summary["fell"] == [False, False]
    assert summary["qp_failures"] == 0 and summary["plan_failures"] == 0
    for key in ("success", "final_error_m", "peak_torque_nm", "peak_delta_norm", "com_rms_error_m",
                "agent_tick_ms", "event_ms", "rtf", "role_tick_cpu_ms"):  # fmt: skip
        assert key in summary
    assert sorted(summary["role_tick_cpu_ms"]) == ["agent/1", "agent/2", "simhost", "supervisor"]
    assert summary["role_tick_cpu_ms"]["simhost"] > summary["role_tick_cpu_ms"]["supervisor"] > 0  # PyBullet steps
    assert set(summary["peak_torque_nm"]) == {"hip_roll", "hip_pitch", "knee", "arm"}
    assert max(summary["com_rms_error_m"]) < 0.02
    # The plan really crossed a lossy 20 ms link.
    plan_links = [ln for ln in summary["links"] if ln["key"] == "plan/supervisor"]
    assert plan_links and all(ln["delay_ms"]["min"] >= 5 for ln in plan_links)
    for png in ("outputs.png", "torques.png", "delta.png", "com_paths.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"


def test_the_record_from_the_log_starts_at_the_agents_first_com_not_at_the_origin(short_full) -> None:
    summary, out = short_full
    scenario = load_scenario(out.parent / "full-n2-short.yaml")
    full, _desc = full_order(scenario)
    record, _final, _fell, _domains = fullorder_from_log(out / "log.mcap", full)
    np.testing.assert_array_equal(record.com[0], record.com[1])  # tick 0: no diagnostic yet, held back
    assert np.abs(record.com[0, :, :2] - [[0.0, 0.0], [0.0, 1.0]]).max() < 0.02  # the starts
    positions = np.concatenate([record.com[:, :, :2], np.asarray(summary["final_com_m"])[None]])
    assert summary["tracking_rms_m"] == pytest.approx(tracking_rms_m(full, positions, 1e-3))
    assert summary["tracking_rms_m"] < 0.015  # a zero first row alone would add 1 m / sqrt(2 T) ≈ 20 mm here



def test_plot_command_draws_the_figures_from_the_log(short_full, tmp_path: Path, capsys) -> None:
    _, out = short_full
    assert main(["plot", str(out / "log.mcap"), "--out", str(tmp_path)]) == 0
    assert {p.name for p in tmp_path.iterdir()} == {"outputs.png", "torques.png", "delta.png", "com_paths.png"}


def test_a_full_order_run_logs_only_what_the_topic_table_says(short_full) -> None:
    from log_checks import topic_violations

    _, out = short_full
    roles = ["simhost", "supervisor", "agent/1", "agent/2"]
    assert topic_violations(out / "log.mcap", "pybullet", "leader", roles) == []


@pytest.mark.parametrize("component", ["supervisor", "agent/2"])
def test_full_order_components_replay_exactly(short_full, component: str) -> None:
    _, out = short_full
    r = replay(out / "log.mcap", component, exact=True)
    assert r.ok, r.mismatch
    assert r.verdict == "identical"
    assert r.outputs_compared >= 8  # supervisor: a plan and an event per domain; agent: 2 per tick


def test_replay_catches_a_controller_gain_changed_by_one_percent(short_full, monkeypatch) -> None:
    _, out = short_full
    original = replay_module.build_role

    def stiffer(scenario, name):
        return original(dataclasses.replace(scenario, wbc=dataclasses.replace(scenario.wbc, com=(404.0, 40.0))), name)

    monkeypatch.setattr(replay_module, "build_role", stiffer)
    r = replay(out / "log.mcap", "agent/2")
    tau = r.ledger.rows[(TorqueCommand.TYPE, "tau")]
    assert not r.ok and re.match(r"tick \d+: (cmd|diag)/agent/2#\d+\.(tau|forces): ", r.mismatch)
    assert tau.first_exceeded_tick < 50 and tau.exceeded > 1000 and tau.max_abs > 5 * WBC_TORQUE.abs_tol


def test_render_draws_snapshots_and_a_gif_from_the_log(short_full, tmp_path: Path, capsys) -> None:
    _, out = short_full
    assert main(["render", str(out / "log.mcap"), "--out", str(tmp_path), "--fps", "2", "--snapshots", "2",
                 "--size", "160", "120"]) == 0  # fmt: skip
    from PIL import Image

    gif = Image.open(tmp_path / "run.gif")
    assert gif.n_frames >= 2 and gif.size == (160, 120)
    snaps = sorted(tmp_path.glob("snapshot_*.png"))
    assert len(snaps) == 2
    pixels = np.asarray(Image.open(snaps[0]))
    assert pixels.std() > 5  # not a blank image


def test_diagnostics_carry_outputs_and_rates_consistent_over_ticks(short_full) -> None:
    """Each agent's logged ẏ is the time derivative of its logged y: between consecutive ticks of one
    domain (no stance switch) the finite difference of y matches the mean of ẏ (the COM rows, 1 ms)."""
    from coloco.bus.log_reader import iter_sent
    from coloco.bus.messages import decode_message
    from coloco.bus.protocol import AgentDiagnostics

    _, out = short_full
    diags = [decode_message(env) for env, _raw, _f in iter_sent(out / "log.mcap", keys=["diag/agent/1"])]
    assert diags and all(isinstance(d, AgentDiagnostics) and d.ydot.shape == d.y.shape == (22,) for d in diags)
    y = np.array([d.y[:3] for d in diags])
    ydot = np.array([d.ydot[:3] for d in diags])
    same_domain = np.diff([d.domain for d in diags]) == 0
    fd = np.diff(y, axis=0) / 1e-3
    mid = 0.5 * (ydot[1:] + ydot[:-1])
    err = np.abs(fd - mid)[same_domain]
    scale = np.median(np.abs(mid))
    assert scale > 1e-4  # the rates are not trivially zero (≈ 1 mm/s here)
    assert np.median(err) < 0.1 * scale


def test_late_plan_keep_walks_each_domain_on_the_previous_plan(short_full, tmp_path: Path) -> None:
    """Over 20 ms links every plan arrives after its domain started: by default the agents rebuild their
    references then; with ``comms.late_plan: keep`` only domain 1, which no plan covered, takes its
    late plan, and every later domain is walked on the plan made one domain earlier."""
    rebuilt, out = short_full
    data = yaml.safe_load((out.parent / "full-n2-short.yaml").read_text())
    data["comms"] = {**(data.get("comms") or {}), "late_plan": "keep"}
    path = tmp_path / "keep.yaml"
    path.write_text(yaml.safe_dump(data))
    kept, _ = launch(path, LaunchOptions(transport="memory", out=tmp_path / "run", net=ROOT / "deploy/net/lossy.yaml",
                                         seed=2, plots=False))  # fmt: skip
    for i in (1, 2):
        assert rebuilt["roles"][f"agent/{i}"]["late_rebuilds"] >= 3
        assert kept["roles"][f"agent/{i}"]["late_rebuilds"] == 1  # domain 1
        assert kept["roles"][f"agent/{i}"]["domains_without_plan"] == 1
    assert kept["ticks"] == rebuilt["ticks"]


def test_the_prediction_check_reads_a_full_order_log(short_full) -> None:
    """The plan's first state is the LIP prediction, its velocities projected onto the links."""
    _summary, out = short_full
    check = check_predictions(out / "log.mcap")
    assert check.events == 3 and min(check.ages_ms) >= 5  # domains 2-4, over the 20 ms lossy links
    np.testing.assert_allclose(check.position_m["planned"], check.position_m["lip"], atol=1e-12)
    assert np.median(check.position_m["lip"]) < np.median(check.position_m["held"])
    assert all(np.isfinite(check.velocity_mps[name]).all() for name in check.velocity_mps)
