# SPDX-License-Identifier: Apache-2.0
"""Replay as a regression test on any machine: bounds per message type, the bars' null space of the
plan's COPs, the committed fixture under every PIQP build the CPU runs, and real changes caught."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import typing
from pathlib import Path

import numpy as np
import pytest

from coloco.bus.messages import REGISTRY, Tolerance
from coloco.bus.protocol import PLANNED_STATE, AgentDiagnostics, PlanMessage
from coloco.cli import main
from coloco.deploy.config.scenario import load_scenario
from coloco.deploy.run import replay as replay_module
from coloco.deploy.run.launch import LaunchOptions, launch
from coloco.deploy.run.replay import bar_projector, replay
from coloco.deploy.run.replay_compare import LEFT_OUT, DeviationLedger, bounds_table
from coloco.models.lip import InterconnectedLIP

HERE = Path(__file__).resolve().parent
FIXTURE = HERE / "fixtures/short-n2-lossy.mcap"
COMPONENTS = ("simhost", "supervisor", "agent/1", "agent/2")
sys.path.insert(0, str(HERE))
import piqp_builds  # noqa: E402


def with_mpc(monkeypatch: pytest.MonkeyPatch, **changes: object) -> None:
    """Make every replayed role's scenario use other MPC settings."""
    original = replay_module.build_role

    def changed(scenario, name):
        return original(dataclasses.replace(scenario, mpc=dataclasses.replace(scenario.mpc, **changes)), name)

    monkeypatch.setattr(replay_module, "build_role", changed)


def test_every_float_field_of_every_message_type_states_its_replay_bound() -> None:
    ours = [cls for cls in REGISTRY.values() if cls.TYPE.startswith("coloco/")]  # not the tests' toy types
    assert len(ours) >= 11
    for cls in ours:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            is_float = hints[f.name] is float or "shape" in f.metadata
            if is_float and f.name not in cls.WALL_CLOCK:
                tol = cls.REPLAY_TOLERANCE.get(f.name)
                assert isinstance(tol, Tolerance), f"{cls.TYPE}.{f.name} has no replay bound"
                assert 0.0 <= tol.abs_tol <= 1e-3 and tol.unit, (cls.TYPE, f.name, tol)
        assert set(cls.REPLAY_TOLERANCE) <= {f.name for f in dataclasses.fields(cls)}, cls.TYPE


def test_docs_list_the_bounds_the_code_states() -> None:
    text = (HERE.parent / "docs/LOGS.md").read_text()
    assert "\n".join(bounds_table()) in text


def test_the_bar_projector_leaves_out_exactly_the_cop_shifts_that_move_no_com() -> None:
    scenario = load_scenario(HERE / "fixtures/short-n2.yaml")
    project = bar_projector(scenario)
    body = {"states": [[0.0, 0.0, 0.0, 1.0, 0, 0, 0, 0]]}  # bar along y
    along = np.array([[0.0, 2e-5, 0.0, -2e-5]])  # opposite shifts along the bar
    common = np.array([[3e-5, 2e-5, 3e-5, 2e-5]])  # both agents the same way
    np.testing.assert_allclose(project(body, along), 0.0, atol=1e-20)
    np.testing.assert_allclose(project(body, common), common, atol=1e-20)
    # Four agents in a zig-zag: what is left out lies in range(Jᵀ) and changes no predicted state.
    n = 4
    scenario4 = dataclasses.replace(scenario, agents=tuple(scenario.agents[0] for _ in range(n)))
    lip = InterconnectedLIP(n)
    r = np.array([0.0, 0.0, 0.3, 1.0, -0.2, 2.0, 0.1, 3.1])
    x = np.concatenate([r, np.zeros(2 * n)])
    _, B, _ = lip.linearize(x, np.zeros(2 * n), 0.08, "zoh")
    diff = np.random.default_rng(1).normal(size=(3, 2 * n)) * 1e-5
    kept = bar_projector(scenario4)({"states": [x.tolist()]}, diff)
    left_out = diff - kept
    J = lip.constraint_jacobian(r)
    np.testing.assert_allclose(kept @ J.T, 0.0, atol=1e-18)  # nothing along the bars is kept
    mu = np.linalg.lstsq(J.T, left_out.T, rcond=None)[0]
    np.testing.assert_allclose(J.T @ mu, left_out.T, atol=1e-18)  # all that is left out is along the bars
    assert np.abs(B @ left_out.T).max() < 1e-9 * np.abs(B @ diff.T).max() + 1e-20  # and moves no COM


