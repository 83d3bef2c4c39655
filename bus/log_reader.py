# SPDX-License-Identifier: Apache-2.0
"""Reading coloco run logs: a tolerant front-to-back reader, replay iteration, summary, export, repair.

The reader never seeks and never needs the summary section, so it reads a finished log, a log
still being written, or one whose writer was killed: it stops cleanly at the first incomplete
record and reports ``complete = False``. A chunk whose CRC or compression is broken is skipped and
counted; reading goes on with the next record.

- :func:`iter_sent` — ``(Envelope, raw, deliveries)`` in log order (for replay and plots).
- :func:`iter_events` — run events.
- :func:`inspect` / :class:`LogSummary` — channels, per-link fates and delays, rejections, events.
- :func:`export_json` — an MCAP with JSON messages and JSON schemas (Foxglove opens it).
- :func:`repair` — rewrite a truncated log as a closed, indexed file.
"""

from __future__ import annotations

import json
import math
import os
import struct
import zlib
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import Any, NamedTuple

import msgpack
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Header, Metadata, Schema
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer

from coloco import __version__
from coloco.bus import log_layout as layout
from coloco.bus.envelope import DecodeError, Envelope
from coloco.bus.keyexpr import KeyMatcher
from coloco.errors import ConfigError

MAGIC = b"\x89MCAP0\r\n"
_RECORD_HEAD = struct.Struct("<BQ")
_MESSAGE_HEAD = struct.Struct("<HIQQ")
_MESSAGE_HEAD_SIZE = _RECORD_HEAD.size + _MESSAGE_HEAD.size


# -- low-level reading ---------------------------------------------------------------------------


@dataclass(frozen=True)
class LogMessage:
    """One MCAP message of a log, with its channel's topic and schema name."""

    topic: str
    schema_name: str
    log_time: int  # simulated ns (tick × 1 000 000)
    publish_time: int  # wall-clock ns since the Unix epoch
    sequence: int
    data: bytes
    channel_id: int


@dataclass
class ReadStatus:
    """How far a read got. Filled while reading; final once the iteration is exhausted."""

    complete: bool = False  # footer and closing magic read: the writer closed the log
    stop_reason: str = ""  # why reading ended early ("" when complete)
    offset: int = 0  # bytes read up to the end of the last whole record
    chunks: int = 0  # chunks read
    bad_chunks: int = 0  # chunks skipped (CRC, compression or framing broken)
    bad_records: int = 0  # other records that could not be parsed, skipped
    messages: int = 0  # MCAP messages read (message channels and _coloco records)
    sent: int = 0  # messages on message channels
    undecodable: int = 0  # messages whose data is not a valid envelope (skipped by :meth:`LogReader.sent`)
    missing_fates: int = 0  # messages without a deliveries record (yielded with {})


class SentMessage(NamedTuple):
    """A logged message: its envelope, its exact wire bytes, its delivery ticks per receiver."""

    envelope: Envelope
    raw: bytes
    deliveries: dict[str, list[int]]


class LogEvent(NamedTuple):
    """A run event."""

    tick: int
    kind: str
    wall_ns: int
    detail: dict[str, Any]


