# SPDX-License-Identifier: Apache-2.0
"""Emulated links: exact delays, statistics against closed forms (CLT bounds), purity, matching, validation.

Statistical checks use fixed seeds, so they are deterministic; each bound is Z = 4.5 standard
errors of the estimator (a fresh seed would fail with probability ≈ 7e-6 per check).
"""

from __future__ import annotations

import json
import math
import random
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from coloco.bus.links import (
    IDEAL,
    Delay,
    GilbertElliottLoss,
    NetworkProfile,
    ProfileLinks,
    load_profile,
    parse_profile,
)
from coloco.bus.role import IdealLinks
from coloco.errors import ConfigError

NET_DIR = Path(__file__).resolve().parents[1] / "deploy" / "net"
Z = 4.5


def one_rule(seed: int = 7, **rule: Any) -> ProfileLinks:
    """Links of a profile with a single rule a → b on every key."""
    return ProfileLinks(parse_profile({"seed": seed, "links": [{"from": "a", "to": "b", **rule}]}))


def fates(links: ProfileLinks, n: int, sent: int = 1000, key: str = "k", receiver: str = "b") -> list[list[int]]:
    return [links.deliveries("a", receiver, key, seq, sent) for seq in range(n)]


def within_clt(estimate: float, expected: float, std_error: float) -> bool:
    return abs(estimate - expected) <= Z * std_error


# --- delay -------------------------------------------------------------------------------------


@pytest.mark.parametrize("base_ms", [0.0, 0.4, 0.5, 1.0, 1.49, 2.5, 3.7, 20.0, 250.0])
def test_constant_delay_is_exact_at_tick_resolution(base_ms: float) -> None:
    links = one_rule(delay={"base_ms": base_ms})
    expected = max(1, math.floor(base_ms + 0.5))
    for seq in range(200):
        sent = 37 * seq - 500
        assert links.deliveries("a", "b", "k", seq, sent) == [sent + expected]


def _reference(dist: str, base: float, jitter: float, shape: float) -> Any:
    """The same delay law from scipy, an independent implementation."""
    if dist == "uniform":
        low = max(0.0, base - jitter)
        return stats.uniform(loc=low, scale=base + jitter - low)
    if dist == "normal":
        return stats.truncnorm(a=-base / jitter, b=np.inf, loc=base, scale=jitter)
    if dist == "exponential":
        return stats.expon(loc=base, scale=jitter)
    return stats.lomax(c=shape, loc=base, scale=jitter * (shape - 1.0))


def _tick_pmf(ref: Any) -> tuple[np.ndarray, np.ndarray]:
    """Ticks t = 1, 2, … and P(T = t) for T = max(1, floor(d + 1/2)): F(t + 1/2) − F(t − 1/2), P(T = 1) = F(3/2)."""
    top = int(ref.ppf(1.0 - 1e-15)) + 2
    ticks = np.arange(1, top + 2)
    cdf = np.concatenate([[0.0], ref.cdf(np.arange(1, top + 1) + 0.5), [1.0]])
    return ticks, np.diff(cdf)


@pytest.mark.parametrize(
    ("dist", "base", "jitter", "shape"),
    [
        ("uniform", 10.0, 4.0, 3.0),
        ("uniform", 2.0, 5.0, 3.0),  # truncated at 0: U[0, 7]
        ("normal", 20.0, 5.0, 3.0),
        ("normal", 2.0, 5.0, 3.0),  # heavily truncated: conditioned on d >= 0
        ("exponential", 3.0, 4.0, 3.0),
        ("pareto", 3.0, 4.0, 5.0),  # shape 5: fourth moment finite, so the variance has a CLT
    ],
)
def test_jitter_distribution_matches_reference(dist: str, base: float, jitter: float, shape: float) -> None:
    spec = {"base_ms": base, "jitter_ms": jitter, "distribution": dist}
    if dist == "pareto":
        spec["pareto_shape"] = shape
    ref = _reference(dist, base, jitter, shape)
    delay = Delay(base, jitter, dist, shape)
    assert delay.mean_ms == pytest.approx(ref.mean(), rel=1e-9)
    assert delay.std_ms == pytest.approx(ref.std(), rel=1e-9)

    n = 20_000
    sample = np.array([ticks[0] - 1000 for ticks in fates(one_rule(delay=spec), n)], dtype=float)
    ticks, pmf = _tick_pmf(ref)
    mean = float(ticks @ pmf)
    var = float((ticks - mean) ** 2 @ pmf)
    mu4 = float((ticks - mean) ** 4 @ pmf)
    assert within_clt(sample.mean(), mean, math.sqrt(var / n)), (sample.mean(), mean)
    assert within_clt(sample.var(ddof=1), var, math.sqrt((mu4 - var**2) / n)), (sample.var(ddof=1), var)
    cdf = np.cumsum(pmf)
    for q in (0.1, 0.5, 0.9):  # the shape, not only two moments: empirical CDF at three ticks
        t = int(np.searchsorted(cdf, q))
        f = float(cdf[t])
        assert within_clt(float(np.mean(sample <= ticks[t])), f, math.sqrt(f * (1 - f) / n))