def test_the_individual_baseline_plans_without_bars_so_nothing_is_left_out() -> None:
    scenario = dataclasses.replace(load_scenario(HERE / "fixtures/short-n2.yaml"), controller="individual")
    diff = np.array([[0.0, 2e-5, 0.0, -2e-5]])
    np.testing.assert_array_equal(bar_projector(scenario)({"states": [[0.0] * 8]}, diff), diff)


def test_the_ledger_keeps_each_fields_largest_deviation_and_the_first_one_beyond_its_bound() -> None:
    ledger = DeviationLedger(projectors={"bars": lambda _b, d: d})
    plan = {"planner": "supervisor", "sample": 0, "sample_time": 0.08, "n_agents": 1, "status": "solved",
            "event_ms": 1.0, "solve_ms": 0.5, "state_age_ms": 0.0, "states": [[0.0] * 4],
            "cops": [[1.0, 2.0]]}  # fmt: skip
    small = dict(plan, states=[[1e-9, 0.0, 0.0, 0.0]], event_ms=7.0)  # within bound; wall clock ignored
    large = dict(plan, states=[[0.0, 0.0, 5e-6, 0.0]])
    assert ledger.compare(PlanMessage.TYPE, plan, small, 3, "plan/supervisor#0") is None
    problem = ledger.compare(PlanMessage.TYPE, plan, large, 9, "plan/supervisor#1")
    assert problem.startswith("plan/supervisor#1.states: element 2") and f"bound {PLANNED_STATE.abs_tol:g}" in problem
    ledger.compare(PlanMessage.TYPE, plan, small, 12, "plan/supervisor#2")
    row = ledger.rows[(PlanMessage.TYPE, "states")]
    assert (row.max_abs, row.exceeded, row.first_exceeded_tick) == (5e-6, 1, 9)
    assert row.at == "tick 9, plan/supervisor#1, element 2" and row.verdict == "CHANGED from tick 9"
    assert ledger.first_mismatch == f"tick 9: {problem}"
    assert (PlanMessage.TYPE, "event_ms") not in ledger.rows
    assert ledger.compare(PlanMessage.TYPE, plan, dict(plan, status="failed"), 13, "p").endswith("replayed 'failed'")


def test_solver_work_counts_are_reported_and_compared_only_in_an_exact_replay() -> None:
    diag = {"agent": 1, "tick": 5, "domain": 1, "status": "solved", "fallback": False, "delta_norm": 0.1,
            "iterations": 9, "solve_ms": 0.1, "model_ms": 0.1, "tick_ms": 0.2, "y": [0.0], "ydot": [0.0],
            "com": [0.0] * 3, "com_ref": [0.0] * 3, "forces": [0.0]}  # fmt: skip
    other_path = dict(diag, iterations=11, delta_norm=0.1 + 1e-12)
    tolerant, exact = DeviationLedger(), DeviationLedger(exact=True)
    assert tolerant.compare(AgentDiagnostics.TYPE, diag, other_path, 5, "diag/agent/1#4") is None
    assert tolerant.rows[(AgentDiagnostics.TYPE, "iterations")].verdict == "report only"
    assert exact.compare(AgentDiagnostics.TYPE, diag, other_path, 5, "diag/agent/1#4").startswith(
        "diag/agent/1#4.delta_norm")  # fmt: skip
    assert exact.rows[(AgentDiagnostics.TYPE, "iterations")].exceeded == 1


def test_the_committed_fixture_replays_every_component() -> None:
    """Recorded on another CPU (AVX-512 PIQP build): equal within the bounds here, whatever this CPU is."""
    for component in COMPONENTS:
        r = replay(FIXTURE, component)
        assert r.ok, r.mismatch
        assert r.outputs_compared > 0 and r.inputs > 0
        assert r.verdict in ("identical", "equal within the solver's accuracy")
        rows = {row.field: row for row in r.ledger.table() if row.type == PlanMessage.TYPE}
        if component == "supervisor":  # the left-out part is what differed between machines (16 µm)
            assert rows["cops" + LEFT_OUT].max_abs < 1e-3 and rows["states"].max_abs < 1e-8


