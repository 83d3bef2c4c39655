# SPDX-License-Identifier: Apache-2.0
"""Random and mutated payloads for a run's keys, each with the rejection reason docs/PROTOCOL.md
("Rejections") predicts for it at each receiver.

Envelope-level faults (not msgpack, not a map, bad fields, another protocol or run, a key or sender
that does not fit) have one reason whatever the timing. A forgery that passes them — a real
sender's name with a forged sequence number, its body valid or not — is judged against the real
traffic: ``stale`` if that sequence number was already resolved when it arrived, else held and,
once the real message is announced, rejected as ``mismatch`` (or by its body's own reason:
``type``, ``version``, ``schema``, ``nonfinite``), or ``unannounced`` at the end if the sender never
got that far.
"""

from __future__ import annotations

import bisect
import dataclasses
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, get_type_hints

import msgpack
import numpy as np

from coloco.bus.envelope import PROTOCOL_VERSION
from coloco.bus.log_reader import iter_sent
from coloco.bus.messages import REGISTRY

_FIELD_TYPES = {"p": int, "run": str, "key": str, "src": str, "seq": int, "tick": int, "wall": int, "type": str,
                "ver": int, "body": dict}  # fmt: skip
_WRONG = {int: ["7", 1.5, None, [1], True], str: [7, None, b"x", ["a"]], dict: [[1, 2], "body", 3, None]}


@dataclass
class KeyTraffic:
    """The real messages on one key of a reference run (one sender per key)."""

    key: str
    sender: str
    type: str
    version: int
    sent_ticks: list[int] = dataclasses.field(default_factory=list)  # send tick of seq 0, 1, …
    bodies: list[dict[str, Any]] = dataclasses.field(default_factory=list)  # a sample of real bodies
    raws: list[bytes] = dataclasses.field(default_factory=list)  # a sample of real wire payloads


def traffic_of(log: Path, keys: Iterable[str], sample: int = 50) -> dict[str, KeyTraffic]:
    """Per key, its sender, type and every message's send tick, from a reference run's log."""
    wanted = set(keys)
    out: dict[str, KeyTraffic] = {}
    for env, raw, _fates in iter_sent(log):
        if env.key not in wanted:
            continue
        t = out.get(env.key)
        if t is None:
            t = out[env.key] = KeyTraffic(env.key, env.sender, env.type, env.version)
        assert (env.sender, env.seq) == (t.sender, len(t.sent_ticks)), "one sender per key, seqs in order"
        t.sent_ticks.append(env.tick)
        if len(t.bodies) < sample:
            t.bodies.append(env.body)
            t.raws.append(raw)
    return out


@dataclass(frozen=True)
class Fuzz:
    """One payload to publish on relative ``key`` (at tick ``tick`` on the memory bus).

    ``reason`` is set when the envelope checks alone decide it; otherwise the payload claims
    ``sender``'s ``seq`` and ``body_reason`` is its body's own reason (None: a valid body).
    """

    key: str
    raw: bytes
    tick: int
    kind: str
    reason: str | None = None
    sender: str = ""
    seq: int = -1
    body_reason: str | None = None

    def _sender_reason(self, receiver: str, roster: frozenset[str]) -> str | None:
        if self.reason is not None:
            return self.reason
        if self.sender not in roster or self.sender == receiver:
            return "sender"
        return None

    def expected(self, receiver: str, roster: frozenset[str], sent_ticks: Callable[[str, str], list[int]]) -> str:
        """The reason on the memory bus, where a tick's injected payloads arrive before its real messages
        and after every announcement of earlier ticks."""
        fixed = self._sender_reason(receiver, roster)
        if fixed is not None:
            return fixed
        ticks = sent_ticks(self.sender, self.key)
        if self.seq < bisect.bisect_left(ticks, self.tick):
            return "stale"
        if self.body_reason is not None:
            return self.body_reason
        return "mismatch" if self.seq < len(ticks) else "unannounced"

    def possible(self, receiver: str, roster: frozenset[str], sent_ticks: Callable[[str, str], list[int]],
                 checks_bodies: bool = True) -> frozenset[str]:  # fmt: skip
        """Every reason some arrival order could give (processes: wall-clock arrival is not ordered
        against the announcements). The recorder does not decode bodies (``checks_bodies=False``)."""
        fixed = self._sender_reason(receiver, roster)
        if fixed is not None:
            return frozenset({fixed})
        announced = self.seq < len(sent_ticks(self.sender, self.key))
        held = self.body_reason if checks_bodies and self.body_reason else ("mismatch" if announced else "unannounced")
        return frozenset({"stale", "mismatch", held} if announced else {held})