class LogReader:
    """Front-to-back reader of one log file; every iteration re-reads the file from the start.

    Raises :class:`~coloco.errors.ConfigError` if ``path`` is missing or not an MCAP file. An
    empty file or one cut inside the magic reads as an incomplete log with nothing in it.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            with open(self.path, "rb") as f:
                magic = f.read(len(MAGIC))
        except OSError as exc:
            raise ConfigError(str(path), "", f"cannot read log ({exc.strerror or exc})") from None
        if magic != MAGIC[: len(magic)]:
            raise ConfigError(str(path), "", "not an MCAP file (bad magic)")
        self.status = ReadStatus()
        self.header: Header | None = None
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.metadata: dict[str, dict[str, str]] = {}

    # The three iterators below each restart reading from the beginning of the file.

    def records(self) -> Iterator[Schema | Channel | Metadata | LogMessage]:
        """Schemas and channels (first occurrence), metadata and messages, in file order."""
        self.status = ReadStatus()
        with open(self.path, "rb") as f:
            yield from self._records(f)

    def messages(self) -> Iterator[LogMessage]:
        """Every message (message channels and ``_coloco/`` records) in file order."""
        for rec in self.records():
            if isinstance(rec, LogMessage):
                yield rec

    def sent(self, keys: Iterable[str] | None = None) -> Iterator[SentMessage]:
        """Logged messages with their fates, in log order; ``keys`` = key expressions to keep
        (``*`` one chunk, ``**`` any number; :mod:`coloco.bus.keyexpr`), default all."""
        wanted = None if keys is None else KeyMatcher(keys)
        pending: tuple[Envelope, bytes] | None = None
        for msg in self.messages():
            if msg.topic == layout.DELIVERIES_TOPIC:
                if pending is None:
                    continue
                env, raw = pending
                pending = None
                fate = _unpack(msg.data)
                if (isinstance(fate, dict) and fate.get("key") == env.key and fate.get("src") == env.sender
                        and fate.get("seq") == env.seq and isinstance(fate.get("receivers"), dict)):
                    yield SentMessage(env, raw, fate["receivers"])
                else:
                    self.status.missing_fates += 1
                    yield SentMessage(env, raw, {})
            elif not msg.topic.startswith(layout.INTERNAL_PREFIX):
                if pending is not None:
                    self.status.missing_fates += 1
                    yield SentMessage(pending[0], pending[1], {})
                    pending = None
                if wanted is not None and not wanted(msg.topic):
                    continue
                try:
                    pending = (Envelope.decode(msg.data), msg.data)
                except DecodeError:
                    self.status.undecodable += 1
        if pending is not None:
            self.status.missing_fates += 1
            yield SentMessage(pending[0], pending[1], {})

    def events(self) -> Iterator[LogEvent]:
        """Run events in log order."""
        for msg in self.messages():
            if msg.topic == layout.EVENTS_TOPIC:
                ev = _unpack(msg.data)
                if isinstance(ev, dict):
                    tick, wall, detail = ev.get("tick"), ev.get("wall"), ev.get("detail")
                    yield LogEvent(tick if isinstance(tick, int) else -1, str(ev.get("kind", "")),
                                   wall if isinstance(wall, int) else 0, detail if isinstance(detail, dict) else {})

    def _records(self, f: Any) -> Iterator[Schema | Channel | Metadata | LogMessage]:
        st = self.status
        self.schemas.clear()
        self.channels.clear()
        self.metadata.clear()
        if f.read(len(MAGIC)) != MAGIC:
            st.stop_reason = "file ends inside the opening magic"
            return
        st.offset = len(MAGIC)
        while True:
            head = f.read(_RECORD_HEAD.size)
            if len(head) < _RECORD_HEAD.size:
                st.stop_reason = "file ends without a footer" if not head else "file ends inside a record header"
                return
            opcode, length = _RECORD_HEAD.unpack(head)
            if length > os.fstat(f.fileno()).st_size - st.offset - len(head):
                st.stop_reason = f"file ends inside a {_opcode_name(opcode)} record of {length} bytes"
                return
            body = f.read(length)
            if len(body) < length:
                st.stop_reason = "file ends inside a record"
                return
            st.offset += len(head) + length
            if opcode == Opcode.FOOTER:
                st.complete = f.read(len(MAGIC)) == MAGIC
                st.stop_reason = "" if st.complete else "footer without closing magic"
                return
            if opcode == Opcode.CHUNK:
                yield from self._chunk(body)
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE, Opcode.METADATA, Opcode.HEADER):
                yield from self._parse(opcode, body)
            # Indexes, statistics, data end, attachments: not needed for a front-to-back read.

    def _chunk(self, body: bytes) -> Iterator[Schema | Channel | LogMessage]:
        try:
            data = _chunk_data(Chunk.read(ReadDataStream(BytesIO(body))))
        except Exception:  # broken compression, CRC or framing: skip this chunk, keep reading
            self.status.bad_chunks += 1
            return
        self.status.chunks += 1
        pos, end = 0, len(data)
        while pos + _RECORD_HEAD.size <= end:
            opcode, length = _RECORD_HEAD.unpack_from(data, pos)
            start, pos = pos + _RECORD_HEAD.size, pos + _RECORD_HEAD.size + length
            if pos > end:
                self.status.bad_records += 1
                return
            if opcode == Opcode.MESSAGE:
                yield from self._message(data, start - _RECORD_HEAD.size, pos)
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                yield from self._parse(opcode, data[start:pos])

    def _message(self, data: bytes, start: int, end: int) -> Iterator[LogMessage]:
        if end - start < _MESSAGE_HEAD_SIZE:
            self.status.bad_records += 1
            return
        channel_id, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(data, start + _RECORD_HEAD.size)
        channel = self.channels.get(channel_id)
        if channel is None:
            self.status.bad_records += 1
            return
        schema = self.schemas.get(channel.schema_id)
        self.status.messages += 1
        if not channel.topic.startswith(layout.INTERNAL_PREFIX):
            self.status.sent += 1
        yield LogMessage(channel.topic, schema.name if schema else "", log_time, publish_time, sequence,
                         data[start + _MESSAGE_HEAD_SIZE: end], channel_id)

    def _parse(self, opcode: int, body: bytes) -> Iterator[Schema | Channel | Metadata | LogMessage]:
        if opcode == Opcode.MESSAGE:  # a message outside any chunk (other writers)
            yield from self._message(_RECORD_HEAD.pack(opcode, len(body)) + body, 0, _RECORD_HEAD.size + len(body))
            return
        reader = {Opcode.SCHEMA: Schema.read, Opcode.CHANNEL: Channel.read, Opcode.METADATA: Metadata.read,
                  Opcode.HEADER: Header.read}[opcode]
        try:
            record = reader(ReadDataStream(BytesIO(body)))
        except Exception:  # a malformed record: skip it
            self.status.bad_records += 1
            return
        if isinstance(record, Schema):
            if record.id not in self.schemas:  # the summary section repeats schemas and channels
                self.schemas[record.id] = record
                yield record
        elif isinstance(record, Channel):
            if record.id not in self.channels:
                self.channels[record.id] = record
                yield record
        elif isinstance(record, Metadata):
            self.metadata[record.name] = record.metadata
            yield record
        else:
            self.header = record


def _opcode_name(opcode: int) -> str:
    try:
        return Opcode(opcode).name.lower().replace("_", " ")
    except ValueError:
        return f"unknown (opcode {opcode:#04x})"


def _chunk_data(chunk: Chunk) -> bytes:
    """Decompressed, CRC-checked records of a chunk; raises on any inconsistency."""
    if chunk.compression == "zstd":
        data = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        import lz4.frame  # optional dependency, only for logs written by other tools

        data = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "":
        data = chunk.data
    else:
        raise ValueError(f"unknown chunk compression {chunk.compression!r}")
    if len(data) != chunk.uncompressed_size:
        raise ValueError("chunk size mismatch")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise ValueError("chunk CRC mismatch")
    return data


_UNDECODABLE = object()


def _unpack(data: bytes, default: Any = None) -> Any:
    """The msgpack value in ``data``, or ``default`` if it is not msgpack."""
    try:
        return msgpack.unpackb(data, raw=False, strict_map_key=False)
    except Exception:  # msgpack raises several unrelated types
        return default


def iter_sent(path: str | Path, keys: Iterable[str] | None = None) -> Iterator[SentMessage]:
    """``(envelope, raw, deliveries)`` of every logged message in log order (see :meth:`LogReader.sent`)."""
    yield from LogReader(path).sent(keys)


def iter_events(path: str | Path) -> Iterator[LogEvent]:
    """Run events of a log in order."""
    yield from LogReader(path).events()


# -- summary -------------------------------------------------------------------------------------


@dataclass
class LinkStats:
    """Fates of the messages one sender sent on one key to one receiver.

    ``delivered`` counts messages delivered at least once and ``dropped`` those never delivered
    (``delivered + dropped = sent``); ``duplicated`` counts the extra copies. ``delays`` is a
    histogram over integer delays in simulated ms (delivery tick − sent tick), one entry per copy.
    """

    sent: int = 0
    delivered: int = 0
    dropped: int = 0
    duplicated: int = 0
    delays: Counter[int] = field(default_factory=Counter)

    def add(self, sent_tick: int, ticks: list[int]) -> None:
        self.sent += 1
        if not ticks:
            self.dropped += 1
            return
        self.delivered += 1
        self.duplicated += len(ticks) - 1
        for t in ticks:
            self.delays[int(t) - sent_tick] += 1


def histogram_stats(hist: Mapping[int, int]) -> dict[str, float] | None:
    """min, p50, p99, max and mean of the values a histogram counts (``None`` if empty).

    Percentiles interpolate linearly between order statistics exactly as ``numpy.percentile``'s
    default method does, so they equal numpy's result on the expanded data.
    """
    items = sorted((v, n) for v, n in hist.items() if n > 0)
    if not items:
        return None
    total = sum(n for _, n in items)
    return {
        "min": items[0][0],
        "p50": _percentile(items, total, 50.0),
        "p99": _percentile(items, total, 99.0),
        "max": items[-1][0],
        "mean": sum(v * n for v, n in items) / total,
    }


def _percentile(items: list[tuple[int, int]], total: int, q: float) -> float:
    h = (total - 1) * (q / 100.0)
    lo = math.floor(h)
    a, b = _order_stat(items, lo), _order_stat(items, min(lo + 1, total - 1))
    t = h - lo
    # numpy's lerp: a + (b − a)·t, evaluated from b's side when t ≥ 0.5.
    return float(b - (b - a) * (1 - t) if t >= 0.5 else a + (b - a) * t)


def _order_stat(items: list[tuple[int, int]], k: int) -> int:
    """The k-th smallest value (0-based) of a sorted histogram."""
    seen = 0
    for value, n in items:
        seen += n
        if k < seen:
            return value
    return items[-1][0]


class LogSummary:
    """What :func:`inspect` reports, gathered in one pass; memory bounded by keys × links × distinct delays."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.status = ReadStatus()
        self.channels: dict[str, dict[str, Any]] = {}
        self.links: dict[tuple[str, str, str], LinkStats] = {}
        self.rejected: dict[str, Counter[str]] = {}
        self.events: list[dict[str, Any]] = []
        self.metadata: dict[str, dict[str, str]] = {}
        self.first_tick: int | None = None
        self.last_tick: int | None = None

    @classmethod
    def read(cls, path: str | Path) -> LogSummary:
        """Read a whole log (complete or truncated) into a summary."""
        summary = cls(path)
        reader = LogReader(path)
        for msg in reader.messages():
            summary._add(msg)
        summary.status = reader.status
        summary.metadata = dict(reader.metadata)
        return summary

    def _add(self, msg: LogMessage) -> None:
        if msg.topic == layout.DELIVERIES_TOPIC:
            fate = _unpack(msg.data)
            if isinstance(fate, dict) and isinstance(fate.get("receivers"), dict):
                self._add_fate(fate)
        elif msg.topic == layout.REJECTED_TOPIC:
            rec = _unpack(msg.data)
            if isinstance(rec, dict):
                self.rejected.setdefault(str(rec.get("key", "")), Counter())[str(rec.get("reason", ""))] += 1
        elif msg.topic == layout.EVENTS_TOPIC:
            ev = _unpack(msg.data)
            if isinstance(ev, dict):
                self.events.append(jsonable(ev))
        elif not msg.topic.startswith(layout.INTERNAL_PREFIX):
            chan = self.channels.setdefault(msg.topic, {"key": msg.topic, "messages": 0, "bytes": 0, "types": []})
            chan["messages"] += 1
            chan["bytes"] += len(msg.data)  # the envelope as sent (header and msgpack body)
            if msg.schema_name not in chan["types"]:
                chan["types"].append(msg.schema_name)

    def _add_fate(self, fate: dict[str, Any]) -> None:
        tick = fate.get("tick")
        if not isinstance(tick, int):
            return
        self.first_tick = tick if self.first_tick is None else min(self.first_tick, tick)
        self.last_tick = tick if self.last_tick is None else max(self.last_tick, tick)
        key, src = str(fate.get("key", "")), str(fate.get("src", ""))
        for receiver, ticks in fate["receivers"].items():
            link = self.links.get((src, receiver, key))
            if link is None:
                link = self.links[(src, receiver, key)] = LinkStats()
            link.add(tick, [t for t in ticks if isinstance(t, int)] if isinstance(ticks, list) else [])

    def to_dict(self) -> dict[str, Any]:
        """The summary as JSON-ready data (schema in docs/LOGS.md)."""
        st = self.status
        return {
            "path": str(self.path),
            "complete": st.complete,
            "stop_reason": st.stop_reason,
            "bytes": self.path.stat().st_size if self.path.exists() else 0,
            "read_bytes": st.offset,
            "messages": st.sent,
            "chunks": st.chunks,
            "bad_chunks": st.bad_chunks,
            "ticks": None if self.first_tick is None else {"first": self.first_tick, "last": self.last_tick},
            "channels": [self.channels[k] for k in sorted(self.channels)],
            "links": [
                {"from": src, "to": dst, "key": key, "sent": s.sent, "delivered": s.delivered,
                 "dropped": s.dropped, "duplicated": s.duplicated, "delay_ms": histogram_stats(s.delays)}
                for (src, dst, key), s in sorted(self.links.items())
            ],
            "rejected": {k: dict(sorted(v.items())) for k, v in sorted(self.rejected.items())},
            "events": self.events,
            "metadata": self.metadata,
        }


