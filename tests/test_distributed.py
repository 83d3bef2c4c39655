# SPDX-License-Identifier: Apache-2.0
"""The distributed planners: the local QP, the one-step-delay protocol, node–edge ADMM, closed loops."""

from __future__ import annotations

import msgpack
import numpy as np
import pytest
from team_shapes import GRAPHS, SHIPPED, graph_shape, shape

from coloco.models.gait import AgentGait, GaitSchedule, TeamGait
from coloco.models.lip import IndependentLIP, InterconnectedLIP
from coloco.simhost.lip_world import LIPWorld
from coloco.supervisor.admm import ADMMTeam, EdgeConsensus, NodeIterate
from coloco.supervisor.direct_loop import run_closed_loop
from coloco.supervisor.distributed import DelayedTeam, PlanMessage, bar_messages, shifted, team_bars
from coloco.supervisor.local_qp import LocalLIPQP, LocalPlan
from coloco.supervisor.mpc import SupervisoryMPC
from coloco.supervisor.planner_settings import ADMMSettings

G, ELL, M = 9.81, 0.5, 35.0


def walk(start=(0.0, 0.0), phase=1, domains=12) -> AgentGait:
    return AgentGait(start, (0.05, 0.0), GaitSchedule(domains, phase=phase))


def reference_state(team: TeamGait, model: InterconnectedLIP, k: int) -> np.ndarray:
    ref = [a.com_reference(k * team.schedule.sample_time) for a in team.agents]
    return model.project_velocities(model.pack(np.array([p for p, _ in ref]), np.array([v for _, v in ref])))


def test_local_qp_without_forces_is_the_single_agent_mpc() -> None:
    """Independent path: SupervisoryMPC over IndependentLIP(1) (its zoh model is the LIP's exact flow)."""
    gait = walk()
    ref, local = SupervisoryMPC(IndependentLIP(1), TeamGait((gait,))), LocalLIPQP(gait)
    rng = np.random.default_rng(0)
    for k in (0, 4, 8, 20, 28):
        x = np.array([0.0125 * k, 0.0, 0.1, 0.0]) + rng.normal(scale=0.01, size=4)
        a, b = ref.solve(k, x, x[:2]), local.solve(k, x)
        np.testing.assert_allclose(b.states, a.states, atol=1e-8)


def test_local_qp_prediction_is_the_lip_flow_with_the_known_and_variable_forces() -> None:
    """The plan's states are the RK4 flow (1 ms) of r̈ = (g/ℓ)(r − u) + â + N τ with its own COPs and forces."""
    gait = walk()
    qp = LocalLIPQP(gait, n_force=2)
    rng = np.random.default_rng(1)
    Nh = qp.horizon
    known = rng.normal(scale=0.3, size=(Nh, 2))
    dirs = rng.normal(size=(Nh, 2, 2))
    x0 = np.array([0.05, 0.01, 0.1, 0.0])
    plan = qp.solve(8, x0, known_acc=known, force_dirs=dirs, force_weight=1.0,
                    force_lin=rng.normal(scale=0.2, size=(Nh, 2)))  # fmt: skip
    assert np.abs(plan.forces).max() > 1e-3  # the force variables are used
    x = x0.copy()
    w2 = G / ELL
    for j in range(Nh):
        acc = known[j] + dirs[j] @ plan.forces[j]

        def f(z: np.ndarray, j: int = j, acc: np.ndarray = acc) -> np.ndarray:
            return np.concatenate([z[2:], w2 * (z[:2] - plan.cops[j]) + acc])

        for _ in range(80):
            k1 = f(x)
            k2 = f(x + 0.5e-3 * k1)
            k3 = f(x + 0.5e-3 * k2)
            x = x + 1e-3 / 6 * (k1 + 2 * k2 + 2 * k3 + f(x + 1e-3 * k3))
        np.testing.assert_allclose(plan.states[j + 1], x, atol=1e-9)


