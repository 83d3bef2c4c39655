# SPDX-License-Identifier: Apache-2.0
"""The supervisory MPC against an independent formulation of the paper's QP (12)."""

from __future__ import annotations

import math

import numpy as np
import piqp
import pytest

from coloco.models.gait import AgentGait, GaitSchedule, TeamGait
from coloco.models.lip import IndependentLIP, InterconnectedLIP
from coloco.models.support import distance_outside
from coloco.supervisor.individual import IndividualMPC
from coloco.supervisor.mpc import PlanningError, SupervisoryMPC
from coloco.supervisor.planner_settings import MPCSettings


def make_team(starts, step=(0.05, 0.0), domains=12, phases=None) -> TeamGait:
    phases = phases or [0] * len(starts)
    walks = (AgentGait(s, step, GaitSchedule(domains, phase=p)) for s, p in zip(starts, phases, strict=True))
    return TeamGait(tuple(walks))


def perturbed_state(lip, team: TeamGait, sample: int, rng) -> np.ndarray:
    """A state near the reference of ``sample``: COMs within ~1 cm, velocities within ~5 cm/s."""
    t = sample * team.schedule.sample_time
    ref = [a.com_reference(t) for a in team.agents]
    r = np.array([p for p, _ in ref]) + rng.normal(scale=0.01, size=(team.n_agents, 2))
    v = np.array([v for _, v in ref]) + rng.normal(scale=0.05, size=(team.n_agents, 2))
    return lip.pack(r, v)


def reference_plan(mpc: SupervisoryMPC, sample: int, x0: np.ndarray, u_prev: np.ndarray) -> np.ndarray:
    """The paper's form of QP (12), built densely and independently: variables (u, α, x) per stage,
    u = Σ α v, Σ α = 1, α ≥ 0 on stance feet and 0 on swing feet. Returns predicted states."""
    team, s, lip = mpc.team, mpc.settings, mpc.model
    n, Nh, Ts = team.n_agents, mpc.horizon, mpc.sample_time
    nx, nu, na = 4 * n, 2 * n, 4 * n
    ns = nu + na + nx
    A, B, d = lip.linearize(x0, u_prev, Ts, s.discretization, s.substeps)
    nz = Nh * ns
    P, c = np.zeros((nz, nz)), np.zeros(nz)
    Aeq, beq, G, hl, hu = [], [], [], [], []
    xl, xu = np.full(nz, -np.inf), np.full(nz, np.inf)
    bound = s.friction * lip.height / math.sqrt(2)
    for j in range(Nh):
        iu, ia, ix = j * ns, j * ns + nu, j * ns + nu + na
        k = sample + j
        dom = team.schedule.domain(k)
        t = (k + 1) * Ts
        xdes = np.concatenate([np.concatenate([a.com_reference(t)[0] for a in team.agents]),
                               np.concatenate([a.com_reference(t)[1] for a in team.agents])])  # fmt: skip
        w = s.terminal_weight if j == Nh - 1 else s.state_weight
        P[ix : ix + nx, ix : ix + nx] = 2 * w * np.eye(nx)
        c[ix : ix + nx] = -2 * w * xdes
        P[iu : iu + nu, iu : iu + nu] = 2 * s.input_weight * np.eye(nu)
        row = np.zeros((nx, nz))
        row[:, ix : ix + nx] = np.eye(nx)
        row[:, iu : iu + nu] = -B
        if j > 0:
            row[:, ix - ns : ix - ns + nx] = -A
        Aeq.append(row)
        beq.append(d + (A @ x0 if j == 0 else 0))
        for i, agent in enumerate(team.agents):
            V, active = agent.support(dom)
            for dim in range(2):
                r = np.zeros(nz)
                r[iu + 2 * i + dim] = 1
                r[ia + 4 * i : ia + 4 * i + 4] = -V[:, dim]
                Aeq.append(r[None])
                beq.append(np.zeros(1))
                g = np.zeros(nz)
                g[iu + 2 * i + dim] = -1
                if j > 0:
                    g[ix - ns + 2 * i + dim] = 1
                    lo, hi = -bound, bound
                else:
                    lo, hi = -bound - x0[2 * i + dim], bound - x0[2 * i + dim]
                G.append(g)
                hl.append(lo)
                hu.append(hi)
            r = np.zeros(nz)
            r[ia + 4 * i : ia + 4 * i + 4] = 1
            Aeq.append(r[None])
            beq.append(np.ones(1))
            xl[ia + 4 * i : ia + 4 * i + 4] = 0
            xu[ia + 4 * i : ia + 4 * i + 4] = active.astype(float)
    solver = piqp.DenseSolver()
    solver.settings.eps_abs = 1e-10
    solver.settings.eps_rel = 1e-11
    solver.setup(P, c, np.vstack(Aeq), np.concatenate(beq), np.array(G), np.array(hl), np.array(hu), xl, xu)
    assert solver.solve() == piqp.PIQP_SOLVED
    z = solver.result.x
    return np.array([z[j * ns + nu + na : j * ns + nu + na + nx] for j in range(Nh)])