def test_reorder_skips_the_delay_with_its_probability() -> None:
    n, q = 20_000, 0.25
    delays = np.array([t[0] - 1000 for t in fates(one_rule(delay={"base_ms": 20}, reorder=q), n)])
    assert set(np.unique(delays)) == {1, 20}
    assert within_clt(float(np.mean(delays == 1)), q, math.sqrt(q * (1 - q) / n))


@settings(max_examples=60, deadline=None)
@given(
    dist=st.sampled_from(["uniform", "normal", "exponential", "pareto"]),
    base=st.floats(0.0, 3.0),
    jitter=st.floats(0.01, 10.0),
    seed=st.integers(0, 2**64 - 1),
    sent=st.integers(-(10**6), 10**9),
)
def test_every_delivery_is_at_least_one_tick_later(dist: str, base: float, jitter: float, seed: int, sent: int) -> None:
    links = one_rule(seed, delay={"base_ms": base, "jitter_ms": jitter, "distribution": dist}, duplicate=0.5)
    for seq in range(50):
        assert all(t >= sent + 1 for t in links.deliveries("a", "b", "k", seq, sent))


def test_sent_tick_only_shifts_the_deliveries() -> None:
    links = one_rule(delay={"base_ms": 5, "jitter_ms": 3, "distribution": "normal"}, duplicate=0.3, reorder=0.2)
    for seq in range(300):
        first = links.deliveries("a", "b", "k", seq, 0)
        assert links.deliveries("a", "b", "k", seq, 12_345) == [t + 12_345 for t in first]


# --- loss and duplication ------------------------------------------------------------------------


def test_bernoulli_loss_rate_and_independence() -> None:
    n, p = 50_000, 0.05
    lost = np.array([not f for f in fates(one_rule(loss={"bernoulli": p}), n)])
    assert within_clt(float(lost.mean()), p, math.sqrt(p * (1 - p) / n))
    after_loss = lost[1:][lost[:-1]]  # P(lost | previous lost) = p for independent losses
    assert within_clt(float(after_loss.mean()), p, math.sqrt(p * (1 - p) / after_loss.size))


def test_common_random_numbers_nest_the_losses() -> None:
    low = {i for i, f in enumerate(fates(one_rule(loss={"bernoulli": 0.05}), 5000)) if not f}
    high = {i for i, f in enumerate(fates(one_rule(loss={"bernoulli": 0.10}), 5000)) if not f}
    assert low < high


@pytest.mark.parametrize(("p", "r", "loss_bad", "loss_good"), [(0.02, 0.3, 1.0, 0.0), (0.05, 0.2, 0.8, 0.01)])
def test_gilbert_elliott_stationary_loss_rate(p: float, r: float, loss_bad: float, loss_good: float) -> None:
    ge = {"p": p, "r": r, "loss_bad": loss_bad, "loss_good": loss_good}
    n = 100_000
    lost = np.array([not f for f in fates(one_rule(loss={"gilbert_elliott": ge}), n)])
    pi_bad = p / (p + r)
    expected = pi_bad * loss_bad + (1 - pi_bad) * loss_good
    assert GilbertElliottLoss(p, r, loss_bad, loss_good).loss_rate == pytest.approx(expected)
    # Variance of the mean of g(S_n) + emission noise for a two-state chain with eigenvalue λ = 1 − p − r:
    lam = 1 - p - r
    var_state = pi_bad * (1 - pi_bad) * (loss_bad - loss_good) ** 2 * (1 + lam) / (1 - lam)
    var_noise = pi_bad * loss_bad * (1 - loss_bad) + (1 - pi_bad) * loss_good * (1 - loss_good)
    assert within_clt(float(lost.mean()), expected, math.sqrt((var_state + var_noise) / n)), lost.mean()