def test_an_updated_local_qp_plans_what_a_fresh_one_plans() -> None:
    """The local QP is set up once, refilled in place and keeps its setup's scaling on updates: along a walk of
    events with changing forces, costs and support shapes its plans equal a freshly set-up QP's to PIQP's
    tolerance (eps_abs 1e-8)."""
    gait = walk(domains=8)
    kept = LocalLIPQP(gait, n_force=2)
    rng = np.random.default_rng(3)
    Nh = kept.horizon
    for k in range(0, 20):
        x0 = np.array([0.0125 * k, 0.0, 0.1, 0.0]) + rng.normal(scale=0.005, size=4)
        n_hat = rng.normal(size=(Nh, 2))
        n_hat /= np.linalg.norm(n_hat, axis=1, keepdims=True)
        inputs = {"known_acc": rng.normal(scale=0.3, size=(Nh, 2)), "force_dirs": rng.normal(size=(Nh, 2, 2)),
                  "pos_hess": 200.0 * np.stack([n_hat[:, 0] ** 2, n_hat[:, 0] * n_hat[:, 1], n_hat[:, 1] ** 2], 1),
                  "pos_lin": rng.normal(scale=5.0, size=(Nh, 2)), "force_weight": float(rng.choice([1.0, 2.0])),
                  "force_lin": rng.normal(scale=0.2, size=(Nh, 2))}  # fmt: skip
        a, b = kept.solve(k, x0, **inputs), LocalLIPQP(gait, n_force=2).solve(k, x0, **inputs)
        np.testing.assert_allclose(a.states, b.states, atol=1e-7)
        np.testing.assert_allclose(a.forces, b.forces, atol=1e-6)


def test_shifted_writes_into_given_buffers_what_it_returns() -> None:
    rng = np.random.default_rng(4)
    states, cops = rng.normal(size=(9, 4)), rng.normal(size=(8, 2))
    for d in range(0, 12):
        st, u = shifted(states, cops, 3, 3 + d, 0.08, 8)
        out = (np.full((9, 4), np.nan), np.full((8, 2), np.nan))
        shifted(states, cops, 3, 3 + d, 0.08, 8, out=out)
        np.testing.assert_array_equal(out[0], st)
        np.testing.assert_array_equal(out[1], u)
        assert np.array_equal(st[: max(9 - d, 0)], states[d:])  # the rows the prediction covers, as they were


@pytest.mark.parametrize("name", ["paper-n3", "star-n5"])
def test_an_agent_shifting_all_predictions_at_once_plans_what_it_plans_shifting_each(name: str) -> None:
    """DelayedAgentPlanner's one-go shift of its own and its neighbours' predictions (the common case) against
    the per-prediction :func:`shifted` it replaces: the same local QP inputs (known forces, agreement terms) and
    belief messages to the last bit, also with a neighbour's message one event late (which takes the
    per-prediction path for that agent)."""
    s = shape(name)
    team = DelayedTeam(s.model(), s.team(), delays={(1, 0): 1} if name == "star-n5" else 0)
    run_closed_loop(team, LIPWorld(s.model(), s.x0()), s.team(), n_domains=3)
    k = 3 * s.team().schedule.samples_per_domain
    x = s.x0()
    n = s.n
    own = np.concatenate([x[: 2 * n].reshape(n, 2), x[2 * n :].reshape(n, 2)], axis=1)
    together = 0
    for agent in team.agents:
        for at, m in team._mail[agent.agent]:  # what the team would deliver before its next event
            if at <= team._event:
                agent.receive(m)
        fresh = DelayedTeam(s.model(), s.team()).agents[agent.agent]  # the same inputs, the other path
        fresh.heard, fresh.last_plan = dict(agent.heard), agent.last_plan
        fresh._shift_together = lambda sample: False  # type: ignore[method-assign]
        together += agent._shift_together(k)
        qp_inputs = []
        for planner in (agent, fresh):  # record what each hands its local QP (whose solver states differ)
            solve = planner.qp.solve
            planner.qp.solve = lambda *a, solve=solve, rec=qp_inputs, **kw: rec.append(kw) or solve(*a, **kw)  # type: ignore
        _, msg_a = agent.plan(k, own[agent.agent])
        _, msg_b = fresh.plan(k, own[agent.agent])
        for key in ("known_acc", "pos_hess", "pos_lin"):
            assert np.array_equal(qp_inputs[0][key], qp_inputs[1][key]), key
        for edge, rows in msg_a.bar_beliefs.items():
            assert np.array_equal(rows, msg_b.bar_beliefs[edge])
    assert 0 < together < n if name == "star-n5" else together == n  # (the late message: one agent shifts alone)


