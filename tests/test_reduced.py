# SPDX-License-Identifier: Apache-2.0
"""The reduced-order closed loop: the paper's Fig. 5 scenarios and the coupling-loading ones."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from coloco.deploy import assemble
from coloco.deploy.config.scenario import MPCSpec, Scenario, load_scenario
from coloco.deploy.records.trajectory import summarize
from coloco.deploy.run.reduced import run_reduced

SCENARIOS = Path(__file__).resolve().parents[1] / "deploy" / "scenarios"
REDUCED = ["paper-n2", "paper-n3", "coupled-phase-n2", "coupled-steps-n3", "coupled-n4",
           "triangle-n3", "star-n5", "ring-n6"]  # fmt: skip


def run(scenario: Scenario) -> dict:
    return summarize(scenario, run_reduced(scenario))


@pytest.mark.slow
@pytest.mark.parametrize("name", REDUCED)
def test_shipped_scenario_converges_within_1_cm(name: str) -> None:
    s = run(load_scenario(SCENARIOS / f"{name}.yaml"))
    assert s["converged"], s
    assert max(s["final_error_m"]) < 0.01
    assert s["max_constraint_drift"] < 1e-9
    assert s["max_cop_violation_m"] < 1e-9
    assert s["qp_failures"] == 0
    assert s["events"] == load_scenario(SCENARIOS / f"{name}.yaml").domains


def test_a_team_that_turns_mid_walk_arrives_in_the_corner_targets() -> None:
    scenario = load_scenario(SCENARIOS / "corner-n3.yaml")
    s = run(scenario)
    assert s["converged"], s
    targets = [[0.035 * 9, 0.28], [0.315, 1.28], [0.315, 2.28]]
    np.testing.assert_allclose(assemble.team(scenario).targets(), targets, atol=1e-12)
    assert max(s["final_error_m"]) < 0.01
    assert s["qp_failures"] == 0


@pytest.mark.slow
def test_coupling_scenarios_load_the_bars_and_paper_scenarios_barely_do() -> None:
    paper = run(load_scenario(SCENARIOS / "paper-n2.yaml"))
    phased = run(load_scenario(SCENARIOS / "coupled-phase-n2.yaml"))
    assert phased["max_abs_multiplier"] > 100 * max(paper["max_abs_multiplier"], 1e-3)


@pytest.mark.slow
def test_homogeneous_deployment_gives_the_leaders_trajectory() -> None:
    leader = load_scenario(SCENARIOS / "coupled-phase-n2.yaml")
    homogeneous = dataclasses.replace(leader, deployment="homogeneous")
    a, b = run_reduced(leader), run_reduced(homogeneous)
    np.testing.assert_allclose(np.array(a.states), np.array(b.states), atol=1e-12)
    assert len(b.events) == 2 * len(a.events)  # every agent solved every event


@pytest.mark.slow
@pytest.mark.parametrize("name", ["coupled-phase-n2", "coupled-steps-n3", "coupled-n4"])
def test_individual_baseline_fails_where_the_coupling_is_loaded(name: str) -> None:
    base = load_scenario(SCENARIOS / f"{name}.yaml")
    s = run(dataclasses.replace(base, controller="individual"))
    assert not s["converged"]
    assert max(s["final_error_m"]) > 0.1


@pytest.mark.slow
def test_euler_prediction_diverges_against_the_continuous_plant() -> None:
    base = load_scenario(SCENARIOS / "paper-n2.yaml")
    s = run(dataclasses.replace(base, mpc=MPCSpec(discretization="euler")))
    assert not s["converged"]
    assert s["qp_failures"] > 0 or max(s["final_error_m"]) > 0.05


@pytest.mark.slow
def test_one_domain_horizon_diverges_with_elongated_feet_and_says_so() -> None:
    """FIELD-NOTES: N_h = n_g (the paper's setting) cannot hold the COM across the diagonal."""
    base = load_scenario(SCENARIOS / "paper-n2.yaml")
    s = run(dataclasses.replace(base, mpc=MPCSpec(horizon_domains=1)))
    assert not s["converged"]
    two = run(base)
    assert two["converged"]
