# SPDX-License-Identifier: Apache-2.0
"""The envelope every coloco message travels in, and its msgpack wire form.

A message is published on the Zenoh key ``coloco/<run_id>/<key>``; ``key`` is the relative key
(for example ``state/agent/1``). The envelope carries what the link emulation, the lockstep
barrier and the log need: the sender's role name, the sender's sequence number for that key,
the simulated tick (1 tick = 1 ms) and the wall-clock time at which it was sent.

Wire form: one msgpack map with the short keys below. A payload that is not such a map, or that
names another protocol version or run, is rejected with :class:`DecodeError` whose ``reason``
is a short stable word used to count rejections (``msgpack``, ``not-a-map``, ``field``,
``protocol``, ``run``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import msgpack

#: Version of the envelope layout; bumped on any incompatible change.
PROTOCOL_VERSION = 1

#: Zenoh key prefix of every run.
KEY_ROOT = "coloco"

_FIELDS: dict[str, type | tuple[type, ...]] = {
    "p": int,
    "run": str,
    "key": str,
    "src": str,
    "seq": int,
    "tick": int,
    "wall": int,
    "type": str,
    "ver": int,
    "body": dict,
}


class DecodeError(ValueError):
    """A payload that is not a valid coloco envelope; ``reason`` is a short stable word."""

    def __init__(self, reason: str, detail: str):
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail


@dataclass(frozen=True)
class Envelope:
    """One message as sent.

    Attributes:
        run_id: the run this message belongs to.
        key: relative key, e.g. ``state/agent/1``.
        sender: role name of the publisher, e.g. ``simhost``, ``supervisor``, ``agent/1``.
        seq: sender's sequence number on this key, 0, 1, 2, … (per (sender, key)).
        tick: simulated tick at which it was sent (1 tick = 1 ms of simulated time).
        wall_ns: wall-clock send time, ns since the Unix epoch (informative only).
        type: message type name, e.g. ``coloco/AgentState``.
        version: version of that message type's schema.
        body: the message fields (msgpack-native values only).
    """

    run_id: str
    key: str
    sender: str
    seq: int
    tick: int
    wall_ns: int
    type: str
    version: int
    body: dict[str, Any]

    def full_key(self) -> str:
        """The Zenoh key expression ``coloco/<run_id>/<key>``."""
        return f"{KEY_ROOT}/{self.run_id}/{self.key}"

    def encode(self) -> bytes:
        """The msgpack wire form."""
        return msgpack.packb(
            {
                "p": PROTOCOL_VERSION,
                "run": self.run_id,
                "key": self.key,
                "src": self.sender,
                "seq": self.seq,
                "tick": self.tick,
                "wall": self.wall_ns,
                "type": self.type,
                "ver": self.version,
                "body": self.body,
            },
            use_bin_type=True,
        )

    @staticmethod
    def decode(data: bytes, run_id: str | None = None) -> Envelope:
        """Parse a wire payload; raise :class:`DecodeError` if it is not a valid envelope.

        With ``run_id`` given, an envelope of another run is rejected (reason ``run``).
        """
        try:
            raw = msgpack.unpackb(data, raw=False, strict_map_key=True)
        except Exception as exc:  # msgpack raises several unrelated types
            raise DecodeError("msgpack", f"not msgpack ({type(exc).__name__})") from None
        fast = _well_formed(raw, run_id)
        if fast is not None:
            return fast
        if not isinstance(raw, dict):
            raise DecodeError("not-a-map", f"envelope is a {type(raw).__name__}")
        for name, kind in _FIELDS.items():
            value = raw.get(name)
            if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
                raise DecodeError("field", f"envelope field {name!r} missing or not {kind.__name__}")
        if raw["p"] != PROTOCOL_VERSION:
            raise DecodeError("protocol", f"protocol {raw['p']} (expected {PROTOCOL_VERSION})")
        if run_id is not None and raw["run"] != run_id:
            raise DecodeError("run", f"run {raw['run']!r} is not {run_id!r}")
        if raw["seq"] < 0 or raw["tick"] < 0:
            raise DecodeError("field", "negative seq or tick")
        return Envelope(
            raw["run"], raw["key"], raw["src"], raw["seq"], raw["tick"], raw["wall"],
            raw["type"], raw["ver"], raw["body"],
        )


def _well_formed(raw: Any, run_id: str | None) -> Envelope | None:
    """The envelope of an unpacked payload whose every field has exactly its builtin type (what msgpack gives for
    a well-formed envelope), of this protocol and run, with seq and tick ≥ 0; None for anything else, which
    :meth:`Envelope.decode` then checks field by field (accepting, say, an int subclass, or naming the fault).
    One pass of exact type tests instead of the per-field ``isinstance`` loop: every message a receiver or the
    recorder takes comes this way."""
    if type(raw) is not dict:
        return None
    try:
        p, run, key, src, seq, tick = raw["p"], raw["run"], raw["key"], raw["src"], raw["seq"], raw["tick"]
        wall, kind, ver, body = raw["wall"], raw["type"], raw["ver"], raw["body"]
    except KeyError:
        return None
    if not (type(p) is int and type(run) is str and type(key) is str and type(src) is str and type(seq) is int
            and type(tick) is int and type(wall) is int and type(kind) is str and type(ver) is int
            and type(body) is dict):  # fmt: skip
        return None
    if p != PROTOCOL_VERSION or (run_id is not None and run != run_id) or seq < 0 or tick < 0:
        return None
    # ``Envelope(...)`` without the frozen dataclass's ``__init__`` (one ``object.__setattr__`` per field): the
    # same ``__dict__``, in field order.
    env = object.__new__(Envelope)
    env.__dict__.update(run_id=run, key=key, sender=src, seq=seq, tick=tick, wall_ns=wall, type=kind, version=ver,
                        body=body)  # fmt: skip
    return env