def test_shifted_prediction_extrapolates_at_constant_velocity() -> None:
    states = np.zeros((9, 4))
    states[:, 0] = np.arange(9) * 0.01
    states[:, 2] = 0.125
    cops = states[:-1, :2] + np.array([0.0, 0.02])
    st, u = shifted(states, cops, 4, 8, 0.08, 8)
    np.testing.assert_allclose(st[:5, 0], states[4:, 0])
    np.testing.assert_allclose(st[5:, 0], 0.08 + 0.125 * 0.08 * np.arange(1, 5))
    np.testing.assert_allclose(u[:, 1], 0.02)
    np.testing.assert_allclose(u[4:, 0], st[4:8, 0])


@pytest.mark.parametrize("estimate", ["jacobi", "propagation"])
def test_bar_forces_are_the_networks_when_the_predictions_are_exact(estimate: str) -> None:
    """Both estimates are exact at their fixed point: with every neighbour's prediction equal to the network's
    state and COPs, each agent's bar forces equal the network's Jᵀλ at stage 0 — Jacobi's step given every other
    bar's exact force, the propagation after two rounds of messages (the star's diameter in bars)."""
    rng = np.random.default_rng(2)
    s = graph_shape("star-n5")
    model, team = s.model(), s.team()
    x = model.project_velocities(model.pack(s.starts + rng.normal(scale=0.05, size=s.starts.shape),
                                            rng.normal(scale=0.2, size=s.starts.shape)))  # fmt: skip
    u = (s.starts + rng.normal(scale=0.05, size=s.starts.shape)).ravel()
    r, rd = model.unpack(x)
    lam = model.multipliers(r, rd, u.reshape(-1, 2))
    e = model.edges(r)
    dt = DelayedTeam(model, team, force_estimate=estimate)  # type: ignore[arg-type]
    Nh = dt.horizon
    exact = {(i, k): sg * e[k] * lam[k] for i in range(s.n) for k, _, sg in model.incident_edges(i)}
    beliefs: dict[int, dict] = {i: {} for i in range(s.n)}
    for _ in range(1 if estimate == "jacobi" else 2):
        for i, agent in enumerate(dt.agents):  # everyone "planned" the current state and COPs at sample 0
            states = np.tile(np.concatenate([r[i], rd[i]]), (Nh + 1, 1))
            agent.last_plan = LocalPlan(0, states, np.tile(u[2 * i : 2 * i + 2], (Nh, 1)), np.zeros((Nh, 0)), 0, 0.0)
            forces = {k: np.tile(exact[(i, k)], (Nh, 1)) for k, _, _ in model.incident_edges(i)}
            agent._bar_forces, agent._forces_sample = forces, 0
            agent.heard.clear()
            for bar in agent.bars:
                j = bar.neighbour
                nb_forces = {k: np.tile(exact[(j, k)], (Nh, 1)) for k, _, _ in model.incident_edges(j)}
                nb_states = np.tile(np.concatenate([r[j], rd[j]]), (Nh + 1, 1))
                agent.receive(PlanMessage(j, 0, nb_states, np.tile(u[2 * j : 2 * j + 2], (Nh, 1)), nb_forces,
                                          beliefs[j]))  # fmt: skip
        messages = [agent.plan(0, np.concatenate([r[i], rd[i]]))[1] for i, agent in enumerate(dt.agents)]
        beliefs = {i: dict(m.bar_beliefs) for i, m in enumerate(messages)}
    for i, msg in enumerate(messages):
        assert bool(msg.bar_beliefs) == (estimate == "propagation")
        for k, f in msg.bar_forces.items():
            np.testing.assert_allclose(f[0], exact[(i, k)], atol=1e-9 * (1 + np.abs(lam).max()))


