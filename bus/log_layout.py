# SPDX-License-Identifier: Apache-2.0
"""Layout of a coloco run log (MCAP): channel names, times, record fields and their JSON schemas.

Shared by the writer (:mod:`coloco.bus.mcap_log`) and the reader (:mod:`coloco.bus.log_reader`);
docs/LOGS.md describes the same layout for readers using the plain ``mcap`` library.

- Message channels: topic = relative key (``state/agent/1``), message encoding ``msgpack``, data =
  the exact wire bytes of the envelope. One channel per (key, message type, version): normally one
  per key, a second channel with the same topic only if a key carries a second type.
- ``_coloco/deliveries``: one record per sent message, its fate on every link.
- ``_coloco/rejected``: one record per payload a transport rejected.
- ``_coloco/events``: run events (start, end, role failure, summary).
- Metadata ``coloco.run`` (scenario, profile, seed, versions, git commit…) first; ``coloco.end``
  (counters) when the log is closed.

Times: ``log_time`` = simulated time in ns (tick × 1 000 000; 1 tick = 1 ms), ``publish_time``
= wall-clock ns since the Unix epoch, ``sequence`` = the sender's sequence number (mod 2³²).

Schemas use the ``jsonschema`` encoding: msgpack is self-describing, so a schema is optional, but a
JSON schema names every field (with units and array shapes for registered message types) for tools
and people, and the JSON export reuses it verbatim — one definition serves both encodings.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any, get_type_hints

from coloco.bus.messages import REGISTRY

#: Simulated ns per tick (1 tick = 1 ms).
NS_PER_TICK = 1_000_000

#: Message encoding of every channel in a run log.
MESSAGE_ENCODING = "msgpack"
#: Schema encoding of every schema in a run log.
SCHEMA_ENCODING = "jsonschema"

#: Topic prefix reserved for coloco's own record channels (never a relative message key).
INTERNAL_PREFIX = "_coloco/"
DELIVERIES_TOPIC = "_coloco/deliveries"
REJECTED_TOPIC = "_coloco/rejected"
EVENTS_TOPIC = "_coloco/events"

#: Metadata record names.
RUN_METADATA = "coloco.run"
END_METADATA = "coloco.end"

#: Bytes of a rejected payload kept in its record.
REJECTED_HEAD_BYTES = 64

_ENVELOPE_FIELDS: dict[str, dict[str, Any]] = {
    "p": {"type": "integer", "description": "envelope protocol version"},
    "run": {"type": "string", "description": "run id"},
    "key": {"type": "string", "description": "relative key, e.g. state/agent/1"},
    "src": {"type": "string", "description": "sender role, e.g. agent/1"},
    "seq": {"type": "integer", "minimum": 0, "description": "sender's sequence number on this key"},
    "tick": {"type": "integer", "minimum": 0, "description": "simulated send tick (1 tick = 1 ms)"},
    "wall": {"type": "integer", "description": "wall-clock send time, ns since the Unix epoch"},
}

_RECORD_SCHEMAS: dict[str, dict[str, Any]] = {
    DELIVERIES_TOPIC: {
        "title": "coloco/Deliveries",
        "description": "Fate of one sent message on every link; receivers[role] lists the delivery ticks "
        "([] = dropped, two or more = duplicated).",
        "type": "object",
        "properties": {
            "key": _ENVELOPE_FIELDS["key"],
            "src": _ENVELOPE_FIELDS["src"],
            "seq": _ENVELOPE_FIELDS["seq"],
            "tick": _ENVELOPE_FIELDS["tick"],
            "receivers": {
                "type": "object",
                "additionalProperties": {"type": "array", "items": {"type": "integer"}},
                "description": "receiver role -> delivery ticks (1 tick = 1 ms)",
            },
        },
        "required": ["key", "src", "seq", "tick", "receivers"],
    },
    REJECTED_TOPIC: {
        "title": "coloco/Rejected",
        "description": "A payload a receiver's transport rejected.",
        "type": "object",
        "properties": {
            "receiver": {"type": "string", "description": "role whose transport rejected it"},
            "tick": {"type": "integer", "description": "tick at which it was rejected"},
            "key": {"type": "string", "description": "full key it arrived on"},
            "reason": {"type": "string", "description": "short stable reason word, e.g. msgpack, schema"},
            "detail": {"type": "string"},
            "size": {"type": "integer", "description": "payload size, bytes"},
            "head": {"description": "first 64 bytes of the payload (msgpack bin; a hex string in JSON exports)"},
        },
        "required": ["receiver", "tick", "key", "reason", "detail", "size", "head"],
    },
    EVENTS_TOPIC: {
        "title": "coloco/Event",
        "description": "A run event: start, end, failure of a role, summary.",
        "type": "object",
        "properties": {
            "tick": {"type": "integer", "description": "simulated tick (1 tick = 1 ms)"},
            "kind": {"type": "string"},
            "wall": {"type": "integer", "description": "wall-clock time, ns since the Unix epoch"},
            "detail": {"type": "object"},
        },
        "required": ["tick", "kind", "wall", "detail"],
    },
}


def record_schema(topic: str) -> tuple[str, bytes]:
    """Schema name and JSON-schema bytes of one of the ``_coloco/`` record channels."""
    schema = _RECORD_SCHEMAS[topic]
    return schema["title"], _dump(schema)


def envelope_schema(type_name: str, version: int) -> bytes:
    """JSON schema of an envelope carrying ``type_name`` v``version`` (the body described field by
    field when the type is registered in :data:`coloco.bus.messages.REGISTRY`, else any object)."""
    schema = {
        "title": f"{type_name} v{version}",
        "description": "coloco envelope; body = the message fields",
        "type": "object",
        "properties": {
            **_ENVELOPE_FIELDS,
            "type": {"const": type_name},
            "ver": {"const": version},
            "body": _body_schema(type_name, version),
        },
        "required": [*_ENVELOPE_FIELDS, "type", "ver", "body"],
    }
    return _dump(schema)


def _body_schema(type_name: str, version: int) -> dict[str, Any]:
    cls = REGISTRY.get(type_name)
    if cls is None or version != cls.VERSION:
        return {"type": "object"}
    try:
        hints = get_type_hints(cls)
        props = {f.name: _field_schema(f, hints[f.name]) for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    except Exception:  # a type the schema builder does not know: describe the body generically
        return {"type": "object"}
    return {"type": "object", "properties": props, "required": list(props), "additionalProperties": False}


def _field_schema(f: dataclasses.Field, hint: Any) -> dict[str, Any]:
    if "shape" in f.metadata:
        schema: dict[str, Any] = {"type": "number"}
        for n in reversed(f.metadata["shape"]):
            schema = {"type": "array", "items": schema}
            if n >= 0:
                schema["minItems"] = schema["maxItems"] = n
        if f.metadata.get("unit"):
            schema["description"] = f.metadata["unit"]
        return schema
    kinds = {bool: "boolean", int: "integer", float: "number", str: "string"}
    if hint not in kinds:
        raise TypeError(f"unsupported field type {hint!r}")
    return {"type": kinds[hint]}


def _dump(schema: dict[str, Any]) -> bytes:
    return json.dumps(schema, separators=(",", ":"), sort_keys=False).encode()