@pytest.mark.parametrize("seq", [0, 1, 5])
def test_gilbert_elliott_chain_starts_stationary(seq: int) -> None:
    """The loss rate at a fixed seq, over many independent links, is already the stationary rate."""
    p, r, n = 0.1, 0.2, 6000
    links = one_rule(loss={"gilbert_elliott": {"p": p, "r": r}})
    lost = np.array([not links.deliveries("a", "b", f"k/{i}", seq, 0) for i in range(n)])
    rate = p / (p + r)
    assert within_clt(float(lost.mean()), rate, math.sqrt(rate * (1 - rate) / n))


def _runs(flags: np.ndarray, value: bool) -> list[int]:
    """Lengths of the maximal runs of ``value``, without a run cut off by the end of the sample."""
    runs, length = [], 0
    for flag in flags:
        if flag == value:
            length += 1
        elif length:
            runs.append(length)
            length = 0
    return runs


@pytest.mark.slow
def test_gilbert_elliott_burst_and_gap_lengths() -> None:
    p, r, n = 0.02, 0.3, 100_000
    ge = GilbertElliottLoss(p, r)
    lost = np.array([not f for f in fates(one_rule(loss={"gilbert_elliott": {"p": p, "r": r}}), n)])
    # Bad (= loss) runs are geometric with mean 1/r, good runs with mean 1/p; memorylessness makes a
    # run in progress at seq 0 geometric too, so only the run cut by the end is left out.
    bursts, gaps = _runs(lost, True), _runs(lost, False)
    assert within_clt(float(np.mean(bursts)), ge.mean_bad_run, math.sqrt((1 - r) / r**2 / len(bursts)))
    assert within_clt(float(np.mean(gaps)), ge.mean_good_run, math.sqrt((1 - p) / p**2 / len(gaps)))
    assert ge.mean_bad_run == pytest.approx(1 / r)


@pytest.mark.parametrize(("dup", "loss"), [(0.2, 0.0), (0.1, 0.3)])
def test_duplication_rate(dup: float, loss: float) -> None:
    n = 30_000
    result = fates(one_rule(delay={"base_ms": 4}, loss={"bernoulli": loss}, duplicate=dup), n)
    twice = np.array([len(f) == 2 for f in result])
    expected = (1 - loss) * dup
    assert within_clt(float(twice.mean()), expected, math.sqrt(expected * (1 - expected) / n))
    assert all(f in ([], [1004], [1004, 1004]) for f in result)


def test_duplicate_copies_draw_their_own_delay() -> None:
    result = fates(one_rule(delay={"base_ms": 10, "jitter_ms": 5, "distribution": "uniform"}, duplicate=1.0), 2000)
    assert all(len(f) == 2 for f in result)
    different = np.mean([f[0] != f[1] for f in result])
    assert different > 0.8  # two independent uniform ticks over 11 values agree with P = 1/11


# --- purity --------------------------------------------------------------------------------------

_PURE_PROFILE = {
    "seed": 11,
    "links": [
        {
            "from": "agent/*",
            "to": "supervisor",
            "delay": {"base_ms": 8, "jitter_ms": 4, "distribution": "normal"},
            "loss": {"gilbert_elliott": {"p": 0.05, "r": 0.25, "loss_bad": 0.9, "loss_good": 0.02}},
            "duplicate": 0.05,
            "reorder": 0.1,
        },
        {"from": "supervisor", "to": "agent/*", "loss": {"bernoulli": 0.1}},
    ],
}
_PURE_LINKS = [
    ("agent/1", "supervisor", "state/agent/1"),
    ("agent/2", "supervisor", "state/agent/2"),
    ("supervisor", "agent/1", "plan/agent/1"),
]
_SEQS = 1000  # many Gilbert–Elliott checkpoints
_CALLS = [(s, r, k, q) for s, r, k in _PURE_LINKS for q in range(_SEQS)]


def _in_order() -> dict[tuple[str, str, str, int], list[int]]:
    links = ProfileLinks(parse_profile(_PURE_PROFILE))
    return {(s, r, k, q): links.deliveries(s, r, k, q, 3 * q) for s, r, k, q in _CALLS}


_REFERENCE = _in_order()