def test_messages_arrive_one_event_later_plus_the_link_delay() -> None:
    s = shape("paper-n2")
    dt = DelayedTeam(s.model(), s.team(), delays={(0, 1): 2})
    x = s.x0()
    heard = []
    for event in range(4):
        dt.solve(4 * event, x)
        heard.append({i: {j: m.sample for j, m in a.heard.items()} for i, a in enumerate(dt.agents)})
        assert [(i, j) for i, j, _ in dt.sent] == [(0, 1), (1, 0)]
    # agent 0 hears agent 1's event e at event e + 1; agent 1 hears agent 0's event e at e + 3
    assert [h[0] for h in heard] == [{}, {1: 0}, {1: 4}, {1: 8}]
    assert [h[1] for h in heard] == [{}, {}, {}, {0: 0}]


def test_message_sizes_are_the_msgpack_encodings_and_grow_with_the_degree_only() -> None:
    s = graph_shape("star-n5")
    dt = DelayedTeam(s.model(), s.team())
    dt.solve(0, s.x0())
    sizes = {i: m.encoded_bytes() for i, _, m in dt.sent}
    assert sizes[0] == len(msgpack.packb(dt.sent[0][2].to_body(), use_bin_type=True))
    # the hub carries 4 bars, a spoke 1: 3 more force and belief arrays of N_h float64 pairs (9 bytes each)
    per_bar = sizes[0] - sizes[1]
    assert 3 * 2 * (8 * 2 * 9) < per_bar < 3 * 2 * (8 * 2 * 9 + 8 + 8)
    ad = ADMMTeam(s.model(), s.team(), admm=ADMMSettings(iterations=3))
    ad.solve(0, s.x0())
    assert len(ad.sent) == 2 * 4 * 3  # per bar and iteration: one target and one iterate cross the link


def test_admm_link_hook_sees_every_cross_link_message_and_losses_are_reported() -> None:
    s = shape("paper-n3")
    seen: list[tuple[int, int, str]] = []

    def lossy(sender: int, receiver: int, message: object) -> object | None:
        seen.append((sender, receiver, type(message).__name__))
        return None if sender == 2 else message  # agent 3 is never heard

    ad = ADMMTeam(s.model(), s.team(), admm=ADMMSettings(iterations=4), link=lossy)
    plan = ad.solve(0, s.x0())
    # bar (1, 2): host 1 → 2 targets, 2 → 1 iterates; bar (2, 3) likewise; 4 iterations
    assert sorted(set(seen)) == [(0, 1, "EdgeTarget"), (1, 0, "NodeIterate"), (1, 2, "EdgeTarget"),
                                 (2, 1, "NodeIterate")]  # fmt: skip
    assert len(seen) == 4 * 4
    assert ad.reports[-1].skipped_updates == 4  # bar (2, 3) never updates
    assert np.all(np.isfinite(plan.cops))


