# SPDX-License-Identifier: Apache-2.0
"""The envelope and message decoders' exact-type paths (:func:`coloco.bus.envelope._well_formed`,
:func:`coloco.bus.messages._plain_values`) against the per-field checks they stand in front of.

For every registered message type, valid bodies and a catalogue of faulty ones (wrong types, bools and int
subclasses where ints go, non-finite numbers, wrong shapes, oversized arrays and strings, unknown and missing
fields) decode the same way with and without the fast paths: the same message (same ``__dict__``, same value
types) or the same :class:`DecodeError` (reason and detail). The same for envelopes.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Iterator
from typing import Any

import msgpack
import numpy as np
import pytest

import coloco.bus.protocol  # noqa: F401  (registers the message types)
from coloco.bus import envelope as envelope_module
from coloco.bus import messages as messages_module
from coloco.bus.envelope import PROTOCOL_VERSION, DecodeError, Envelope
from coloco.bus.messages import REGISTRY, Message


class _Seven(int):
    """An int subclass: the per-field checks accept it where an int goes, the exact-type path passes it on."""


class _Colour(enum.IntEnum):
    RED = 3


def _checked_only(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(messages_module, "_plain_values", lambda cls, body: None)
    monkeypatch.setattr(envelope_module, "_well_formed", lambda raw, run_id: None)


def _outcome(fn: Callable[[], Any]) -> Any:
    """What ``fn`` returns, as comparable parts, or the exception it raises (type, reason, detail / text)."""
    try:
        value = fn()
    except DecodeError as exc:
        return ("DecodeError", exc.reason, exc.detail)
    except Exception as exc:  # an unexpected error must be the same one both ways
        return (type(exc).__name__, str(exc))
    parts = value.__dict__ if hasattr(value, "__dict__") else {}
    return (type(value).__name__, [(k, type(v).__name__, _plain(v)) for k, v in parts.items()])


def _plain(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return (v.dtype.str, v.shape, v.tolist())
    if isinstance(v, dict):
        return sorted((k, type(x).__name__, _plain(x)) for k, x in v.items())
    return v


def _both(monkeypatch: pytest.MonkeyPatch, fn: Callable[[], Any]) -> tuple[Any, Any]:
    fast = _outcome(fn)
    with monkeypatch.context() as m:
        _checked_only(m)
        checked = _outcome(fn)
    return fast, checked


def _valid_body(cls: type[Message], rng: np.random.Generator) -> dict[str, Any]:
    plan = messages_module._plan(cls)
    assert plan is not None, f"{cls.TYPE}: a field type the exact-type path does not know"
    body: dict[str, Any] = {}
    for name, kind, shape, _cap in plan[1]:
        if kind == messages_module._ARRAY:
            dims = [3 if s == -1 else s for s in shape]
            body[name] = rng.normal(size=dims).tolist()
        elif kind == messages_module._FLOAT:
            body[name] = float(rng.normal())
        elif kind == messages_module._INT:
            body[name] = int(rng.integers(0, 1000))
        elif kind == messages_module._BOOL:
            body[name] = bool(rng.integers(0, 2))
        else:
            body[name] = "ok"
    return body


def _faults(cls: type[Message], body: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """Bodies that differ from a valid one in one place."""
    plan = messages_module._plan(cls)
    assert plan is not None
    yield {**body, "extra": 1}
    for name, kind, shape, cap in plan[1]:
        rest = {k: v for k, v in body.items() if k != name}
        yield rest
        yield {**rest, name + "_": body[name]}
        scalars: list[Any] = [None, "7", b"x", [1.0], {"a": 1}, True, _Seven(7), _Colour.RED, 2.5, 7, math.nan,
                              math.inf, -math.inf, np.float64(1.5), "x" * 257, "ok", 10**30]  # fmt: skip
        if kind == messages_module._ARRAY:
            value = body[name]
            flat = [float(x) for x in np.ravel(value)]
            arrays: list[Any] = [(), tuple(flat), flat, [flat], [[1.0, 2.0], [3.0]], [1.0, "2"], ["1.5", "2"],
                                 [1.0, None], [math.nan] * len(flat), [math.inf], [True, False], [1, 2, 3],
                                 [10**400], [0.0] * (cap + 1), [[0.0] * 3] * (cap // 3 + 1), 1.0, None]  # fmt: skip
            if len(shape) == 2:
                arrays += [[[*row, 0.0] for row in value], value[:-1], [[math.nan] * len(value[0])] * len(value)]
            for a in arrays + scalars[:5]:
                yield {**body, name: a}
        else:
            for s in scalars:
                yield {**body, name: s}


@pytest.mark.parametrize("type_name", sorted(REGISTRY))
def test_every_message_type_decodes_the_same_with_and_without_the_exact_type_path(
        type_name: str, monkeypatch: pytest.MonkeyPatch) -> None:  # fmt: skip
    cls = REGISTRY[type_name]
    rng = np.random.default_rng(abs(hash(type_name)) % 2**32)
    for _ in range(5):
        body = _valid_body(cls, rng)
        fast, checked = _both(monkeypatch, lambda body=body: cls.from_body(body))
        assert fast == checked
        assert fast[0] == cls.__name__, fast  # a valid body decodes
        # and through the wire: msgpack gives exactly these builtin types
        raw = msgpack.packb(body, use_bin_type=True)
        again = msgpack.unpackb(raw, raw=False)
        assert _both(monkeypatch, lambda again=again: cls.from_body(again)) == (fast, fast)
    faults = list(_faults(cls, body))
    assert len(faults) > 20
    for bad in faults:
        fast, checked = _both(monkeypatch, lambda bad=bad: cls.from_body(bad))
        assert fast == checked, (type_name, bad)


def test_a_decoded_message_is_the_constructed_one() -> None:
    """The exact-type path builds the instance without ``__init__``: the same ``__dict__``, equal, frozen."""
    cls = REGISTRY["coloco/FullState"]
    body = _valid_body(cls, np.random.default_rng(0))
    m = cls.from_body(body)
    built = cls(**{k: np.array(v) if isinstance(v, list) else v for k, v in body.items()})
    assert list(m.__dict__) == list(built.__dict__)
    assert m == built
    with pytest.raises(AttributeError):
        m.tick = 3  # type: ignore[misc]


def test_a_message_type_with_post_init_is_refused() -> None:
    with pytest.raises(TypeError, match="__post_init__"):

        @messages_module.message
        class _Odd(Message):
            TYPE = "coloco/test/Odd"
            x: int

            def __post_init__(self) -> None:
                pass


_ENVELOPE = {"p": PROTOCOL_VERSION, "run": "r1", "key": "state/agent/1", "src": "simhost", "seq": 3, "tick": 7,
             "wall": 123, "type": "coloco/AgentState", "ver": 1, "body": {"agent": 1}}  # fmt: skip


def _envelope_faults() -> Iterator[Any]:
    yield [1, 2]
    yield "envelope"
    yield {**_ENVELOPE, "extra": 1}
    for name, value in _ENVELOPE.items():
        yield {k: v for k, v in _ENVELOPE.items() if k != name}
        for wrong in (None, "7", 7, 1.5, True, False, _Seven(2), _Colour.RED, [1], {"a": 1}, -1, b"x"):
            if wrong != value or type(wrong) is not type(value):
                yield {**_ENVELOPE, name: wrong}
    yield {**_ENVELOPE, "p": PROTOCOL_VERSION + 1}
    yield {**_ENVELOPE, "run": "r2"}
    yield {**_ENVELOPE, "seq": -1}
    yield {**_ENVELOPE, "tick": -1}


@pytest.mark.parametrize("run_id", [None, "r1"])
def test_envelopes_decode_the_same_with_and_without_the_exact_type_path(
        run_id: str | None, monkeypatch: pytest.MonkeyPatch) -> None:  # fmt: skip
    ok = msgpack.packb(_ENVELOPE, use_bin_type=True)
    fast, checked = _both(monkeypatch, lambda: Envelope.decode(ok, run_id))
    assert fast == checked and fast[0] == "Envelope"
    assert Envelope.decode(ok, run_id) == Envelope("r1", "state/agent/1", "simhost", 3, 7, 123,
                                                   "coloco/AgentState", 1, {"agent": 1})  # fmt: skip
    for bad in _envelope_faults():
        raw = msgpack.packb(bad, use_bin_type=True, default=int)
        fast, checked = _both(monkeypatch, lambda raw=raw: Envelope.decode(raw, run_id))
        assert fast == checked, bad
    for garbage in (b"", b"\xc1", b"\x81\xa1p"):
        fast, checked = _both(monkeypatch, lambda garbage=garbage: Envelope.decode(garbage, run_id))
        assert fast == checked and fast[:2] == ("DecodeError", "msgpack")