def random_reason(raw: bytes) -> str:
    """What the envelope decoder must say about arbitrary bytes (msgpack's own verdict decides)."""
    try:
        obj = msgpack.unpackb(raw, raw=False, strict_map_key=True)
    except Exception:
        return "msgpack"
    return "field" if isinstance(obj, dict) else "not-a-map"


def _array_fields(type_name: str) -> list[tuple[str, int]]:
    cls = REGISTRY[type_name]
    return [(f.name, f.metadata["max_elements"]) for f in dataclasses.fields(cls) if "shape" in f.metadata]


def _float_fields(type_name: str) -> list[str]:
    cls = REGISTRY[type_name]
    hints = get_type_hints(cls)
    return [f.name for f in dataclasses.fields(cls) if "shape" not in f.metadata and hints[f.name] is float]


class Fuzzer:
    """Makes payloads for the keys of ``traffic`` (a reference run), for run ``run_id``.

    Args:
        run_id: the target run.
        traffic: per key, the reference run's real traffic.
        roster: the run's role names (forged senders are drawn from it and from outsiders).
        ticks: injection ticks are drawn from ``0 … ticks − 1``.
        seed: of every random draw.
        huge_elements: length of the rare oversized arrays (beyond every array's cap).
    """

    #: Relative frequency of each kind of payload.
    KINDS: ClassVar[dict[str, int]] = {
        "random": 10, "truncated": 10, "not-a-map": 5, "field": 10, "protocol": 4, "run": 8, "key": 5, "sender": 8,
        "forged-seq": 20, "version": 5, "type": 4, "nonfinite": 6, "schema": 8,
    }  # fmt: skip

    def __init__(self, run_id: str, traffic: dict[str, KeyTraffic], roster: Iterable[str], ticks: int, seed: int = 0,
                 huge_elements: int = 50_000):  # fmt: skip
        self.run_id = run_id
        self.traffic = traffic
        self.keys = sorted(traffic)
        self.roster = sorted(roster)
        self.ticks = ticks
        self.rng = np.random.default_rng(seed)
        self.huge_elements = huge_elements
        names = list(self.KINDS)
        weights = np.array([self.KINDS[k] for k in names], float)
        self._kinds, self._p = names, weights / weights.sum()

    def many(self, n: int) -> list[Fuzz]:
        return [self.one() for _ in range(n)]

    def one(self) -> Fuzz:
        kind = str(self.rng.choice(self._kinds, p=self._p))
        t = self.traffic[self.keys[int(self.rng.integers(len(self.keys)))]]
        tick = int(self.rng.integers(self.ticks))
        return getattr(self, "_" + kind.replace("-", "_"))(t, tick)

    # -- helpers ---------------------------------------------------------------------------------
    def _pick(self, items: list) -> Any:
        return items[int(self.rng.integers(len(items)))]

    def _envelope(self, t: KeyTraffic, tick: int, **changes: Any) -> dict[str, Any]:
        env = {"p": PROTOCOL_VERSION, "run": self.run_id, "key": t.key, "src": t.sender, "seq": self._seq(t, tick),
               "tick": tick, "wall": 0, "type": t.type, "ver": t.version, "body": dict(self._pick(t.bodies))}
        env.update(changes)  # fmt: skip
        return env

    def _seq(self, t: KeyTraffic, tick: int) -> int:
        """Near the real sender's current sequence number at ``tick`` (both sides), now and then past its end."""
        if self.rng.random() < 0.1:
            return len(t.sent_ticks) + int(self.rng.integers(1, 100))
        now = bisect.bisect_left(t.sent_ticks, tick)
        return max(0, now + int(self.rng.integers(-20, 20)))

    def _forged(self, t: KeyTraffic, tick: int, kind: str, body_reason: str | None, **changes: Any) -> Fuzz:
        env = self._envelope(t, tick, **changes)
        return Fuzz(t.key, msgpack.packb(env, use_bin_type=True), tick, kind, None, env["src"], env["seq"],
                    body_reason)  # fmt: skip

    # -- kinds -----------------------------------------------------------------------------------
    def _random(self, t: KeyTraffic, tick: int) -> Fuzz:
        raw = self.rng.bytes(int(self.rng.integers(0, 256)))
        return Fuzz(t.key, raw, tick, "random", random_reason(raw))

    def _truncated(self, t: KeyTraffic, tick: int) -> Fuzz:
        raw = self._pick(t.raws)
        return Fuzz(t.key, raw[: int(self.rng.integers(0, len(raw)))], tick, "truncated", "msgpack")

    def _not_a_map(self, t: KeyTraffic, tick: int) -> Fuzz:
        value = self._pick([[1, 2, 3], 42, "state", None, 1.5, b"\x00\x01", [self._envelope(t, tick)]])
        return Fuzz(t.key, msgpack.packb(value, use_bin_type=True), tick, "not-a-map", "not-a-map")

    def _field(self, t: KeyTraffic, tick: int) -> Fuzz:
        env = self._envelope(t, tick)
        name = self._pick(list(_FIELD_TYPES))
        roll = self.rng.random()
        if roll < 0.3:
            del env[name]
        elif roll < 0.4:
            env[self._pick(["seq", "tick"])] = -int(self.rng.integers(1, 1000))
        else:
            env[name] = self._pick(_WRONG[_FIELD_TYPES[name]])
        return Fuzz(t.key, msgpack.packb(env, use_bin_type=True), tick, "field", "field")

    def _protocol(self, t: KeyTraffic, tick: int) -> Fuzz:
        env = self._envelope(t, tick, p=int(self.rng.integers(2, 100)))
        return Fuzz(t.key, msgpack.packb(env, use_bin_type=True), tick, "protocol", "protocol")

    def _run(self, t: KeyTraffic, tick: int) -> Fuzz:
        env = self._envelope(t, tick, run=self._pick(["other-run", self.run_id + "x", "", "coloco"]))
        return Fuzz(t.key, msgpack.packb(env, use_bin_type=True), tick, "run", "run")

    def _key(self, t: KeyTraffic, tick: int) -> Fuzz:
        other = self._pick([k for k in self.keys if k != t.key] + ["nope/key"])
        env = self._envelope(t, tick, key=other)
        return Fuzz(t.key, msgpack.packb(env, use_bin_type=True), tick, "key", "key")

    def _sender(self, t: KeyTraffic, tick: int) -> Fuzz:
        src = self._pick([*self.roster, "intruder", "agent/99", "_recorder"])
        return self._forged(t, tick, "sender", None, src=src)

    def _forged_seq(self, t: KeyTraffic, tick: int) -> Fuzz:
        return self._forged(t, tick, "forged-seq", None)

    def _version(self, t: KeyTraffic, tick: int) -> Fuzz:
        return self._forged(t, tick, "version", "version", ver=t.version + int(self.rng.integers(1, 9)))

    def _type(self, t: KeyTraffic, tick: int) -> Fuzz:
        return self._forged(t, tick, "type", "type", type=self._pick(["coloco/Nope", "coloco/agentstate", ""]))

    def _nonfinite(self, t: KeyTraffic, tick: int) -> Fuzz:
        body = dict(self._pick(t.bodies))
        bad = self._pick([float("nan"), float("inf"), -float("inf")])
        arrays, floats = _array_fields(t.type), _float_fields(t.type)
        if floats and (not arrays or self.rng.random() < 0.3):
            body[self._pick(floats)] = bad
        else:
            name = self._pick(arrays)[0]
            flat = np.asarray(body[name], float).copy()
            flat.flat[int(self.rng.integers(flat.size))] = bad
            body[name] = flat.tolist()
        return self._forged(t, tick, "nonfinite", "nonfinite", body=body)

    def _schema(self, t: KeyTraffic, tick: int) -> Fuzz:
        body = dict(self._pick(t.bodies))
        roll = self.rng.random()
        if roll < 0.25:
            body["extra"] = 1
        elif roll < 0.5:
            del body[self._pick(sorted(body))]
        elif roll < 0.75:
            body[self._pick(sorted(body))] = {"not": "a value of any field"}
        else:  # an array beyond its element cap; rarely a huge one
            name, cap = self._pick(_array_fields(t.type))
            size = self.huge_elements if self.rng.random() < 0.02 else cap + 1 + int(self.rng.integers(0, 100))
            body[name] = [0.0] * size
        return self._forged(t, tick, "schema", "schema", body=body)