@pytest.mark.parametrize("carry", [1.0, 0.5, 0.0])
def test_a_new_event_carries_dual_carry_of_the_shifted_duals_and_a_repeated_one_none_less(carry: float) -> None:
    """``ADMMSettings.dual_carry`` scales both duals (y, η) once per new event, after the shift; the consensus
    copies are shifted as before, whatever the carry."""
    Nh = 8
    settings = ADMMSettings(dual_carry=carry)
    edge = EdgeConsensus(0, 0, 1, np.zeros(2), np.array([0.0, 1.0]), 1.0, Nh, settings)
    kept = EdgeConsensus(0, 0, 1, np.zeros(2), np.array([0.0, 1.0]), 1.0, Nh, ADMMSettings())
    rng = np.random.default_rng(3)
    iterates = {v: NodeIterate(0, v, 0, 0, np.array([0.0, float(v)]) + 0.01 * rng.standard_normal((Nh, 2)),
                               0.1 * rng.standard_normal(Nh)) for v in (0, 1)}  # fmt: skip
    for e in (edge, kept):  # one update from the same iterates: duals and copies away from zero
        e.update(iterates)
    assert np.abs(edge.y).max() > 1e-4 and np.abs(edge.eta).max() > 1e-3
    edge.start_event(0)  # the same event again: nothing scaled
    np.testing.assert_array_equal(edge.y, kept.y)
    edge.start_event(2)
    kept.start_event(2)
    np.testing.assert_array_equal(edge.z, kept.z)
    np.testing.assert_array_equal(edge.zeta, kept.zeta)
    np.testing.assert_array_equal(edge.y, carry * kept.y)
    np.testing.assert_array_equal(edge.eta, carry * kept.eta)
    with pytest.raises(ValueError, match="dual_carry"):
        ADMMSettings(dual_carry=1.01)
    with pytest.raises(ValueError, match="dual_carry"):
        ADMMSettings(dual_carry=-0.5)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["triangle-n3", "coupled-n4"])
def test_admm_with_its_duals_reset_at_every_event_still_reaches_the_targets(name: str) -> None:
    """``dual_carry`` 0 (the full-order triangle's setting) in the reduced order: the multipliers rebuilt within
    every event's K = 10 iterations, the walk still arrives within 1 cm."""
    s = shape(name)
    planner = ADMMTeam(s.model(), s.team(), admm=ADMMSettings(dual_carry=0.0))
    res = run_closed_loop(planner, LIPWorld(s.model(), s.x0()), s.team())
    assert res.outcome == "completed" and not planner.failures, (res.outcome, planner.failures[:3])
    assert res.max_error_m < 0.01, res.final_error_m


def test_admm_converges_to_the_centralised_plan_within_an_event() -> None:
    """Many iterations at one event: consensus residuals vanish and the plan approaches the centralised MPC's
    (which eliminates λ; ADMM keeps the bar force as a piecewise-constant variable)."""
    s = shape("coupled-phase-n2")
    model, team = s.model(), s.team()
    k = 8
    x = reference_state(team, model, k)
    central = SupervisoryMPC(model, team).solve(k, x, x[:4])
    errors = []
    for iterations in (10, 200):
        ad = ADMMTeam(model, team, admm=ADMMSettings(iterations=iterations))
        ad.edges[0].sample = k
        plan = ad.solve(k, x)
        errors.append(np.abs(plan.states[:, :4] - central.states[:, :4]).max())
    report = ad.reports[-1]
    assert report.primal_m[-1] < 0.05 * report.primal_m[0] and report.dual_m[-1] < 0.05 * report.dual_m[0]
    assert errors[1] < 2e-4 < errors[0]


