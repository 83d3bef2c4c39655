# SPDX-License-Identifier: Apache-2.0
"""The lockstep core every transport runs, so their semantics cannot diverge.

Sender side, :class:`Outbox`: numbers each role's messages per ``(sender, key)``, builds and
encodes their envelopes, and summarises what was published in a tick as
:class:`Announcement` s — the barrier's watermark: per sender and key, the sequence numbers
published in the tick and the CRC-32 of each message's wire bytes.

Receiver side, :class:`Inbound`: takes raw payloads in whatever order they arrive, decodes and
checks their envelopes, and *resolves* a message only once an announcement names it with the
same CRC; so a foreign or forged payload can never take a real message's place, and the
receiver knows exactly when it holds everything published before a tick (:attr:`Inbound.ready`).
:class:`RoleInbox` decodes resolved messages, asks the link model for their fates and queues the
deliveries; :meth:`RoleInbox.take` returns a tick's inbox ordered by
``(sent tick, sender, key, seq, copy)``. Bad payloads are counted per ``(key, reason)`` and
reported, never raised.

Rejection reasons, beyond the envelope's and the message's (see :mod:`coloco.bus.envelope`,
:mod:`coloco.bus.messages`): ``key`` (envelope key is not the key it arrived on), ``sender``
(not a role of the run, or the receiver itself), ``stale`` (that sequence number is already
resolved), ``mismatch`` (bytes differ from the announced ones), ``unannounced`` (never
announced by the end of the run), ``overflow`` (too many unannounced payloads held).
"""

from __future__ import annotations

import time
import zlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from coloco.bus.envelope import KEY_ROOT, DecodeError, Envelope
from coloco.bus.keyexpr import KeyExprError, KeyMatcher, check_key
from coloco.bus.messages import Message, decode_message
from coloco.bus.result import LinkCounts
from coloco.bus.role import NEVER, Delivery, LinkModel, Publish

#: Most unannounced payloads one receiver holds before rejecting more as ``overflow``.
MAX_HELD = 4096

#: Most rejections one receiver reports in full (raw bytes) to the recorder; all are counted.
MAX_REPORTED = 1000

#: Called for a reported rejection: ``(tick, full_key, raw, reason, detail)``.
RejectReport = Callable[[int, str, bytes, str, str], None]


def crc_of(raw: bytes) -> int:
    """CRC-32 of a payload, the barrier's fingerprint of a message."""
    return zlib.crc32(raw)


def check_role_name(name: str) -> str:
    """Return ``name`` if usable as a role name (a valid key, e.g. ``agent/1``), else raise ValueError."""
    try:
        check_key(name)
    except KeyExprError as exc:
        raise ValueError(f"role name {name!r} is not valid: {exc}") from None
    return name


class PublishError(ValueError):
    """A role returned something that cannot be published (a programming error in the role)."""


@dataclass(frozen=True, slots=True)
class Sent:
    """One published message: its envelope, its wire bytes and their CRC-32."""

    envelope: Envelope
    raw: bytes
    crc: int


@dataclass(frozen=True, slots=True)
class Announcement:
    """Messages one sender published on one key in one tick: seqs ``first_seq …`` with these CRCs."""

    sender: str
    key: str
    first_seq: int
    crcs: tuple[int, ...]


class Outbox:
    """One role's sending side: sequence numbers per key, envelopes, wire bytes.

    A message with a non-finite float or array field raises :class:`PublishError` (the role's
    failure, reported with the key and field); nothing of that tick is published.
    """

    def __init__(self, run_id: str, sender: str, wall_clock: Callable[[], int] = time.time_ns):
        self.run_id = run_id
        self.sender = sender
        self._wall_clock = wall_clock
        self._next_seq: dict[str, int] = {}

    def publish(self, tick: int, publishes: Sequence[Publish]) -> list[Sent]:
        """Envelopes and wire bytes of what the role returned from tick ``tick``, in its order."""
        out: list[Sent] = []
        if not publishes:
            return out
        wall = self._wall_clock()
        for p in publishes:
            if not isinstance(p, Publish) or not isinstance(p.message, Message):
                raise PublishError(f"{self.sender} returned {p!r} at tick {tick}: expected Publish(key, Message)")
            seq = self._next_seq.get(p.key)
            if seq is None:
                try:
                    check_key(p.key)
                except KeyExprError as exc:
                    raise PublishError(f"{self.sender} published on a bad key at tick {tick}: {exc}") from None
                seq = 0
            self._next_seq[p.key] = seq + 1
            msg = p.message
            body, bad = msg.checked_body()
            if bad is not None:
                raise PublishError(f"{self.sender}: {msg.TYPE} on {p.key!r} at tick {tick}: field {bad!r} is not "
                                   "finite (NaN or Inf); refused before any receiver saw it")
            env = Envelope(self.run_id, p.key, self.sender, seq, tick, wall, msg.TYPE, msg.VERSION, body)
            try:
                raw = env.encode()
            except (TypeError, ValueError, OverflowError) as exc:
                raise PublishError(
                    f"{self.sender}: {msg.TYPE} on {p.key!r} at tick {tick} is not encodable: {exc}"
                ) from None
            out.append(Sent(env, raw, crc_of(raw)))
        return out

    def counts(self) -> dict[str, int]:
        """Messages published so far, per key."""
        return dict(self._next_seq)


