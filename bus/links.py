# SPDX-License-Identifier: Apache-2.0
"""Emulated network links: each message's fate on each link as a pure, seeded function.

:class:`ProfileLinks` implements :class:`~coloco.bus.role.LinkModel` for a
:class:`~coloco.bus.link_profile.NetworkProfile`. The fate of message ``seq`` on link
(sender, receiver, key) depends only on the profile (with its seed), the link, ``seq`` and
``sent_tick``, never on call order: randomness is counter-based, one blake2b digest of
(seed; sender, receiver, key; seq) split into eight uniforms, one per purpose. The rule index is
not hashed, so two profiles with the same seed use the same random numbers on a link (common
random numbers: with Bernoulli loss p₁ < p₂ the messages lost under p₁ are also lost under p₂).

Per message, in this order: loss (the whole message, Bernoulli or Gilbert–Elliott), then with
probability ``duplicate`` one extra copy; each copy independently skips the delay with
probability ``reorder`` (delivered after 1 tick) or draws a delay d from the rule's distribution
and is delivered ``max(1, floor(d + 0.5))`` ticks after it was sent. Entry i of the returned list
is copy i (the original first); the list is not sorted.
"""

from __future__ import annotations

import hashlib
import math
import struct
from typing import Any

from coloco.bus.keyexpr import matches as key_matches
from coloco.bus.link_profile import (
    DISTRIBUTIONS,
    BernoulliLoss,
    Delay,
    GilbertElliottLoss,
    LinkRule,
    Loss,
    NetworkProfile,
)
from coloco.bus.profile_loader import load_profile, parse_profile

__all__ = [
    "DISTRIBUTIONS",
    "IDEAL",
    "BernoulliLoss",
    "Delay",
    "GilbertElliottLoss",
    "LinkRule",
    "Loss",
    "NetworkProfile",
    "ProfileLinks",
    "load_profile",
    "parse_profile",
]

#: The profile of a perfect network: every message delivered once, one tick after it was sent.
IDEAL = NetworkProfile(name="ideal", description="every message delivered once, one tick after it was sent")

# Slots of the eight uniforms drawn per (link, seq).
_STATE, _LOSS, _DUPLICATE, _DELAY, _REORDER, _COPY_DELAY, _COPY_REORDER = range(7)


class _Stream:
    """Counter-based uniforms of one link: seq ↦ eight independent uniforms in (0, 1)."""

    def __init__(self, seed: int, sender: str, receiver: str, key: str):
        self._base = hashlib.blake2b(digest_size=64, key=seed.to_bytes(8, "little"), person=b"coloco/links")
        for part in (sender, receiver, key):
            raw = part.encode()
            self._base.update(len(raw).to_bytes(4, "little") + raw)
        self._last: tuple[int, tuple[float, ...]] = (-1, ())  # the Gilbert–Elliott chain asks for the same seq

    def uniforms(self, seq: int) -> tuple[float, ...]:
        if self._last[0] == seq:
            return self._last[1]
        digest = self._base.copy()
        digest.update(seq.to_bytes(8, "little"))
        # 52 bits per uniform: (k + 0.5)·2⁻⁵² is exact, so u is never 0 or 1.
        values = tuple(((word >> 12) + 0.5) * 2.0**-52 for word in struct.unpack("<8Q", digest.digest()))
        self._last = (seq, values)
        return values