@pytest.mark.slow
@pytest.mark.parametrize("build", piqp_builds.available_builds())
def test_the_fixture_replays_under_every_piqp_build_this_cpu_runs(build: str) -> None:
    """Each PIQP build rounds differently: the log recorded with one replays with the others."""
    out = subprocess.run([sys.executable, str(HERE / "piqp_builds.py"), build, str(FIXTURE), *COMPONENTS],
                         capture_output=True, text=True, timeout=600, check=True)  # fmt: skip
    verdicts = json.loads(out.stdout.strip().splitlines()[-1])
    for component in COMPONENTS:
        assert verdicts[component]["ok"], (build, component, verdicts[component])
        assert verdicts[component]["compared"] > 0


def test_a_changed_planner_weight_is_a_change_in_behaviour_named_by_its_field(monkeypatch) -> None:
    with_mpc(monkeypatch, terminal_weight=900.0)
    r = replay(FIXTURE, "supervisor")
    assert not r.ok and r.verdict.startswith("behaviour changed at tick 0: plan/supervisor#0.")
    states = r.ledger.rows[(PlanMessage.TYPE, "states")]
    assert states.exceeded == 4 and states.max_abs > 10 * PLANNED_STATE.abs_tol  # every plan, far beyond


def test_a_longer_planning_horizon_is_a_change_in_behaviour(monkeypatch) -> None:
    with_mpc(monkeypatch, horizon_domains=3)
    r = replay(FIXTURE, "supervisor")
    assert r.mismatch == "tick 0: plan/supervisor#0.cops: shape (8, 4) recorded, (12, 4) replayed"


@pytest.mark.slow
def test_a_log_recorded_here_replays_exactly(tmp_path: Path) -> None:
    """Same machine, same builds: every value equal, solver iteration counts included."""
    _, out = launch(HERE / "fixtures/short-n2.yaml", LaunchOptions(transport="memory", out=tmp_path / "run",
                    plots=False, seed=3, net=HERE.parent / "deploy/net/lossy.yaml"))  # fmt: skip
    for component in COMPONENTS:
        r = replay(out / "log.mcap", component, exact=True)
        assert r.ok and r.verdict == "identical", (component, r.mismatch)


def test_replay_command_prints_the_verdict_and_the_largest_deviations(monkeypatch, capsys) -> None:
    assert main(["replay", str(FIXTURE), "--component", "supervisor"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("supervisor: ")
    assert lines[0].endswith(("identical", "equal within the solver's accuracy"))
    assert lines[-1].endswith("fields identical")
    with_mpc(monkeypatch, terminal_weight=900.0)
    assert main(["replay", str(FIXTURE), "--component", "supervisor"]) == 1
    text = capsys.readouterr().out
    assert ": behaviour changed at tick 0: plan/supervisor#0." in text
    assert "coloco/Plan.states: largest deviation" in text and "CHANGED from tick 0" in text


@pytest.mark.parametrize(("deployment", "changed", "field"), [
    ("distributed", {"agreement_weight": 11.0}, ("coloco/NeighbourPlan", "states")),  # default 10 in reduced order
    ("admm", {"admm_rho_position": 90.0}, ("coloco/ADMMTargets", "positions")),
])  # fmt: skip
def test_a_distributed_deployments_log_replays_per_component_and_a_changed_weight_is_caught(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, deployment: str, changed: dict, field: tuple) -> None:
    """Every agent of a triangle over delayed, lossy neighbour links replays within its message types' bounds
    (nplan, atarget, aiterate, admm); a planner weight changed by 10 % is a change in behaviour."""
    from test_distributed_bus import lossy_neighbours, short

    from coloco.deploy.assemble import role_names

    path = short(tmp_path, "triangle-n3", deployment, domains=4)  # 3: start, trot, stop — too little walk
    summary, out = launch(path, LaunchOptions(transport="memory", out=tmp_path / "run", plots=False, seed=3,
                                              net=lossy_neighbours(tmp_path)))  # fmt: skip
    assert summary["ok"], summary.get("failure")
    for component in role_names(load_scenario(path)):
        r = replay(out / "log.mcap", component)
        assert r.ok and r.outputs_compared > 0, (component, r.mismatch)
    with_mpc(monkeypatch, **changed)
    r = replay(out / "log.mcap", "agent/1")
    assert not r.ok and r.ledger.rows[field].exceeded > 0, r.verdict
    assert r.ledger.rows[field].max_abs > 10 * REGISTRY[field[0]].REPLAY_TOLERANCE[field[1]].abs_tol