def announce(sent: Iterable[Sent]) -> list[Announcement]:
    """Group one tick's messages (of any senders) into announcements sorted by (sender, key)."""
    groups: dict[tuple[str, str], list[Sent]] = {}
    for s in sent:
        groups.setdefault((s.envelope.sender, s.envelope.key), []).append(s)
    out = []
    for (sender, key), items in sorted(groups.items()):
        items.sort(key=lambda s: s.envelope.seq)
        out.append(Announcement(sender, key, items[0].envelope.seq, tuple(s.crc for s in items)))
    return out


def canonical_order(sent: list[Sent]) -> list[Sent]:
    """Messages sorted by ``(sent tick, sender, key, seq)``: the order logs record them in."""
    return sorted(sent, key=lambda s: (s.envelope.tick, s.envelope.sender, s.envelope.key, s.envelope.seq))


class Routing:
    """Which roles receive a key: those, other than the sender, whose subscriptions match it."""

    def __init__(self, subscriptions: Mapping[str, Sequence[str]]):
        self._matchers = {name: KeyMatcher(exprs) for name, exprs in sorted(subscriptions.items())}
        self._by_key: dict[str, tuple[str, ...]] = {}
        self._by_sender_key: dict[tuple[str, str], tuple[str, ...]] = {}

    @property
    def roles(self) -> tuple[str, ...]:
        return tuple(self._matchers)

    def subscribers(self, key: str) -> tuple[str, ...]:
        """Every role subscribed to ``key``, sorted by name."""
        hit = self._by_key.get(key)
        if hit is None:
            hit = tuple(name for name, m in self._matchers.items() if m(key))
            if len(self._by_key) < 65536:
                self._by_key[key] = hit
        return hit

    def receivers(self, sender: str, key: str) -> tuple[str, ...]:
        """The receivers of a message ``sender`` publishes on ``key``, sorted by name (cached like
        :meth:`subscribers`: every message of every tick asks, on a handful of keys)."""
        hit = self._by_sender_key.get((sender, key))
        if hit is None:
            hit = tuple(r for r in self.subscribers(key) if r != sender)
            if len(self._by_sender_key) < 65536:
                self._by_sender_key[(sender, key)] = hit
        return hit


class LinkModelError(RuntimeError):
    """The link model broke its contract (a programming error, not bad input)."""


def link_fate(links: LinkModel, sender: str, receiver: str, key: str, seq: int, sent_tick: int) -> list[int]:
    """Delivery ticks of one message on one link, checked against the LinkModel contract."""
    ticks = links.deliveries(sender, receiver, key, seq, sent_tick)
    for t in ticks:
        if not isinstance(t, int) or isinstance(t, bool) or t < sent_tick + 1:
            raise LinkModelError(
                f"{type(links).__name__}.deliveries({sender!r}, {receiver!r}, {key!r}, {seq}, {sent_tick}) "
                f"returned {ticks!r}: every tick must be an int >= {sent_tick + 1}"
            )
    return list(ticks)


def fates_for(links: LinkModel, routing: Routing, env: Envelope) -> dict[str, list[int]]:
    """Per receiver of ``env``, its delivery ticks (``[]`` = dropped): what the recorder logs."""
    receivers = routing.receivers(env.sender, env.key)
    return {r: link_fate(links, env.sender, r, env.key, env.seq, env.tick) for r in receivers}


class _Slots:
    """Per (sender, key): which sequence numbers are announced, awaited, or held unannounced."""

    __slots__ = ("announced_upto", "awaited", "held")

    def __init__(self) -> None:
        self.announced_upto = 0  # every seq below was announced
        self.awaited: dict[int, int] = {}  # announced seq -> CRC, not received yet
        self.held: dict[int, list[tuple[int, bytes, Envelope, Any]]] = {}  # seq -> (crc, raw, env, prepared)