def _messages_fixed_point(name: str, sweeps: int) -> tuple[np.ndarray, np.ndarray]:
    """Every agent's λ estimates after ``sweeps`` synchronous rounds of :func:`bar_messages` on one random state
    of shape ``name`` (each bar's two ends, (n_edges, 2)), and the exact λ of Eq. (5)."""
    s = shape(name)
    model, n = s.model(), s.n
    rng = np.random.default_rng(0)
    R = s.starts + rng.normal(scale=0.05, size=(n, 2))
    Rd, U = rng.normal(size=(n, 2)), R + rng.normal(scale=0.1, size=(n, 2))
    e, ed, du = model.edges(R), model.edges(Rd), model.edges(U)
    b = model.mass * model.omega2 * ((e * du).sum(1) - (e * e).sum(1)) - model.mass * (ed * ed).sum(1)
    bars = team_bars(model, s.starts)
    held: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
    est = np.zeros((model.n_edges, 2))
    for _ in range(sweeps):
        sent = {}
        for v in range(n):
            ev = np.array([R[v] - R[bar.neighbour] for bar in bars[v]])[:, None, :]
            ee, bv = (ev**2).sum(2), np.array([[b[bar.edge]] for bar in bars[v]])
            p_in, h_in = ee.copy(), 0.5 * bv  # a neighbour not heard from: its half of the bar
            for j, bar in enumerate(bars[v]):
                if (bar.neighbour, bar.edge) in held:
                    p_in[j], h_in[j] = held[(bar.neighbour, bar.edge)]
            lam, p_out, h_out = bar_messages(ee, bv, ev if len(bars[v]) > 1 else None, p_in, h_in)
            for j, bar in enumerate(bars[v]):
                sent[(v, bar.edge)] = (p_out[j], h_out[j])
                est[bar.edge, 0 if bar.sign > 0 else 1] = lam[j, 0]
        held = sent
    return est, model.multipliers(R, Rd, U)


@pytest.mark.parametrize(("name", "sweeps"), [("paper-n2", 1), ("coupled-n4", 3), ("star-n5", 2), ("chain-n16", 15)])
def test_bar_messages_are_exact_on_a_tree_once_they_have_crossed_it(name: str, sweeps: int) -> None:
    """Junction-tree propagation on the bars: after as many rounds as the tree's diameter in bars (minus one)
    both ends of every bar hold the λ of Λ λ = b; one round less is not exact on the chain."""
    est, lam = _messages_fixed_point(name, sweeps)
    np.testing.assert_allclose(est, np.column_stack([lam, lam]), rtol=1e-9, atol=1e-9)
    if name == "chain-n16":
        est, _ = _messages_fixed_point(name, sweeps - 1)
        assert np.abs(est - lam[:, None]).max() > 1e-3 * np.abs(lam).max()


@pytest.mark.parametrize("name", ["triangle-n3", "ring-n6"])
def test_bar_messages_converge_to_the_multipliers_on_the_cycles(name: str) -> None:
    """Loopy propagation on the triangle and the ring: the estimates reach Λ⁻¹ b (to 1e-6 relative in 25 rounds)."""
    est, lam = _messages_fixed_point(name, 25)
    np.testing.assert_allclose(est, np.column_stack([lam, lam]), rtol=1e-6, atol=1e-6 * np.abs(lam).max())


@pytest.mark.slow
def test_one_step_delay_planner_with_the_jacobi_force_estimate_ends_off_on_the_long_chain() -> None:
    """The cause of the chain-n16 failure: one Jacobi step of Λ λ = b per event (error decaying by cos(π/16) per
    event on the 15-bar path) leaves the planned bar forces wrong; with the propagated estimate: 1.3 mm."""
    s = shape("chain-n16")
    planner = DelayedTeam(s.model(), s.team(), force_estimate="jacobi", agreement_weight=100.0)
    res = run_closed_loop(planner, LIPWorld(s.model(), s.x0()), s.team())
    assert res.max_error_m > 0.02, res.final_error_m  # measured: 43.5 mm


# Shapes on which the one-step-delay planner does not reach 1 cm (measured, docs/SUPERVISOR.md): none now.
DELAYED_FAILS: dict[str, str] = {}


