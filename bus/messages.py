# SPDX-License-Identifier: Apache-2.0
"""Typed, versioned message schemas carried in an :class:`~coloco.bus.envelope.Envelope` body.

A message type is a frozen dataclass deriving from :class:`Message` with a ``TYPE`` name and a
``VERSION``. Its fields are ``int``, ``float``, ``str``, ``bool`` or numpy arrays declared with
:func:`array_field` (shape with ``-1`` for free dimensions, an element cap). Decoding checks
every field: wrong types, wrong shapes, oversized arrays and non-finite numbers are rejected
with a :class:`~coloco.bus.envelope.DecodeError` whose ``reason`` is one of ``type``,
``version``, ``schema``, ``nonfinite`` — so a bad message is counted, never crashes a role.

Register a new type with the :func:`message` decorator; docs/PROTOCOL.md lists them all.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, ClassVar, TypeVar, get_type_hints

import numpy as np

from coloco.bus.envelope import DecodeError, Envelope

#: Registered message types by ``TYPE`` name.
REGISTRY: dict[str, type[Message]] = {}

M = TypeVar("M", bound="Message")

#: Largest array accepted by default (elements).
DEFAULT_MAX_ELEMENTS = 4096
#: Longest string field a message may carry (characters).
MAX_STRING_CHARS = 256


@dataclasses.dataclass(frozen=True)
class Tolerance:
    """How closely a replayed float field must match the recorded one: ``|replayed − recorded| ≤ abs_tol``.

    Attributes:
        abs_tol: the bound, in ``unit``; 0 where the value cannot depend on floating-point paths.
        unit: the field's unit.
        modulo: a subspace the comparison leaves out, resolved by the replay (``"bars"``: COP shifts
            along the bars, which move no COM and change only the bar forces; docs/LOGS.md).
    """

    abs_tol: float
    unit: str
    modulo: str = ""


def bounds(**fields: Tolerance) -> Mapping[str, Tolerance]:
    """A message type's ``REPLAY_TOLERANCE``, read-only: ``bounds(com=Tolerance(1e-9, "m"), ...)``."""
    return MappingProxyType(fields)


def array_field(shape: tuple[int, ...], max_elements: int = DEFAULT_MAX_ELEMENTS, unit: str = "") -> Any:
    """Declare a float array field of ``shape`` (``-1`` = any length) with an element cap."""
    return dataclasses.field(metadata={"shape": shape, "max_elements": max_elements, "unit": unit})


def message(cls: type[M]) -> type[M]:
    """Class decorator: make ``cls`` a frozen dataclass and register it by ``TYPE``."""
    if "__post_init__" in vars(cls):
        raise TypeError(f"message type {cls.TYPE!r}: no __post_init__ (received messages are built without __init__)")
    cls = dataclasses.dataclass(frozen=True, eq=False)(cls)
    if cls.TYPE in REGISTRY:
        raise ValueError(f"message type {cls.TYPE!r} registered twice")
    REGISTRY[cls.TYPE] = cls
    return cls