class Inbound:
    """A receiver's view of the wire: checks payloads, matches them against announcements.

    ``on_resolved(envelope, raw, prepared)`` is called exactly once per announced message the
    receiver subscribes to, when both its announcement and its bytes are in; ``prepared`` is what
    ``prepare(envelope)`` returned when the payload arrived (work done off the barrier's critical
    path, e.g. decoding the body; None without ``prepare``).
    """

    def __init__(
        self,
        run_id: str,
        name: str,
        subscriptions: Sequence[str],
        on_resolved: Callable[[Envelope, bytes, Any], None],
        report: RejectReport | None = None,
        prepare: Callable[[Envelope], Any] | None = None,
        max_held: int = MAX_HELD,
    ):
        self.run_id = run_id
        self.name = name
        self.matcher = KeyMatcher(subscriptions)
        self.roster: frozenset[str] = frozenset()
        self.now = 0  # tick rejections are attributed to
        self.rejections: dict[tuple[str, str], int] = {}
        self.reported = 0
        self._on_resolved = on_resolved
        self._report = report
        self._prepare = prepare
        self._max_held = max_held
        self._slots: dict[tuple[str, str], _Slots] = {}
        self._awaited = 0
        self._held = 0

    @property
    def ready(self) -> bool:
        """True when every announced message this receiver subscribes to has been received."""
        return self._awaited == 0

    @property
    def awaited(self) -> int:
        return self._awaited

    def missing(self, limit: int = 3) -> list[tuple[str, str, int]]:
        """Some announced but not yet received messages, as (sender, key, seq)."""
        out = []
        for (sender, key), slots in sorted(self._slots.items()):
            out.extend((sender, key, seq) for seq in sorted(slots.awaited))
            if len(out) >= limit:
                break
        return out[:limit]

    def reject(self, key: str, raw: bytes, reason: str, detail: str) -> None:
        """Count (and report, up to :data:`MAX_REPORTED`) one rejected payload."""
        self.rejections[(key, reason)] = self.rejections.get((key, reason), 0) + 1
        if self._report is not None and self.reported < MAX_REPORTED:
            self.reported += 1
            self._report(self.now, f"{KEY_ROOT}/{self.run_id}/{key}", raw, reason, detail)

    def offer(self, key: str, raw: bytes) -> None:
        """A payload arrived on relative ``key``; check it and hold or resolve it. Never raises."""
        try:
            env = Envelope.decode(raw, self.run_id)
        except DecodeError as exc:
            self.reject(key, raw, exc.reason, exc.detail)
            return
        if env.key != key:
            self.reject(key, raw, "key", f"envelope key {env.key!r} arrived on {key!r}")
            return
        if env.sender not in self.roster or env.sender == self.name:
            self.reject(key, raw, "sender", f"{env.sender!r} is not a sender for {self.name!r}")
            return
        slots = self._slots.get((env.sender, key))
        if slots is None:
            slots = self._slots[(env.sender, key)] = _Slots()
        crc = crc_of(raw)
        if env.seq < slots.announced_upto:
            expected = slots.awaited.get(env.seq)
            if expected is None:
                self.reject(key, raw, "stale", f"{env.sender} seq {env.seq} already received")
            elif expected != crc:
                self.reject(key, raw, "mismatch", f"{env.sender} seq {env.seq}: bytes differ from the announced ones")
            else:
                del slots.awaited[env.seq]
                self._awaited -= 1
                self._on_resolved(env, raw, self._prepare(env) if self._prepare else None)
            return
        if self._held >= self._max_held:
            self.reject(key, raw, "overflow", f"more than {self._max_held} unannounced payloads held")
            return
        slots.held.setdefault(env.seq, []).append((crc, raw, env, self._prepare(env) if self._prepare else None))
        self._held += 1

    def announce(self, announcements: Iterable[Announcement]) -> None:
        """Announcements of one tick (all senders): resolve held messages, await the others."""
        for a in announcements:
            if a.sender == self.name or not self.matcher(a.key):
                continue
            slots = self._slots.get((a.sender, a.key))
            if slots is None:
                slots = self._slots[(a.sender, a.key)] = _Slots()
            if a.first_seq != slots.announced_upto:
                raise ValueError(
                    f"announcement of {a.sender} on {a.key!r} starts at seq {a.first_seq}, "
                    f"expected {slots.announced_upto}"
                )
            for i, crc in enumerate(a.crcs):
                seq = a.first_seq + i
                chosen = None
                for held_crc, raw, env, prepared in slots.held.pop(seq, ()):
                    self._held -= 1
                    if chosen is None and held_crc == crc:
                        chosen = (env, raw, prepared)
                    else:
                        reason = "stale" if held_crc == crc else "mismatch"
                        self._reject_held(a.key, raw, prepared, reason, f"{a.sender} seq {seq}: not the announced one")
                if chosen is None:
                    slots.awaited[seq] = crc
                    self._awaited += 1
                else:
                    self._on_resolved(*chosen)
            slots.announced_upto = a.first_seq + len(a.crcs)

    def _reject_held(self, key: str, raw: bytes, prepared: Any, reason: str, detail: str) -> None:
        # A payload that was also malformed is counted under its own, more telling, reason.
        if isinstance(prepared, DecodeError):
            self.reject(key, raw, prepared.reason, prepared.detail)
        else:
            self.reject(key, raw, reason, detail)

    def finish(self, discard_from: int | None = None, granted: Mapping[str, int] | None = None) -> None:
        """End of run: every payload still held was never announced; reject it.

        ``discard_from``: the tick an aborted run stopped at. Payloads sent at or after it could never
        be announced (that tick never completed): they are dropped uncounted, so a failure does not
        show up as rejections of the survivors' last messages. ``granted`` (a run that stopped early):
        per sender, the last tick its announcements reached this receiver; later payloads are dropped
        uncounted too (their announcement was still on its way).
        """
        for (sender, key), slots in sorted(self._slots.items()):
            last = granted.get(sender, -1) if granted is not None else None
            for seq, held in sorted(slots.held.items()):
                for _crc, raw, env, prepared in held:
                    if discard_from is not None and env.tick >= discard_from:
                        continue
                    if last is not None and env.tick > last:
                        continue
                    self._reject_held(key, raw, prepared, "unannounced", f"{sender} seq {seq} was never announced")
            slots.held.clear()
        self._held = 0


