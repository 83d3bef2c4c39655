# SPDX-License-Identifier: Apache-2.0
"""The banded supervisory MPC (``mpc.formulation: banded``) against independent derivations: the nonlinear
network integrated finely, finite differences of the vector field, the dense formulation's plans."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from coloco.deploy import assemble
from coloco.deploy.config.scenario import load_scenario, parse_scenario
from coloco.deploy.records.trajectory import summarize
from coloco.deploy.run.reduced import run_reduced
from coloco.errors import ConfigError
from coloco.models.gait import AgentGait, GaitSchedule, TeamGait
from coloco.models.lip import InterconnectedLIP
from coloco.supervisor.banded_mpc import BandedSupervisoryMPC, predict_sample, stage_rows
from coloco.supervisor.mpc import SupervisoryMPC
from coloco.supervisor.planner_settings import MPCSettings

SCENARIOS = Path(__file__).resolve().parents[1] / "deploy" / "scenarios"
GRAPHS = {
    "path": None,
    "star": [(0, 1), (0, 2), (0, 3), (0, 4)],
    "ring": [(0, 1), (1, 2), (2, 3), (3, 4), (4, 0)],
}


def turning_state(net: InterconnectedLIP, rng) -> tuple[np.ndarray, np.ndarray]:
    """A state whose bars rotate and stretch-free (velocities projected onto the constraint tangent), and
    COPs near the COMs: the interaction forces change within a sample."""
    n = net.n_agents
    ang = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = np.c_[np.cos(ang), np.sin(ang)] * (0.6 + 0.1 * np.arange(n))[:, None] + rng.normal(scale=0.05, size=(n, 2))
    rd = rng.normal(scale=0.4, size=(n, 2))
    x = net.project_velocities(net.pack(r, rd))
    u = (r + rng.normal(scale=0.05, size=(n, 2))).ravel()
    return x, u


@pytest.mark.parametrize("graph", ["path", "star", "ring"])
def test_one_sample_prediction_converges_at_third_order(graph) -> None:
    """Local error of the banded model against the nonlinear network (RK4 at Ts/400): the linearisation (exact
    at the start) and the midpoint force both leave O(Ts³) per sample, so halving Ts divides it by ≈ 8."""
    rng = np.random.default_rng(3)
    net = InterconnectedLIP(5, graph=GRAPHS[graph], link_lengths=None)
    x, u = turning_state(net, rng)
    errors = []
    for Ts in (0.08, 0.04, 0.02):
        truth = net.step(x, u, Ts, "rk4", substeps=400)
        x1, lam = predict_sample(net, Ts, x, u)
        errors.append(np.abs(x1 - truth).max())
        # the midpoint multipliers are those of the true motion half a sample in, to first order in Ts
        half = net.step(x, u, Ts / 2, "rk4", substeps=200)
        lam_true = net.multipliers(*net.unpack(half), u.reshape(-1, 2))
        assert np.abs(lam - lam_true).max() <= 0.05 * np.abs(lam_true).max() + 1e-9
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(5.0 < q < 12.0 for q in ratios), (errors, ratios)
    # and it is as accurate as the default's exact ZOH of the continuous linearisation (same O(Ts³) term)
    A, B, d = net.linearize(x, u, 0.08, "zoh")
    zoh = np.abs(A @ x + B @ u + d - net.step(x, u, 0.08, "rk4", substeps=400)).max()
    assert errors[0] < 2.0 * zoh


def test_constraint_linearisation_matches_finite_differences_of_the_network() -> None:
    """Eliminating λ from the linearised constraint rows gives the vector field's Jacobian (central
    differences of the nonlinear accelerations, with the link hold on)."""
    rng = np.random.default_rng(5)
    net = InterconnectedLIP(4, graph=[(0, 1), (1, 2), (2, 3), (3, 0)], link_lengths=[1.0, 1.1, 0.9, 1.2],
                            link_hold=2.0)  # fmt: skip
    x, u = turning_state(net, rng)
    lin = net.linearize_constraints(x, u)
    n2 = net.n_input
    dlam = np.linalg.solve(lin.Lam, lin.C)  # ∂λ/∂(r, ṙ, u)
    jac = lin.J.T @ dlam / net.mass
    jac[:, :n2] += lin.laplacian / net.mass + net.omega2 * np.eye(n2)
    jac[:, 2 * n2 :] -= net.omega2 * np.eye(n2)
    z = np.concatenate([x, u])
    h = 1e-6
    fd = np.empty((n2, 3 * n2))
    for i in range(3 * n2):
        zp, zm = z.copy(), z.copy()
        zp[i] += h
        zm[i] -= h
        fp = net.f(zp[: 2 * n2], zp[2 * n2 :])[n2:]
        fm = net.f(zm[: 2 * n2], zm[2 * n2 :])[n2:]
        fd[:, i] = (fp - fm) / (2 * h)
    assert np.allclose(jac, fd, rtol=1e-6, atol=1e-5 * np.abs(fd).max())
    lam_true = net.multipliers(*net.unpack(x), u.reshape(-1, 2))
    assert np.allclose(lin.lam, lam_true, rtol=1e-12)


def make_team(n: int, phases, domains: int = 10) -> TeamGait:
    return TeamGait(tuple(AgentGait((0.0, float(i)), (0.05, 0.0), GaitSchedule(domains, phase=p))
                          for i, p in enumerate(phases)))  # fmt: skip


@pytest.mark.parametrize("graph", ["path", "star", "ring"])
def test_stage_rows_vanish_outside_the_fixed_pattern(graph) -> None:
    """The pattern is derived from the graph alone; every value an event writes must lie inside it (else the
    fixed pattern would drop it), and on the path the rows touch neighbours only (a band, not dense)."""
    rng = np.random.default_rng(7)
    edges = GRAPHS[graph]
    net = InterconnectedLIP(5, graph=edges, link_lengths=np.ones(len(edges or [0] * 4)), link_hold=1.5)
    mpc = BandedSupervisoryMPC(net, make_team(5, [0, 1, 0, 1, 0]))
    mask_next, mask_prev, mask_w = mpc._stage_masks()
    x, u = turning_state(net, rng)
    nxt, prev, u_rows, _ = stage_rows(net, mpc.sample_time, net.linearize_constraints(x, u), x, u)
    for block, mask in ((nxt, mask_next), (prev, mask_prev)):
        assert not np.any(block[~mask]), "a value outside the fixed pattern"
    u_touch = np.kron(np.abs(u_rows).reshape(len(u_rows), 5, 2).sum(axis=2) > 0, np.ones((1, 2), bool))
    assert not np.any(u_touch & ~mask_w)
    if graph == "path":
        n4 = 4 * 5
        dyn_x_next = mask_next[:n4, net.n_edges :]
        assert dyn_x_next.sum() < 0.4 * dyn_x_next.size  # dense formulation: every entry


@pytest.mark.parametrize("phases", [[0, 1, 0], [0, 1, 1, 0]])
def test_banded_plans_are_close_to_the_dense_plans(phases) -> None:
    """Same event, same linearisation point: the plans differ only by the discretisation of the interaction
    force (midpoint vs exact), O(Ts²) over the horizon: well under a millimetre in the predicted COMs."""
    rng = np.random.default_rng(11)
    n = len(phases)
    team = make_team(n, phases)
    net = InterconnectedLIP(n)
    dense, banded = SupervisoryMPC(net, team), BandedSupervisoryMPC(net, team)
    for sample in (0, 4, 9, 14):
        t = sample * team.schedule.sample_time
        ref = [a.com_reference(t) for a in team.agents]
        r = np.array([p for p, _ in ref]) + rng.normal(scale=0.01, size=(n, 2))
        v = np.array([q for _, q in ref]) + rng.normal(scale=0.05, size=(n, 2))
        x = net.project_velocities(net.pack(r, v))
        u_prev = r.ravel()
        pd, pb = dense.solve(sample, x, u_prev), banded.solve(sample, x, u_prev)
        assert pb.states.shape == pd.states.shape and pb.cops.shape == pd.cops.shape
        assert np.abs(pb.states[:, : 2 * n] - pd.states[:, : 2 * n]).max() < 1e-3
        assert np.abs(pb.states - pd.states).max() < 5e-3
        # the plan obeys its own model: each predicted step is the banded one-sample map of the plan's COPs,
        # up to the linearisation point (the event's state), so the first step exactly
        x1, _ = predict_sample(net, team.schedule.sample_time, x, pb.cops[0])
        lin_at_event = stage_rows(net, team.schedule.sample_time, net.linearize_constraints(x, u_prev), x, u_prev)
        nxt, prev, u_rows, const = lin_at_event
        sol = np.linalg.solve(nxt, const - prev @ x - u_rows @ pb.cops[0])
        assert np.allclose(pb.states[1], sol[net.n_edges :], atol=1e-7)
        assert np.abs(x1 - pb.states[1]).max() < 1e-3


def scenario(**mpc) -> dict:
    return {"name": "t", "agents": [{"start": [0.0, 0.0]}, {"start": [0.0, 1.0]}], "step": [0.05, 0.0], "domains": 6,
            "mpc": mpc}


def test_scenario_key_selects_the_planner_and_is_refused_where_unused() -> None:
    assert type(assemble.planner(parse_scenario(scenario()))) is SupervisoryMPC
    planner = assemble.planner(parse_scenario(scenario(formulation="banded")))
    assert isinstance(planner, BandedSupervisoryMPC) and planner.settings.formulation == "banded"
    for extra in ({"deployment": "distributed"}, {"controller": "individual"}):
        with pytest.raises(ConfigError, match="formulation"):
            parse_scenario({**scenario(formulation="banded"), **extra})
    with pytest.raises(ValueError, match="formulation"):
        MPCSettings(formulation="sparse")  # type: ignore[arg-type]


def test_an_out_of_phase_walk_converges_as_with_the_dense_formulation() -> None:
    """coupled-n4 (pairs out of phase, so the bars turn) walked against the RK4 1 ms world with either form:
    both converge, to final errors within 0.1 mm of each other, along world trajectories within 1 mm."""
    base = load_scenario(SCENARIOS / "coupled-n4.yaml")
    runs = {}
    for form in ("dense", "banded"):
        s = dataclasses.replace(base, mpc=dataclasses.replace(base.mpc, formulation=form))
        record = run_reduced(s)
        runs[form] = (summarize(s, record), record.arrays()[0])
    (sd, Xd), (sb, Xb) = runs["dense"], runs["banded"]
    assert sd["converged"] and sb["converged"] and sb["qp_failures"] == 0
    assert np.abs(np.subtract(sd["final_error_m"], sb["final_error_m"])).max() < 1e-4
    assert np.abs(Xd - Xb).max() < 1e-3