@pytest.mark.slow
@settings(max_examples=6, deadline=None)
@given(order_seed=st.integers(0, 2**32 - 1))
def test_call_order_does_not_matter(order_seed: int) -> None:
    calls = list(_CALLS)
    random.Random(order_seed).shuffle(calls)  # spans several Gilbert–Elliott checkpoints, any order
    links = ProfileLinks(parse_profile(_PURE_PROFILE))
    assert {(s, r, k, q): links.deliveries(s, r, k, q, 3 * q) for s, r, k, q in calls} == _REFERENCE


def test_repeated_and_fresh_queries_agree() -> None:
    links = ProfileLinks(parse_profile(_PURE_PROFILE))
    for call in reversed(_CALLS[:_SEQS]):  # descending seq: every query but the first is behind the cursor
        s, r, k, q = call
        assert links.deliveries(s, r, k, q, 3 * q) == _REFERENCE[call]
    last = _CALLS[_SEQS - 1]
    assert ProfileLinks(parse_profile(_PURE_PROFILE)).deliveries(*last, 3 * last[3]) == _REFERENCE[last]


def test_seeds_links_and_keys_get_independent_streams() -> None:
    base = parse_profile({"seed": 1, "links": [{"from": "a", "to": "*", "loss": {"bernoulli": 0.5}}]})
    reference = fates(ProfileLinks(base), 2000)
    assert fates(ProfileLinks(base), 2000) == reference
    for other in (fates(ProfileLinks(base.with_seed(2)), 2000), fates(ProfileLinks(base), 2000, receiver="c"),
                  fates(ProfileLinks(base), 2000, key="k2")):
        agree = np.mean([bool(x) == bool(y) for x, y in zip(reference, other, strict=True)])
        assert within_clt(float(agree), 0.5, math.sqrt(0.25 / 2000))  # independent fair coins agree half the time


# --- matching and ideal links ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("pattern", "name", "expected"),
    [
        ("agent/*", "agent/1", True),
        ("agent/*", "agent", False),
        ("agent/*", "agent/1/arm", False),
        ("agent/**", "agent", True),
        ("agent/**", "agent/1/arm", True),
        ("**", "state/agent/1", True),
        ("plan/**", "plan", True),
        ("state/*", "state/agent/1", False),
        ("state/**/1", "state/agent/1", True),
        ("a/*/c", "a/b/c", True),
        ("supervisor", "supervisor2", False),
        ("a.b", "axb", False),  # '.' is literal
    ],
)
def test_patterns_match_like_key_expressions(pattern: str, name: str, expected: bool) -> None:
    for field, link in (("from", (name, "x", "k")), ("to", ("x", name, "k")), ("key", ("x", "y", name))):
        rule = {"from": "**", "to": "**", field: pattern, "delay": {"base_ms": 9}}
        links = ProfileLinks(parse_profile({"links": [rule]}))
        assert (links.describe(*link)["rule"] == 0) is expected
        assert links.deliveries(*link, 0, 0) == ([9] if expected else [1])


def test_first_matching_rule_wins() -> None:
    profile = parse_profile(
        {
            "links": [
                {"from": "agent/*", "to": "supervisor", "key": "state/*", "loss": {"bernoulli": 1.0}},
                {"from": "agent/*", "to": "supervisor", "delay": {"base_ms": 5}},
                {"from": "supervisor", "to": "agent/**", "key": "plan/**", "delay": {"base_ms": 7}},
                {"from": "**", "to": "**", "delay": {"base_ms": 3}},
            ]
        }
    )
    links = ProfileLinks(profile)
    table = [
        ("agent/1", "supervisor", "state/x", 0, []),
        ("agent/1", "supervisor", "state/agent/1", 1, [105]),  # state/* is one chunk only
        ("agent/2", "supervisor", "cmd", 1, [105]),
        ("supervisor", "agent/3", "plan", 2, [107]),
        ("supervisor", "agent/3", "plan/a/b", 2, [107]),
        ("supervisor", "agent/3", "planx", 3, [103]),
        ("simhost", "agent/1", "cmd/agent/1", 3, [103]),
    ]
    for sender, receiver, key, rule, ticks in table:
        assert links.describe(sender, receiver, key)["rule"] == rule
        assert links.deliveries(sender, receiver, key, 0, 100) == ticks


