# SPDX-License-Identifier: Apache-2.0
"""Key-expression matching: hand cases, and agreement with Zenoh's own matcher."""

from __future__ import annotations

import pytest
import zenoh
from hypothesis import given, settings
from hypothesis import strategies as st

from coloco.bus.keyexpr import KeyExprError, KeyMatcher, check_expr, check_key, matches


@pytest.mark.parametrize(
    ("expr", "key", "expected"),
    [
        ("state/agent/1", "state/agent/1", True),
        ("state/agent/1", "state/agent/2", False),
        ("state/*/1", "state/agent/1", True),
        ("state/*", "state/agent/1", False),  # * is exactly one chunk
        ("state/*", "state", False),
        ("plan/**", "plan", True),  # ** may be zero chunks
        ("plan/**", "plan/agent/1", True),
        ("**", "anything/at/all", True),
        ("a/**/c", "a/c", True),
        ("a/**/c", "a/b/x/c", True),
        ("a/**/c", "a/b/x/d", False),
        ("**/b/**", "x/b", True),
        ("*/b", "a/b/c", False),
        ("a", "a/b", False),
    ],
)
def test_hand_cases(expr: str, key: str, expected: bool) -> None:
    assert matches(expr, key) is expected


@pytest.mark.parametrize("bad", ["", "/a", "a/", "a//b", "_clock/go", "a/b*", "a/$*", "a/#", "a/?"])
def test_bad_keys_are_refused_with_the_reason(bad: str) -> None:
    with pytest.raises(KeyExprError, match="key"):
        check_key(bad)


def test_expressions_allow_whole_chunk_wildcards_only() -> None:
    assert check_expr("a/*/b/**") == "a/*/b/**"
    with pytest.raises(KeyExprError, match="not canonical"):
        check_expr("a/**/**")
    with pytest.raises(KeyExprError, match="write '\\*/\\*\\*'"):
        check_expr("a/**/*")
    with pytest.raises(KeyExprError, match="contains"):
        check_expr("a/b*")
    with pytest.raises(KeyExprError, match="contains"):
        check_key("a/*")


def test_matcher_reports_the_first_matching_expression() -> None:
    m = KeyMatcher(["state/world", "plan/agent/1", "plan/**"])
    assert m.first_match("plan/agent/1") == 1
    assert m.first_match("plan/agent/2") == 2
    assert m.first_match("state/agent/1") == -1
    assert m("plan") and not m("answer/agent/1")


_chunk = st.sampled_from(["a", "b", "c1"])
_keys = st.lists(_chunk, min_size=1, max_size=5).map("/".join)


def _canonical(expr: str) -> bool:
    try:
        check_expr(expr)
    except KeyExprError:
        return False
    return True


_exprs = st.lists(st.sampled_from(["a", "b", "c1", "*", "**"]), min_size=1, max_size=5).map("/".join).filter(_canonical)


@settings(max_examples=400, deadline=None)
@given(_exprs, _keys)
def test_agrees_with_zenoh(expr: str, key: str) -> None:
    """Zenoh's intersects() of an expression with a concrete key is exactly 'matches'."""
    expected = zenoh.KeyExpr(expr).intersects(zenoh.KeyExpr(key))
    assert matches(expr, key) is expected