@pytest.mark.parametrize(("starts", "phases", "sample"), [
    ([(0.0, 0.0), (0.0, 1.0)], [0, 1], 4),
    ([(0.2, 1.0), (0.0, 0.0), (-0.5, -1.0)], [0, 0, 1], 8),
    ([(0.0, 0.0), (0.3, 1.0), (0.0, 2.0), (0.3, 3.0)], [0, 1, 0, 1], 36),
])  # fmt: skip
def test_plan_equals_the_papers_convex_weight_formulation(starts, phases, sample) -> None:
    rng = np.random.default_rng(len(starts))
    team = make_team(starts, phases=phases)
    lip = InterconnectedLIP(len(starts))
    mpc = SupervisoryMPC(lip, team)
    x0 = perturbed_state(lip, team, sample, rng)
    u_prev = x0[: 2 * len(starts)]
    plan = mpc.solve(sample, x0, u_prev)
    ref = reference_plan(mpc, sample, x0, u_prev)
    np.testing.assert_allclose(plan.states[1:], ref, atol=1e-5)  # 10 µm, 10 µm/s: solver tolerance


def test_plan_satisfies_dynamics_support_and_friction() -> None:
    rng = np.random.default_rng(1)
    starts = [(0.2, 1.0), (0.0, 0.0), (-0.5, -1.0)]
    team = make_team(starts, phases=[0, 1, 0])
    lip = InterconnectedLIP(3)
    settings = MPCSettings(friction=0.2)
    mpc = SupervisoryMPC(lip, team, settings)
    x0 = perturbed_state(lip, team, 4, rng)
    u_prev = x0[:6]
    plan = mpc.solve(4, x0, u_prev)
    A, B, d = lip.linearize(x0, u_prev, mpc.sample_time, "zoh")
    for j in range(plan.horizon):
        np.testing.assert_allclose(plan.states[j + 1], A @ plan.states[j] + B @ plan.cops[j] + d, atol=1e-6)
        dom = team.schedule.domain(4 + j)
        r, u = plan.states[j, :6].reshape(3, 2), plan.cops[j].reshape(3, 2)
        for i, agent in enumerate(team.agents):
            V, active = agent.support(dom)
            assert distance_outside(u[i], V[active]) < 1e-6
        assert np.abs(r - u).max() <= 0.2 * 0.5 / math.sqrt(2) + 1e-6
    assert mpc.n_variables == 6 * 3 * mpc.horizon


def test_in_place_update_equals_a_fresh_solver() -> None:
    rng = np.random.default_rng(2)
    starts = [(0.0, 0.0), (0.0, 1.0)]
    team = make_team(starts)
    lip = InterconnectedLIP(2)
    reused = SupervisoryMPC(lip, team)
    for sample in (0, 4, 8, 40):  # start → trot → stop: the support kinds change
        x0 = perturbed_state(lip, team, sample, rng)
        a = reused.solve(sample, x0, x0[:4])
        b = SupervisoryMPC(lip, team).solve(sample, x0, x0[:4])
        np.testing.assert_allclose(a.states, b.states, atol=1e-9)


def test_infeasible_qp_raises_planning_error() -> None:
    starts = [(0.0, 0.0), (0.0, 1.0)]
    team = make_team(starts)
    lip = InterconnectedLIP(2)
    mpc = SupervisoryMPC(lip, team, MPCSettings(friction=0.01))
    x0 = lip.pack(np.array([[0.6, 0.0], [0.6, 1.0]]), np.zeros((2, 2)))  # COMs far outside the feet
    with pytest.raises(PlanningError, match="INFEASIBLE") as info:
        mpc.solve(0, x0, x0[:4])
    assert info.value.sample == 0


def test_individual_baseline_is_the_uncoupled_problem() -> None:
    rng = np.random.default_rng(3)
    starts = [(0.2, 1.0), (0.0, 0.0), (-0.5, -1.0)]
    team = make_team(starts, phases=[0, 1, 0])
    x0 = perturbed_state(InterconnectedLIP(3), team, 8, rng)
    individual = IndividualMPC(team).solve(8, x0, x0[:6])
    joint = SupervisoryMPC(IndependentLIP(3), team).solve(8, x0, x0[:6])
    np.testing.assert_allclose(individual.states, joint.states, atol=1e-6)
    coupled = SupervisoryMPC(InterconnectedLIP(3), team).solve(8, x0, x0[:6])
    assert np.abs(coupled.states - joint.states).max() > 1e-4  # the coupling changes the plan