class _GilbertElliottChain:
    """Good/bad state of one link along seq, deterministic whatever the query order.

    The chain at seq 0 is bad iff u < p/(p + r) (stationary start); at seq n ≥ 1 it moves
    good → bad iff u < p and bad → good iff u < r, u being the seq's state uniform. Memory: a
    forward cursor plus one byte per :attr:`CHECKPOINT` seqs; a query behind the cursor replays at
    most CHECKPOINT − 1 steps from the checkpoint before it, a query ahead advances the cursor.
    """

    CHECKPOINT = 64

    def __init__(self, loss: GilbertElliottLoss, stream: _Stream):
        self._loss = loss
        self._stream = stream
        self._checkpoints = bytearray()  # state at seq i·CHECKPOINT (1 = bad)
        self._cursor_seq = -1
        self._cursor_bad = False

    def is_bad(self, seq: int) -> bool:
        if seq >= self._cursor_seq:
            while self._cursor_seq < seq:
                self._cursor_seq += 1
                self._cursor_bad = self._next(self._cursor_seq, self._cursor_bad)
                if self._cursor_seq % self.CHECKPOINT == 0:
                    self._checkpoints.append(self._cursor_bad)
            return self._cursor_bad
        start = seq - seq % self.CHECKPOINT
        bad = bool(self._checkpoints[start // self.CHECKPOINT])
        for s in range(start + 1, seq + 1):
            bad = self._next(s, bad)
        return bad

    def _next(self, seq: int, bad: bool) -> bool:
        u = self._stream.uniforms(seq)[_STATE]
        if seq == 0:
            return u < self._loss.stationary_bad
        return u >= self._loss.r if bad else u < self._loss.p


class _Link:
    """The rule of one link with its random stream (and Gilbert–Elliott chain)."""

    def __init__(self, rule: LinkRule, stream: _Stream):
        self.rule = rule
        self.stream = stream
        self.chain = _GilbertElliottChain(rule.loss, stream) if isinstance(rule.loss, GilbertElliottLoss) else None

    def deliveries(self, seq: int, sent_tick: int) -> list[int]:
        u = self.stream.uniforms(seq)
        if self._lost(seq, u[_LOSS]):
            return []
        ticks = [sent_tick + self._delay_ticks(u[_DELAY], u[_REORDER])]
        if u[_DUPLICATE] < self.rule.duplicate:
            ticks.append(sent_tick + self._delay_ticks(u[_COPY_DELAY], u[_COPY_REORDER]))
        return ticks

    def _lost(self, seq: int, u: float) -> bool:
        loss = self.rule.loss
        if isinstance(loss, BernoulliLoss):
            return u < loss.p
        if isinstance(loss, GilbertElliottLoss) and self.chain is not None:
            return u < (loss.loss_bad if self.chain.is_bad(seq) else loss.loss_good)
        return False

    def _delay_ticks(self, u_delay: float, u_reorder: float) -> int:
        delay: Delay | None = self.rule.delay
        if delay is None or u_reorder < self.rule.reorder:
            return 1
        return max(1, math.floor(delay.sample_ms(u_delay) + 0.5))


def _least_ticks(rule: LinkRule) -> int:
    """The least delay, in ticks, of any copy of any message on a link of ``rule``."""
    delay = rule.delay
    if delay is None or rule.reorder > 0.0:
        return 1
    b, j = delay.base_ms, delay.jitter_ms
    if j == 0.0 or delay.distribution in ("constant", "exponential", "pareto"):
        low = b  # exponential and Pareto only add to the base
    elif delay.distribution == "uniform":
        low = max(0.0, b - j)
    else:  # normal: truncated at 0 ms
        low = 0.0
    return max(1, math.floor(low + 0.5))


class ProfileLinks:
    """The :class:`~coloco.bus.role.LinkModel` of a network profile (not thread-safe: one per transport)."""

    def __init__(self, profile: NetworkProfile = IDEAL):
        self.profile = profile
        self._links: dict[tuple[str, str, str], _Link | None] = {}

    def deliveries(self, sender: str, receiver: str, key: str, seq: int, sent_tick: int) -> list[int]:
        """Delivery ticks of message ``seq`` (the sender's sequence number on ``key``) sent at
        ``sent_tick``: ``[]`` = dropped, entry i = copy i; every tick ≥ sent_tick + 1."""
        if seq < 0:
            raise ValueError(f"seq must be >= 0, got {seq}")
        link = self._link(sender, receiver, key)
        return [sent_tick + 1] if link is None else link.deliveries(seq, sent_tick)

    def min_delay(self, sender: str, receiver: str) -> int:
        """A lower bound (≥ 1) of ``tick - sent_tick`` of every message from ``sender`` to ``receiver``,
        whatever its key: the least over the rules that can apply to the pair, or 1 if some key may
        match none of them (an ideal link). The Zenoh transport lets the receiver run that far ahead."""
        least: int | None = None
        for rule in self.profile.links:
            if not (key_matches(rule.sender, sender) and key_matches(rule.receiver, receiver)):
                continue
            ticks = _least_ticks(rule)
            least = ticks if least is None else min(least, ticks)
            if rule.key == "**":  # every key matches it: no later rule and no ideal link applies
                return least
        return 1

    def describe(self, sender: str, receiver: str, key: str) -> dict[str, Any]:
        """Which rule applies to a link (``rule`` = its index, None = ideal), its parameters and
        its expected loss rate, as plain data for logs."""
        found = self.profile.rule_for(sender, receiver, key)
        if found is None:
            return {"rule": None, "loss_rate": 0.0}
        index, rule = found
        return {"rule": index, **rule.to_dict(), "loss_rate": rule.loss_rate}

    def _link(self, sender: str, receiver: str, key: str) -> _Link | None:
        ident = (sender, receiver, key)
        if ident not in self._links:
            found = self.profile.rule_for(sender, receiver, key)
            self._links[ident] = None if found is None else _Link(found[1], _Stream(self.profile.seed, *ident))
        return self._links[ident]