def _decode_body(env: Envelope) -> Message | DecodeError:
    try:
        return decode_message(env)
    except DecodeError as exc:
        return exc


class RoleInbox:
    """A role's receiving side: resolved messages → decoded, fated by the link model, queued."""

    def __init__(
        self,
        run_id: str,
        name: str,
        subscriptions: Sequence[str],
        links: LinkModel,
        report: RejectReport | None = None,
    ):
        self.name = name
        self.links = links
        self.inbound = Inbound(run_id, name, subscriptions, self._resolved, report, _decode_body)
        self.counts: dict[str, LinkCounts] = {}
        self._pending: dict[int, list[tuple[tuple[int, str, str, int, int], Delivery]]] = {}
        self._next_tick = 0

    def _resolved(self, env: Envelope, raw: bytes, message: Message | DecodeError) -> None:
        counts = self.counts.get(env.sender)
        if counts is None:
            counts = self.counts[env.sender] = LinkCounts()
        counts.sent += 1
        ticks = link_fate(self.links, env.sender, self.name, env.key, env.seq, env.tick)
        if not ticks:
            counts.dropped += 1
        counts.copies += len(ticks)
        if isinstance(message, DecodeError):
            counts.rejected += 1
            self.inbound.reject(env.key, raw, message.reason, message.detail)
            return
        order = (env.tick, env.sender, env.key, env.seq)
        for copy, tick in enumerate(ticks):
            if tick < self._next_tick:  # the barrier makes this impossible; guard the invariant
                raise LinkModelError(f"{self.name}: delivery at tick {tick} resolved after that tick ran")
            self._pending.setdefault(tick, []).append(((*order, copy), Delivery(env, message, tick, copy)))

    def take(self, tick: int) -> list[Delivery]:
        """The inbox of ``tick``, ordered by (sent tick, sender, key, seq, copy)."""
        self._next_tick = tick + 1
        self.inbound.now = tick
        entries = self._pending.pop(tick, None)
        if not entries:
            return []
        if len(entries) > 1:
            entries.sort(key=lambda e: e[0])
        for _, d in entries:
            self.counts[d.envelope.sender].delivered += 1
        return [d for _, d in entries]

    def first_pending(self, accepts: Callable[[str], bool]) -> int:
        """The first tick not yet taken at which a delivery on a key ``accepts`` takes is scheduled
        (:data:`~coloco.bus.role.NEVER`: none)."""
        first = NEVER
        for tick, entries in self._pending.items():
            if tick < first and any(accepts(d.envelope.key) for _, d in entries):
                first = tick
        return first

    def pending(self) -> int:
        """Delivery copies scheduled for ticks not yet taken."""
        return sum(len(v) for v in self._pending.values())