class Message:
    """Base of all message types."""

    TYPE: ClassVar[str] = ""
    VERSION: ClassVar[int] = 1
    #: Fields holding wall-clock measurements: they can never repeat, so replay does not compare them.
    WALL_CLOCK: ClassVar[frozenset[str]] = frozenset()
    #: Replay bounds of the float fields not in ``WALL_CLOCK`` (every one is listed; docs/LOGS.md says why).
    REPLAY_TOLERANCE: ClassVar[Mapping[str, Tolerance]] = MappingProxyType({})
    #: Integer fields that count a solver's work: they follow the floating-point path, not the behaviour,
    #: so replay reports them and compares them only when asked for an exact replay.
    SOLVER_PATH: ClassVar[frozenset[str]] = frozenset()

    def to_body(self) -> dict[str, Any]:
        """The msgpack-native body (arrays become nested lists)."""
        return self.checked_body()[0]

    def checked_body(self) -> tuple[dict[str, Any], str | None]:
        """:meth:`to_body` and the first float or array field holding NaN or ±Inf (None if none), in one pass."""
        body: dict[str, Any] = {}
        bad: str | None = None
        for f, is_array, is_float in _kinds(type(self)):
            value = getattr(self, f.name)
            if is_array:
                arr = np.asarray(value, float)
                listed = body[f.name] = arr.tolist()
                if bad is None and not _finite(listed, arr):
                    bad = f.name
            else:
                body[f.name] = value
                if is_float and bad is None and isinstance(value, (float, np.floating)) and not math.isfinite(value):
                    bad = f.name
        return body, bad

    @classmethod
    def from_body(cls: type[M], body: dict[str, Any]) -> M:
        """Validate a body and build the message; raise :class:`DecodeError` if it does not fit."""
        values = _plain_values(cls, body)
        if values is not None:
            return _built(cls, values)
        hints = _hints(cls)
        fields, names = _fields(cls)
        extra = body.keys() - names
        if extra:
            raise DecodeError("schema", f"{cls.TYPE}: unknown field {sorted(extra)[0]!r}")
        values: dict[str, Any] = {}
        for f in fields:
            if f.name not in body:
                raise DecodeError("schema", f"{cls.TYPE}: missing field {f.name!r}")
            values[f.name] = _check_field(cls.TYPE, f, hints[f.name], body[f.name])
        return cls(**values)

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return self.to_body() == other.to_body()  # type: ignore[union-attr]

    __hash__ = None  # type: ignore[assignment]


@functools.cache
def _fields(cls: type) -> tuple[tuple[dataclasses.Field, ...], frozenset[str]]:
    """A message class's fields and their names (cached: ``dataclasses.fields`` costs ~5 µs a call)."""
    fields = dataclasses.fields(cls)
    return fields, frozenset(f.name for f in fields)


@functools.cache
def _kinds(cls: type) -> tuple[tuple[dataclasses.Field, bool, bool], ...]:
    """A message class's fields with (is an array, is a float)."""
    hints = _hints(cls)
    return tuple((f, "shape" in f.metadata, hints[f.name] is float) for f in _fields(cls)[0])


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    """Resolved field annotations of a message class (cached: resolving them costs ~50 µs)."""
    return get_type_hints(cls)


_ARRAY, _BOOL, _INT, _FLOAT, _STR = range(5)
_SCALAR_KINDS = {bool: _BOOL, int: _INT, float: _FLOAT, str: _STR}


@functools.cache
def _plan(cls: type) -> tuple[frozenset[str], tuple[tuple[str, int, tuple[int, ...], int], ...]] | None:
    """A message class's field names and, per field in order, (name, kind, shape, element cap); None if a field
    has a type :func:`_check_field` does not support (its programming error is raised there)."""
    hints = _hints(cls)
    fields, names = _fields(cls)
    steps = []
    for f in fields:
        if "shape" in f.metadata:
            steps.append((f.name, _ARRAY, tuple(f.metadata["shape"]), int(f.metadata["max_elements"])))
        elif hints[f.name] in _SCALAR_KINDS:
            steps.append((f.name, _SCALAR_KINDS[hints[f.name]], (), 0))
        else:
            return None
    return names, tuple(steps)