def test_unmatched_and_ideal_links_behave_like_ideal_links() -> None:
    lossy = ProfileLinks(parse_profile({"links": [{"from": "agent/*", "to": "supervisor", "loss": {"bernoulli": 1}}]}))
    ideal, reference = ProfileLinks(IDEAL), IdealLinks()
    for seq in range(100):
        expected = reference.deliveries("simhost", "agent/1", "cmd", seq, seq)
        assert lossy.deliveries("simhost", "agent/1", "cmd", seq, seq) == expected == [seq + 1]
        assert ideal.deliveries("agent/1", "supervisor", "state", seq, seq) == expected
    assert lossy.describe("simhost", "agent/1", "cmd") == {"rule": None, "loss_rate": 0.0}
    assert lossy.describe("agent/4", "supervisor", "s")["loss_rate"] == 1.0


# --- profiles: round trip, shipped files, validation ----------------------------------------------

_probability = st.floats(0.0, 1.0)
_delay = st.one_of(
    st.builds(lambda b: {"base_ms": b, "distribution": "constant"}, st.floats(0, 500)),
    st.builds(lambda b, j, d: {"base_ms": b, "jitter_ms": j, "distribution": d}, st.floats(0, 500),
              st.floats(0.001, 100), st.sampled_from(["uniform", "normal", "exponential"])),
    st.builds(lambda b, j, a: {"base_ms": b, "jitter_ms": j, "distribution": "pareto", "pareto_shape": a},
              st.floats(0, 500), st.floats(0.001, 100), st.floats(2.01, 10)),
)
_loss = st.one_of(
    st.builds(lambda p: {"bernoulli": p}, _probability),
    st.builds(lambda p, r, h, k: {"gilbert_elliott": {"p": p, "r": r, "loss_bad": h, "loss_good": k}},
              st.floats(0.001, 1), _probability, _probability, _probability),
)
_glob = st.sampled_from(["agent/*", "supervisor", "**", "agent/**", "state/*", "plan/**", "simhost"])
_rule = st.fixed_dictionaries(
    {"from": _glob, "to": _glob},
    optional={"key": _glob, "delay": _delay, "loss": _loss, "duplicate": _probability},
)


@pytest.mark.slow
@settings(max_examples=80, deadline=None)
@given(rules=st.lists(_rule, max_size=5), seed=st.integers(0, 2**64 - 1), name=st.text(max_size=10))
def test_to_dict_round_trips_through_yaml_and_json(rules: list[dict], seed: int, name: str) -> None:
    profile = parse_profile({"seed": seed, "name": name, "links": rules})
    data = profile.to_dict()
    assert parse_profile(data) == profile
    assert parse_profile(yaml.safe_load(yaml.safe_dump(data))) == profile
    assert parse_profile(json.loads(json.dumps(data))) == profile


def test_shipped_profiles_load() -> None:
    shipped = {path.stem: load_profile(path) for path in sorted(NET_DIR.glob("*.yaml"))}
    assert {"ideal", "wifi-like", "lossy", "bursty"} <= set(shipped)
    for profile in shipped.values():
        assert parse_profile(profile.to_dict()) == profile
    assert shipped["ideal"].links == ()
    lossy = ProfileLinks(shipped["lossy"]).describe("agent/2", "supervisor", "state/agent/2")
    assert lossy["delay"] == {"base_ms": 20.0, "jitter_ms": 5.0, "distribution": "normal"}
    assert lossy["loss_rate"] == 0.05
    for name in ("wifi-like", "lossy", "bursty"):
        links = ProfileLinks(shipped[name])
        for up, down in [(("agent/1", "supervisor"), ("supervisor", "agent/1"))]:
            assert links.describe(*up, "state")["rule"] is not None
            assert links.describe(*down, "plan")["rule"] is not None
        assert links.describe("simhost", "agent/1", "cmd")["rule"] is None  # onboard link stays ideal
    assert 0.005 <= ProfileLinks(shipped["wifi-like"]).describe("agent/1", "supervisor", "s")["loss_rate"] <= 0.02
    assert isinstance(shipped["bursty"].links[0].loss, GilbertElliottLoss)


def _rule_with(**fields: Any) -> dict[str, Any]:
    return {"links": [{"from": "agent/*", "to": "supervisor", **fields}]}