@pytest.mark.slow
def test_one_step_delay_planner_planning_once_per_domain_diverges_on_the_zig_zag() -> None:
    """The cause of the one-step-delay failures: with one event per domain the neighbours' predictions are a
    domain old and half of the horizon is extrapolated (coupled-n4: ≈ 98 m off); every sample: 1.5 mm."""
    s = shape("coupled-n4")
    planner = DelayedTeam(s.model(), s.team(), event_samples=4)
    res = run_closed_loop(planner, LIPWorld(s.model(), s.x0()), s.team())
    assert planner.failures and res.max_error_m > 1.0, (res.outcome, res.final_error_m)


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED + GRAPHS)
def test_one_step_delay_planner_reaches_the_targets(name: str, request: pytest.FixtureRequest) -> None:
    if name in DELAYED_FAILS:
        request.applymarker(pytest.mark.xfail(strict=True, reason=DELAYED_FAILS[name]))
    s = shape(name)
    planner = DelayedTeam(s.model(), s.team())
    res = run_closed_loop(planner, LIPWorld(s.model(), s.x0()), s.team())
    assert res.outcome == "completed" and not planner.failures, (res.outcome, planner.failures[:3])
    assert res.max_error_m < 0.01, res.final_error_m
    assert res.constraint_drift < 1e-9


@pytest.mark.slow
def test_admm_planning_once_per_domain_ends_off_on_the_long_in_phase_chain() -> None:
    """The cause of ADMM's long-chain failures: with one event per domain half of the horizon's warm start is
    extrapolated at every event and K = 10 cannot carry a correction along 15 bars (measured 46.7 mm); every
    sample: 0.3 mm."""
    n = 16
    team = TeamGait(tuple(AgentGait((0.0, float(i)), (0.05, 0.0), GaitSchedule(24)) for i in range(n)))
    model, x0 = InterconnectedLIP(n), np.concatenate([team.starts().ravel(), np.zeros(2 * n)])
    res = run_closed_loop(ADMMTeam(model, team, admm=ADMMSettings(event_samples=4)), LIPWorld(model, x0), team)
    assert res.max_error_m > 0.02, res.final_error_m


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED + GRAPHS)
def test_admm_planner_reaches_the_targets(name: str) -> None:
    s = shape(name)
    planner = ADMMTeam(s.model(), s.team())
    res = run_closed_loop(planner, LIPWorld(s.model(), s.x0()), s.team())
    assert res.outcome == "completed" and not planner.failures, (res.outcome, planner.failures[:3])
    assert res.max_error_m < 0.01, res.final_error_m
    assert res.constraint_drift < 1e-9
    samples = s.domains * s.team().schedule.samples_per_domain  # an event every sample
    assert len(planner.reports) == samples and all(len(r.primal_m) == 10 for r in planner.reports)


def test_delayed_events_plan_what_the_team_plans_from_the_observed_states_on_its_event_ticks() -> None:
    """DelayedEvents (the one-process full-order loop's distributed planner): events on the first tick of every
    event sample within the walk, each the DelayedTeam's plan from the states observed there, age 0."""
    from coloco.deploy import assemble
    from coloco.deploy.config.scenario import parse_scenario

    data = {"name": "e", "agents": [{"start": [0, 0]}, {"start": [0, 1]}], "step": [0.04, 0], "domains": 4,
            "deployment": "distributed"}  # fmt: skip
    reduced = parse_scenario(data, "e.yaml")
    full = parse_scenario({**data, "world": "pybullet"}, "e.yaml")
    assert reduced.distributed_event_samples() == 1 and full.distributed_event_samples() == 4
    events, twin = assemble.delayed_events(full), assemble.team_planner(full)
    ticks = [t for t in range(4 * 320) if events.is_event(t)]
    assert ticks == [0, 320, 640, 960]
    x = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    for tick in ticks:
        for i in range(2):
            events.observe(i, tick * 1e-3, x[2 * i : 2 * i + 2], x[4 + 2 * i : 6 + 2 * i])
        plan, expected = events.plan(tick), twin.solve(tick // 80, x)
        np.testing.assert_array_equal(plan.states, expected.states)
        x = plan.states[4]  # walk on along the plan
    assert [e.sample for e in events.events] == [0, 4, 8, 12]
    assert all(e.status == "solved" and e.state_age_ms == 0.0 for e in events.events)
    with pytest.raises(ValueError, match="not a planning tick"):
        events.plan(1)