def inspect(path: str | Path) -> dict[str, Any]:
    """Summary of a log (see :meth:`LogSummary.to_dict`)."""
    return LogSummary.read(path).to_dict()


def jsonable(value: Any) -> Any:
    """``value`` with bytes as hex strings, non-finite floats as ``None``, keys as strings."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, (bytes, bytearray, memoryview)):
        return bytes(value).hex()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


# -- rewriting -----------------------------------------------------------------------------------


def export_json(src: str | Path, dst: str | Path) -> dict[str, Any]:
    """Write ``dst``: ``src`` with every message as JSON (decoded envelope incl. body; binary as hex)
    and the same JSON schemas, readable by Foxglove. Returns counts like :func:`repair`."""
    return _rewrite(src, dst, to_json=True)


def repair(src: str | Path, dst: str | Path) -> dict[str, Any]:
    """Write ``dst``: every record ``src`` holds up to its last complete chunk, as a closed, indexed
    MCAP. Returns ``{"messages", "channels", "schemas", "metadata", "source_complete", "stop_reason",
    "bad_chunks"}``."""
    return _rewrite(src, dst, to_json=False)


def _rewrite(src: str | Path, dst: str | Path, *, to_json: bool) -> dict[str, Any]:
    reader = LogReader(src)
    dst = Path(dst)
    if dst.exists() and dst.resolve() == Path(src).resolve():
        raise ConfigError(str(dst), "", "output would overwrite the log being read")
    counts = {"messages": 0, "channels": 0, "schemas": 0, "metadata": 0}
    schema_ids: dict[int, int] = {0: 0}
    channel_ids: dict[int, int] = {}
    dst.parent.mkdir(parents=True, exist_ok=True)
    with open(dst, "wb") as out:
        writer = Writer(out, compression=CompressionType.ZSTD)
        writer.start(profile="", library=f"coloco {__version__}; {LIBRARY_IDENTIFIER}")
        for rec in reader.records():
            if isinstance(rec, Schema):
                schema_ids[rec.id] = writer.register_schema(rec.name, rec.encoding, rec.data)
                counts["schemas"] += 1
            elif isinstance(rec, Channel):
                if rec.schema_id not in schema_ids:
                    continue
                encoding = "json" if to_json else rec.message_encoding
                channel_ids[rec.id] = writer.register_channel(rec.topic, encoding, schema_ids[rec.schema_id],
                                                              dict(rec.metadata))
                counts["channels"] += 1
            elif isinstance(rec, Metadata):
                writer.add_metadata(rec.name, rec.metadata)
                counts["metadata"] += 1
            elif rec.channel_id in channel_ids:
                data = _to_json(rec.data) if to_json else rec.data
                writer.add_message(channel_ids[rec.channel_id], rec.log_time, data, rec.publish_time, rec.sequence)
                counts["messages"] += 1
        st = reader.status
        writer.add_metadata("coloco.export" if to_json else "coloco.repair", {
            "source": str(src), "source_complete": str(st.complete).lower(), "stop_reason": st.stop_reason,
            "messages": str(counts["messages"])})
        writer.finish()
    return {**counts, "source_complete": st.complete, "stop_reason": st.stop_reason, "bad_chunks": st.bad_chunks}


def _to_json(data: bytes) -> bytes:
    value = _unpack(data, _UNDECODABLE)
    if value is _UNDECODABLE:
        value = {"undecodable_msgpack": data.hex()}
    return json.dumps(jsonable(value), separators=(",", ":"), allow_nan=False).encode()
