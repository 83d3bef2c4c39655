# SPDX-License-Identifier: Apache-2.0
"""The lockstep barrier's control messages and their keys under ``coloco/<run_id>/``.

Participant → conductor (``<name>`` is the role name, or ``_recorder``):

- ``_clock/hello/<name>``  :class:`Hello` — joined, with its subscriptions (repeated until go 0).
- ``_clock/done/_recorder`` :class:`Done` — the recorder's acknowledgement: every message of ticks
  ``≤ tick`` is recorded (also read by the roles, which stay within ``Go.window`` ticks of it).
- ``_clock/fail/<name>``   :class:`Fail` — the role raised or gave up; the run ends.
- ``_clock/bye/<name>``    :class:`Bye` — closed cleanly: summary and counts.
- ``_clock/rejected/<name>`` :class:`Rejected` — one rejected payload, for the recorder's log.

Role → the other roles, every tick it grants (peer to peer; in a relayed run on ``@clock/done/<name>``
instead, to the conductor only, which relays it in a go). These keys start with a verbatim chunk
(``@clock``), which no wildcard matches: the recorder's ``**`` never sees them.

- ``@clock/grant/<name>``  :class:`Done` — a grant: ticks up to ``tick`` done, the
  :class:`Announcement` s of every message published since the previous grant, whether the role
  finished, and its promises (per receiver, the first tick it may publish on that receiver's keys;
  per receiver subscription where that is later). Sent by the roles that may end the run and by those
  that promise nothing.
- ``@clock/to/<receiver>/<name>`` :class:`Done` — the grant of a role that promises, for one receiver, sent
  only when that receiver can use it: news on its keys since its previous grant (their announcements, and
  only those), a promise that lets it run further, or ``_GRANT_EVERY`` ticks since its previous grant.

Role → conductor and recorder (the run's log and progress, off the critical path):

- ``_clock/tick/<name>``   :class:`Done` — a digest: the role's grant at most every ``DIGEST_EVERY`` ticks
  (and always its last, a finishing one and one before a failure), with the announcements of everything
  published since the previous digest and their wire bytes (the recorder subscribes to no data key:
  this is how every message reaches the log; a log-only one, on a key no role subscribes to, is never
  put on its key at all); no promises.

Conductor → participants:

- ``_clock/go``     :class:`Go` — go 0 with the roster (start), or stop (end of run, or abort); in a
  relayed run (``Go.relay``) also go 1, 2, …, each carrying the grants received since the previous one
  (re-encoded: one msgpack map per go, each grant a map inside it).
- ``_clock/finish`` :class:`Finish` — to the recorder: every role has said bye; close the log.

Liveliness tokens: ``_alive/<name>`` per participant, ``_alive/_conductor`` for the hub.

Every payload is one msgpack map; :func:`decode` checks it field by field and raises
:class:`~coloco.bus.envelope.DecodeError` (reason ``control``), so garbage on these keys is
counted and ignored, never fatal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import msgpack

from coloco.bus.envelope import DecodeError
from coloco.bus.scheduler import Announcement

CLOCK = "_clock"
HELLO = f"{CLOCK}/hello/"
DONE = f"{CLOCK}/done/"
FAIL = f"{CLOCK}/fail/"
BYE = f"{CLOCK}/bye/"
REJECTED = f"{CLOCK}/rejected/"
GO = f"{CLOCK}/go"
FINISH = f"{CLOCK}/finish"
TICK = f"{CLOCK}/tick/"
#: Verbatim first chunk: keys under it are matched only by expressions naming it (never by ``**``).
VERBATIM = "@clock"
GRANT = f"{VERBATIM}/grant/"
#: ``@clock/to/<receiver>/<sender>``: a grant for one receiver (``<receiver>`` escaped by :func:`chunk_of`).
TO = f"{VERBATIM}/to/"
RELAYED = f"{VERBATIM}/done/"
#: A role digests its grants for the conductor and the recorder at most this many ticks apart: a tenth of the
#: receptions of every grant, and an aborted run's log ends at most this many ticks before its roles stopped.
DIGEST_EVERY = 10
ALIVE = "_alive/"
CONDUCTOR = "_conductor"
RECORDER = "_recorder"

#: Largest raw payload quoted in a :class:`Rejected` report (bytes); longer ones are cut.
MAX_QUOTED = 4096


def chunk_of(name: str) -> str:
    """A role name as one key chunk (``agent/1`` → ``agent%2F1``; injective: ``%`` is escaped first)."""
    return name.replace("%", "%25").replace("/", "%2F")


@dataclass(frozen=True)
class Hello:
    index: int  # position of the participant's spec in the launch (-1 if not launched by one)
    pid: int
    kind: str  # "role" or "recorder"
    subscriptions: tuple[str, ...]
    may_finish: bool = True  # False: the role's class does not override Role.finished (it never ends the run)


@dataclass(frozen=True)
class Go:
    tick: int
    announcements: tuple[Announcement, ...]  # messages published at tick - 1
    roster: tuple[tuple[str, tuple[str, ...]], ...] = ()  # (role, subscriptions); only in go 0
    stop: bool = False  # do not run ``tick``: resolve the announcements, then close
    abort: str = ""  # why the run is stopping early ("" = normal end)
    finishers: tuple[str, ...] = ()  # go 0: the roles that may end the run (their every grant is awaited)
    limit: int = 0  # go 0: tick limit (0 = none): no role runs tick ``limit``
    window: int = 0  # go 0: most ticks a role may run beyond the recorder's acknowledgement (0 = no recorder)
    relay: bool = False  # go 0: roles grant to the conductor (``@clock/done/<name>``), which relays them in gos
    grants: tuple[tuple[str, Done], ...] = ()  # go 1, 2, … of a relayed run: (role, one of its grants)


@dataclass(frozen=True)
class Done:
    tick: int
    announcements: tuple[Announcement, ...]  # this participant's messages since its previous grant
    finished: bool = False
    promises: tuple[tuple[str, int], ...] = ()  # (receiver, first tick it may publish on its keys), if > tick + 1
    #: (receiver, one of its subscriptions, first tick it may publish on that expression), if later than the
    #: receiver's promise above (its least over the receiver's subscriptions).
    key_promises: tuple[tuple[str, str, int], ...] = ()
    #: Messages it carries: (relative key, wire bytes) of each, announced in it. A digest carries every message
    #: published since the previous one (how the recorder gets them: it subscribes to no data key); a grant for
    #: one receiver, in a mesh, the messages only that receiver subscribes to (instead of a put on their keys).
    payloads: tuple[tuple[str, bytes], ...] = ()
    #: A grant for a role that may end the run (whose every tick its receivers need before they run the next):
    #: the first of its ticks the sender needs to have been granted, at the latest once it gets there — the tick
    #: before the first one at which the sender may publish anything (its least promise to any role). Until
    #: then that role grants the sender only with news for it (and every ``_GRANT_EVERY`` ticks). 0: every tick.
    need: int = 0


@dataclass(frozen=True)
class Fail:
    tick: int
    reason: str
    detail: str = ""


@dataclass(frozen=True)
class Bye:
    ticks: int
    summary: dict[str, Any]
    rejections: tuple[tuple[str, str, int], ...]  # (key, reason, count)
    links: tuple[tuple[str, tuple[int, ...]], ...]  # (sender, LinkCounts.as_list())
    reports: int  # Rejected reports published
    cpu_s: float = 0.0  # CPU seconds of the whole process (every thread) from go 0 to the bye
    switches: int = 0  # voluntary context switches of the whole process from go 0 to the bye
    tick_cpu_s: float = 0.0  # thread CPU seconds of the role's on_tick calls (0 for the recorder)


@dataclass(frozen=True)
class Rejected:
    tick: int
    full_key: str
    raw: bytes
    reason: str
    detail: str


@dataclass(frozen=True)
class Finish:
    reports: dict[str, int] = field(default_factory=dict)  # per role, Rejected reports sent


def _pack(obj: Any) -> bytes:
    return msgpack.packb(obj, use_bin_type=True)


def _anns_out(anns: tuple[Announcement, ...], with_sender: bool) -> list[list[Any]]:
    if with_sender:
        return [[a.sender, a.key, a.first_seq, list(a.crcs)] for a in anns]
    return [[a.key, a.first_seq, list(a.crcs)] for a in anns]


def _done_map(msg: Done) -> dict[str, Any]:
    out: dict[str, Any] = {"tick": msg.tick, "ann": _anns_out(msg.announcements, False), "fin": msg.finished}
    if msg.promises:
        out["prom"] = [[n, t] for n, t in msg.promises]
    if msg.key_promises:
        out["kprom"] = [[n, k, t] for n, k, t in msg.key_promises]
    if msg.payloads:
        out["raw"] = [[k, b] for k, b in msg.payloads]
    if msg.need:
        out["need"] = msg.need
    return out


def encode(msg: Hello | Go | Done | Fail | Bye | Rejected | Finish) -> bytes:
    """Wire bytes of a control message."""
    if isinstance(msg, Go):
        return _pack({"tick": msg.tick, "ann": _anns_out(msg.announcements, True),
                      "roster": [[n, list(s)] for n, s in msg.roster], "stop": msg.stop, "abort": msg.abort,
                      "fins": list(msg.finishers), "limit": msg.limit, "win": msg.window, "relay": msg.relay,
                      "grants": [[n, _done_map(g)] for n, g in msg.grants]})
    if isinstance(msg, Done):
        return _pack(_done_map(msg))
    if isinstance(msg, Hello):
        return _pack({"index": msg.index, "pid": msg.pid, "kind": msg.kind, "subs": list(msg.subscriptions),
                      "fin": msg.may_finish})
    if isinstance(msg, Fail):
        return _pack({"tick": msg.tick, "reason": msg.reason, "detail": msg.detail})
    if isinstance(msg, Bye):
        return _pack({"ticks": msg.ticks, "summary": msg.summary, "rej": [list(r) for r in msg.rejections],
                      "links": [[s, list(c)] for s, c in msg.links], "reports": msg.reports, "cpu": msg.cpu_s,
                      "csw": msg.switches, "tcpu": msg.tick_cpu_s})
    if isinstance(msg, Rejected):
        return _pack({"tick": msg.tick, "key": msg.full_key, "raw": msg.raw[:MAX_QUOTED],
                      "reason": msg.reason, "detail": msg.detail})
    if isinstance(msg, Finish):
        return _pack({"reports": msg.reports})
    raise TypeError(f"not a control message: {msg!r}")


def _bad(what: str) -> DecodeError:
    return DecodeError("control", what)


def _map(data: bytes | dict[str, Any], fields: dict[str, type | tuple[type, ...]]) -> dict[str, Any]:
    """The msgpack map ``data`` (or one already unpacked), its ``fields`` checked."""
    if isinstance(data, dict):
        raw = data
    else:
        try:
            raw = msgpack.unpackb(data, raw=False, strict_map_key=True)
        except Exception as exc:  # msgpack raises several unrelated types
            raise _bad(f"not msgpack ({type(exc).__name__})") from None
    if not isinstance(raw, dict):
        raise _bad("not a map")
    for name, kind in fields.items():
        value = raw.get(name)
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            raise _bad(f"field {name!r} missing or of the wrong type")
    return raw


def _int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def _str_list(v: Any) -> bool:
    return isinstance(v, list) and all(isinstance(s, str) for s in v)


def _anns_in(items: list[Any], sender: str | None) -> tuple[Announcement, ...]:
    out = []
    for item in items:
        if not isinstance(item, list) or len(item) != (3 if sender is not None else 4):
            raise _bad("bad announcement")
        s, rest = (sender, item) if sender is not None else (item[0], item[1:])
        key, first, crcs = rest
        if not isinstance(s, str) or not isinstance(key, str) or not _int(first) or not isinstance(crcs, list):
            raise _bad("bad announcement")
        if not crcs or not all(_int(c) for c in crcs):
            raise _bad("bad announcement CRCs")
        out.append(Announcement(s, key, first, tuple(crcs)))
    return tuple(out)


def decode_go(data: bytes) -> Go:
    raw = _map(data, {"tick": int, "ann": list, "roster": list, "stop": bool, "abort": str})
    roster = []
    for entry in raw["roster"]:
        if not (isinstance(entry, list) and len(entry) == 2 and isinstance(entry[0], str) and _str_list(entry[1])):
            raise _bad("bad roster entry")
        roster.append((entry[0], tuple(entry[1])))
    fins, limit, window = raw.get("fins", []), raw.get("limit", 0), raw.get("win", 0)
    relay, grants = raw.get("relay", False), raw.get("grants", [])
    if not _str_list(fins) or not _int(limit) or not _int(window) or not isinstance(relay, bool):
        raise _bad("bad go 0 fields")
    if not isinstance(grants, list) or not all(
        isinstance(g, list) and len(g) == 2 and isinstance(g[0], str) and isinstance(g[1], dict) for g in grants
    ):
        raise _bad("bad relayed grants")
    return Go(raw["tick"], _anns_in(raw["ann"], None), tuple(roster), raw["stop"], raw["abort"], tuple(fins), limit,
              window, relay, tuple((n, decode_done(g, n)) for n, g in grants))


def decode_done(data: bytes | dict[str, Any], sender: str) -> Done:
    """A grant (or acknowledgement) of ``sender``: its wire bytes, or its map inside a relayed go."""
    raw = _map(data, {"tick": int, "ann": list, "fin": bool})
    promises = []
    for entry in raw.get("prom", []):
        if not (isinstance(entry, list) and len(entry) == 2 and isinstance(entry[0], str) and _int(entry[1])):
            raise _bad("bad promise")
        promises.append((entry[0], entry[1]))
    key_promises = []
    for entry in raw.get("kprom", []):
        if not (isinstance(entry, list) and len(entry) == 3 and isinstance(entry[0], str)
                and isinstance(entry[1], str) and _int(entry[2])):  # fmt: skip
            raise _bad("bad key promise")
        key_promises.append((entry[0], entry[1], entry[2]))
    payloads = []
    for entry in raw.get("raw", []):
        if not (isinstance(entry, list) and len(entry) == 2 and isinstance(entry[0], str)
                and isinstance(entry[1], bytes)):  # fmt: skip
            raise _bad("bad log-only payload")
        payloads.append((entry[0], entry[1]))
    need = raw.get("need", 0)
    if not _int(need):
        raise _bad("bad need")
    return Done(raw["tick"], _anns_in(raw["ann"], sender), raw["fin"], tuple(promises), tuple(key_promises),
                tuple(payloads), need)


def decode_hello(data: bytes) -> Hello:
    raw = _map(data, {"index": int, "pid": int, "kind": str, "subs": list})
    may_finish = raw.get("fin", True)
    if raw["kind"] not in ("role", "recorder") or not _str_list(raw["subs"]) or not isinstance(may_finish, bool):
        raise _bad("bad hello")
    return Hello(raw["index"], raw["pid"], raw["kind"], tuple(raw["subs"]), may_finish)


def decode_fail(data: bytes) -> Fail:
    raw = _map(data, {"tick": int, "reason": str, "detail": str})
    return Fail(raw["tick"], raw["reason"], raw["detail"])


def decode_bye(data: bytes) -> Bye:
    raw = _map(data, {"ticks": int, "summary": dict, "rej": list, "links": list, "reports": int})
    rej = []
    for r in raw["rej"]:
        if not (isinstance(r, list) and len(r) == 3 and isinstance(r[0], str) and isinstance(r[1], str) and _int(r[2])):
            raise _bad("bad rejection count")
        rej.append((r[0], r[1], r[2]))
    links = []
    for entry in raw["links"]:
        if not (isinstance(entry, list) and len(entry) == 2 and isinstance(entry[0], str)
                and isinstance(entry[1], list) and len(entry[1]) == 5 and all(_int(c) for c in entry[1])):
            raise _bad("bad link counts")
        links.append((entry[0], tuple(entry[1])))
    cpu, switches, tick_cpu = raw.get("cpu", 0.0), raw.get("csw", 0), raw.get("tcpu", 0.0)
    for seconds in (cpu, tick_cpu):
        if isinstance(seconds, bool) or not isinstance(seconds, int | float) or not math.isfinite(seconds) \
                or seconds < 0:  # fmt: skip
            raise _bad("bad cpu seconds")
    if not _int(switches):
        raise _bad("bad context switch count")
    return Bye(raw["ticks"], raw["summary"], tuple(rej), tuple(links), raw["reports"], float(cpu), switches,
               float(tick_cpu))


def decode_rejected(data: bytes) -> Rejected:
    raw = _map(data, {"tick": int, "key": str, "raw": bytes, "reason": str, "detail": str})
    return Rejected(raw["tick"], raw["key"], raw["raw"], raw["reason"], raw["detail"])


def decode_finish(data: bytes) -> Finish:
    raw = _map(data, {"reports": dict})
    if not all(isinstance(k, str) and _int(v) for k, v in raw["reports"].items()):
        raise _bad("bad finish")
    return Finish(dict(raw["reports"]))