def _plain_values(cls: type, body: dict[str, Any]) -> dict[str, Any] | None:
    """The field values of a body that fits ``cls`` with every value of exactly its builtin type (what msgpack
    gives for a well-formed message) — the values :meth:`Message.from_body`'s field checks would return; None
    for anything else (missing, unknown or odd fields, a value outside its bounds), which those checks then
    take up, accepting or naming the fault. Exact type tests and no per-field strings: this is every received
    message's path."""
    plan = _plan(cls)
    if plan is None:
        return None
    names, steps = plan
    if len(body) != len(names) or body.keys() != names:
        return None
    values: dict[str, Any] = {}
    isfinite = math.isfinite
    for name, kind, shape, cap in steps:
        value = body[name]
        t = type(value)
        if kind == _ARRAY:
            if t is not list or len(value) > cap:
                return None
            try:
                arr = np.array(value, dtype=float)
                if arr.size > cap or arr.ndim != len(shape) or not _finite(value, arr):
                    return None
            except Exception:  # odd contents: the checks name (or raise) what is wrong
                return None
            for s, a in zip(shape, arr.shape, strict=True):
                if s != -1 and s != a:
                    return None
            value = arr
        elif kind == _FLOAT:
            if t is int:
                value = float(value)
            elif t is not float or not isfinite(value):
                return None
        elif kind == _INT:
            if t is not int:
                return None
        elif kind == _BOOL:
            if t is not bool:
                return None
        elif t is not str or len(value) > MAX_STRING_CHARS:
            return None
        values[name] = value
    return values


def _built(cls: type[M], values: dict[str, Any]) -> M:
    """``cls(**values)`` for the checked values of every field, in field order, without the frozen dataclass's
    ``__init__`` (one ``object.__setattr__`` per field): the instance's ``__dict__`` is what ``__init__`` would
    make of them (a message class has no ``__post_init__``: :func:`message` refuses one)."""
    obj = object.__new__(cls)
    obj.__dict__.update(values)
    return obj


def _check_field(type_name: str, f: dataclasses.Field, hint: Any, value: Any) -> Any:
    where = f"{type_name}.{f.name}"
    if "shape" in f.metadata:
        return _check_array(where, value, f.metadata["shape"], f.metadata["max_elements"])
    if hint is bool:
        if not isinstance(value, bool):
            raise DecodeError("schema", f"{where}: expected bool")
        return value
    if hint is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise DecodeError("schema", f"{where}: expected int")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise DecodeError("schema", f"{where}: expected float")
        if not math.isfinite(value):
            raise DecodeError("nonfinite", f"{where}: {value}")
        return float(value)
    if hint is str:
        if not isinstance(value, str) or len(value) > MAX_STRING_CHARS:
            raise DecodeError("schema", f"{where}: expected a string of at most {MAX_STRING_CHARS} characters")
        return value
    raise TypeError(f"{where}: unsupported field type {hint!r}")  # a programming error


def _check_array(where: str, value: Any, shape: tuple[int, ...], max_elements: int) -> np.ndarray:
    if not isinstance(value, list):
        raise DecodeError("schema", f"{where}: expected a list")
    # Cheap size bound before numpy touches it (nested lists of lists).
    if len(value) > max_elements:
        raise DecodeError("schema", f"{where}: more than {max_elements} elements")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise DecodeError("schema", f"{where}: not a numeric array") from None
    if arr.size > max_elements:
        raise DecodeError("schema", f"{where}: more than {max_elements} elements")
    if arr.ndim != len(shape) or any(s not in (-1, a) for s, a in zip(shape, arr.shape, strict=True)):
        raise DecodeError("schema", f"{where}: shape {arr.shape} does not fit {shape}")
    if not _finite(value, arr):
        raise DecodeError("nonfinite", f"{where}: NaN or Inf")
    return arr


def _finite(value: list[Any], arr: np.ndarray) -> bool:
    """Every element finite: read off a flat list of numbers (cheaper than a numpy reduction for short arrays),
    else (nested lists, numeric strings) off the array."""
    if arr.ndim == 1:
        try:
            return all(map(math.isfinite, value))
        except TypeError:
            pass
    return bool(np.isfinite(arr).all())


def decode_message(env: Envelope) -> Message:
    """The typed message inside ``env``; raise :class:`DecodeError` if unknown or invalid."""
    cls = REGISTRY.get(env.type)
    if cls is None:
        raise DecodeError("type", f"unknown message type {env.type!r}")
    if env.version != cls.VERSION:
        raise DecodeError("version", f"{env.type} version {env.version} (expected {cls.VERSION})")
    return cls.from_body(env.body)