_GE = "links[0].loss.gilbert_elliott"
_BAD_PROFILES = [
    ([], ""),
    ({}, "links"),
    ({"links": "none"}, "links"),
    ({"links": [], "extra": 1}, "extra"),
    ({"links": [], "seed": -1}, "seed"),
    ({"links": [], "seed": True}, "seed"),
    ({"links": [], "seed": 1.5}, "seed"),
    ({"links": [], "name": 3}, "name"),
    ({"links": ["agent/*"]}, "links[0]"),
    ({"links": [{"to": "supervisor"}]}, "links[0].from"),
    ({"links": [{"from": "agent/*"}]}, "links[0].to"),
    (_rule_with(latency=3), "links[0].latency"),
    (_rule_with(loss={"bernoulli": 1.5}), "links[0].loss.bernoulli"),
    (_rule_with(loss={"bernoulli": "0.05"}), "links[0].loss.bernoulli"),
    ({"links": [{"from": "a", "to": "b"}, {"from": "b", "to": "a", "loss": {"gilbert_elliott": {"p": -1, "r": 0.3}}}]},
     "links[1].loss.gilbert_elliott.p"),
    (_rule_with(loss={"gilbert_elliott": {"p": 0.1, "r": 0.3, "h": 0.5}}), f"{_GE}.h"),
    (_rule_with(loss={"gilbert_elliott": {"p": 0.1}}), f"{_GE}.r"),
    (_rule_with(loss={"gilbert_elliott": {"p": 0.0, "r": 0.0}}), f"{_GE}.r"),
    (_rule_with(loss={"gilbert_elliott": {"p": 0.1, "r": 0.2, "loss_bad": 2}}), f"{_GE}.loss_bad"),
    (_rule_with(loss={}), "links[0].loss"),
    (_rule_with(loss={"bernoulli": 0.1, "gilbert_elliott": {"p": 0.1, "r": 0.1}}), "links[0].loss"),
    (_rule_with(delay={"base_ms": -1}), "links[0].delay.base_ms"),
    (_rule_with(delay={"base_ms": math.inf}), "links[0].delay.base_ms"),
    (_rule_with(delay={"jitter_ms": 2}), "links[0].delay.base_ms"),
    (_rule_with(delay={"base_ms": 5, "jitter_ms": math.nan}), "links[0].delay.jitter_ms"),
    (_rule_with(delay={"base_ms": 5, "jitter_ms": 1, "distribution": "gaussian"}), "links[0].delay.distribution"),
    (_rule_with(delay={"base_ms": 5, "jitter_ms": 1, "distribution": "constant"}), "links[0].delay.jitter_ms"),
    (_rule_with(delay={"base_ms": 5, "jitter_ms": 1, "distribution": "pareto", "pareto_shape": 2}),
     "links[0].delay.pareto_shape"),
    (_rule_with(delay={"base_ms": 5, "jitter_ms": 1, "distribution": "normal", "pareto_shape": 3}),
     "links[0].delay.pareto_shape"),
    (_rule_with(delay=20), "links[0].delay"),
    (_rule_with(duplicate=2), "links[0].duplicate"),
    (_rule_with(duplicate=False), "links[0].duplicate"),
    (_rule_with(reorder=0.1), "links[0].reorder"),
    ({"links": [{"from": "agent//1", "to": "supervisor"}]}, "links[0].from"),
    ({"links": [{"from": "agent/*", "to": "super**"}]}, "links[0].to"),
    (_rule_with(key="state/#"), "links[0].key"),
    (_rule_with(key="state/agent*"), "links[0].key"),
    (_rule_with(key=""), "links[0].key"),
]


@pytest.mark.parametrize(("data", "field"), _BAD_PROFILES)
def test_bad_profile_names_the_field(data: Any, field: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_profile(data, "bad.yaml")
    assert info.value.field == field
    assert info.value.file == "bad.yaml"
    assert "\n" not in str(info.value) and str(info.value).startswith(f"bad.yaml: {field}")


@pytest.mark.parametrize(
    ("text", "field", "words"),
    [
        (None, "", "file not found"),
        ("", "", "empty"),
        ("# only a comment\n", "", "empty"),
        ("links: [\n", "", "not valid YAML"),
        ("links: []\nseed: 1\nseed: 2\n", "", "duplicate key 'seed'"),
        ("links:\n  - {from: a, to: b, loss: {bernoulli: 1e-3}}\n", "links[0].loss.bernoulli", "1.0e-3"),
    ],
)
def test_bad_profile_file(tmp_path: Path, text: str | None, field: str, words: str) -> None:
    path = tmp_path / "net.yaml"
    if text is not None:
        path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_profile(path)
    assert info.value.field == field
    assert info.value.file == str(path)
    assert words in info.value.reason and "\n" not in str(info.value)


def test_with_seed_validates() -> None:
    assert IDEAL.with_seed(5).seed == 5
    with pytest.raises(ValueError):
        NetworkProfile().with_seed(-1)
