# SPDX-License-Identifier: Apache-2.0
"""Relative keys and key expressions, matched with Zenoh's rules.

A *key* is what a role publishes on, relative to the run prefix ``coloco/<run_id>/``: chunks
separated by ``/``, e.g. ``state/agent/1``. A *key expression* is what a role subscribes to:
a key whose chunks may also be ``*`` (exactly one chunk) or ``**`` (any number of chunks,
zero included, so ``plan/**`` matches ``plan`` too). This is the subset of Zenoh key
expressions coloco uses; sub-chunk wildcards (``$*``) and the verbatim chunks of Zenoh are
not supported and are refused.

Keys whose first chunk starts with ``_`` (``_clock/…``, ``_alive/…``) belong to the transport
and are refused as role keys.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Iterable

_FORBIDDEN = frozenset("*$?#")


class KeyExprError(ValueError):
    """A key or key expression that is not valid; the message names it and the reason."""


def check_key(key: str) -> str:
    """Return ``key`` if it is a valid relative role key, else raise :class:`KeyExprError`."""
    _check_chunks(key, what="key", wildcards=False)
    return key


def check_expr(expr: str) -> str:
    """Return ``expr`` if it is a valid relative key expression, else raise :class:`KeyExprError`."""
    chunks = _check_chunks(expr, what="key expression", wildcards=True)
    for a, b in itertools.pairwise(chunks):
        # Zenoh accepts only the canonical form of these (and so refuses to subscribe otherwise).
        if a == "**" and b == "**":
            raise KeyExprError(f"key expression {expr!r}: '**/**' is not canonical, write '**'")
        if a == "**" and b == "*":
            raise KeyExprError(f"key expression {expr!r}: '**/*' is not canonical, write '*/**'")
    return expr


def _check_chunks(text: str, what: str, wildcards: bool) -> list[str]:
    if not isinstance(text, str) or not text:
        raise KeyExprError(f"{what} {text!r}: must be a non-empty string")
    chunks = text.split("/")
    if any(not c for c in chunks):
        raise KeyExprError(f"{what} {text!r}: empty chunk (leading, trailing or double '/')")
    if chunks[0].startswith("_"):
        raise KeyExprError(f"{what} {text!r}: chunks starting with '_' are reserved for the transport")
    if any(c.startswith("@") for c in chunks):
        # Zenoh's verbatim chunks: no wildcard matches them (the recorder's ``**`` would never see the key).
        raise KeyExprError(f"{what} {text!r}: chunks starting with '@' are reserved for the transport")
    for c in chunks:
        if wildcards and c in ("*", "**"):
            continue
        if _FORBIDDEN.intersection(c):
            raise KeyExprError(f"{what} {text!r}: chunk {c!r} contains one of '*$?#'")
    return chunks


def matches(expr: str, key: str) -> bool:
    """True if key expression ``expr`` matches concrete key ``key`` (both assumed valid)."""
    return _match(expr.split("/"), key.split("/"))


@functools.lru_cache(maxsize=4096)
def covers_any(expr: str, keys: tuple[str, ...]) -> bool:
    """True if key expression ``expr`` (a receiver's subscription) matches any of the concrete ``keys`` (cached:
    roles ask it for every receiver expression at every tick's promises)."""
    return any(matches(expr, k) for k in keys)


def _match(pattern: list[str], chunks: list[str]) -> bool:
    # Dynamic programming over (pattern position, key position): reach[j] is True when the
    # first i pattern chunks can match the first j key chunks.
    reach = [True] + [False] * len(chunks)
    for p in pattern:
        if p == "**":
            # ** absorbs any number of chunks: every position at or after a reachable one.
            seen = False
            for j in range(len(reach)):
                seen = seen or reach[j]
                reach[j] = seen
        else:
            for j in range(len(chunks), 0, -1):
                reach[j] = reach[j - 1] and (p == "*" or p == chunks[j - 1])
            reach[0] = False
    return reach[-1]


class KeyMatcher:
    """Whether a key matches any of a set of key expressions, with a per-key cache."""

    def __init__(self, exprs: Iterable[str]):
        self.exprs: tuple[str, ...] = tuple(check_expr(e) for e in exprs)
        self._cache: dict[str, int] = {}

    def first_match(self, key: str) -> int:
        """Index of the first expression matching ``key``, or -1."""
        hit = self._cache.get(key)
        if hit is None:
            hit = next((i for i, e in enumerate(self.exprs) if matches(e, key)), -1)
            if len(self._cache) < 65536:  # bounded: foreign keys must not grow it forever
                self._cache[key] = hit
        return hit

    def __call__(self, key: str) -> bool:
        return self.first_match(key) >= 0
