# SPDX-License-Identifier: Apache-2.0
"""The run log writer: one MCAP file per run that explains every message's fate.

:class:`RunLog` implements the :class:`~coloco.bus.role.Recorder` protocol. Layout (channels,
records, times) in :mod:`coloco.bus.log_layout` and docs/LOGS.md.

Durability: chunks are small (``chunk_bytes`` of uncompressed records, default 128 KiB) and the
writer closes the open chunk and flushes the file at least every ``flush_interval_s`` seconds of
wall time (checked on every record) and after every event, so a process killed with SIGKILL loses
at most the chunk in progress; :func:`coloco.bus.log_reader.repair` closes such a file.

Memory: no per-message data is kept. The open chunk (≤ ``chunk_bytes``) and, for the summary
written by :meth:`RunLog.close`, one chunk-index entry per finished chunk (a few hundred bytes per
``chunk_bytes`` of records) are all that grows.

Single-threaded: call it from one thread (the transport's role loop).
"""

from __future__ import annotations

import shlex
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from importlib import metadata as importlib_metadata
from pathlib import Path
from types import TracebackType
from typing import Any

import msgpack
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer

from coloco import __version__
from coloco.bus import log_layout as layout
from coloco.bus.envelope import Envelope
from coloco.bus.mcap_messages import MessageAppender

#: Default uncompressed size at which a chunk is closed, bytes.
DEFAULT_CHUNK_BYTES = 128 * 1024
#: Default longest wall time between two flushes, s.
DEFAULT_FLUSH_INTERVAL_S = 0.5

#: Distributions whose versions :func:`collect_metadata` records.
VERSIONED_PACKAGES = ("numpy", "scipy", "piqp", "pin", "pybullet", "eclipse-zenoh", "mcap", "msgpack", "coloco")

_U32 = 0xFFFFFFFF
_MAX_CHANNELS = 0xFFFF  # MCAP channel ids are uint16
_RECORD_OVERHEAD = 31  # opcode + length + channel id + sequence + two times, bytes per message record


class RunLog:
    """Writes one run's log; a :class:`~coloco.bus.role.Recorder`.

    Args:
        path: output file (``.mcap``); parent folders are created, an existing file is replaced.
        metadata: run metadata, str → str (see :func:`collect_metadata`), stored as ``coloco.run``.
        chunk_bytes: uncompressed size at which a chunk is closed, bytes.
        flush_interval_s: longest wall time between flushes, s.
        clock: monotonic wall clock in s (injectable for tests).
    """

    def __init__(
        self,
        path: str | Path,
        metadata: Mapping[str, Any],
        *,
        chunk_bytes: int = DEFAULT_CHUNK_BYTES,
        flush_interval_s: float = DEFAULT_FLUSH_INTERVAL_S,
        clock: Callable[[], float] = time.monotonic,
    ):
        if chunk_bytes <= 0 or flush_interval_s <= 0:
            raise ValueError("chunk_bytes and flush_interval_s must be positive")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")  # noqa: SIM115 - owned until close()
        # Chunks are closed by this class (size or time), never by the mcap writer itself, so
        # that every closed chunk is followed by a flush of the file.
        self._writer = Writer(self._file, chunk_size=1 << 62, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library=f"coloco {__version__}; {LIBRARY_IDENTIFIER}")
        self._writer.add_metadata(layout.RUN_METADATA, {str(k): str(v) for k, v in metadata.items()})
        self._add_message = MessageAppender(self._writer).add  # the same bytes as Writer.add_message, faster
        self._chunk_bytes = chunk_bytes
        self._flush_interval_s = flush_interval_s
        self._clock = clock
        self._channels: dict[tuple[str, str, int], int] = {}
        self._schemas: dict[tuple[str, int], int] = {}
        self._internal = {topic: self._register_internal(topic) for topic in (
            layout.DELIVERIES_TOPIC, layout.REJECTED_TOPIC, layout.EVENTS_TOPIC)}
        self._open_bytes = 0
        self._last_flush = clock()
        self._closed = False
        #: Counters (the only per-run state that grows with the number of records).
        self.sent = 0
        self.rejected = 0
        self.events = 0
        self.chunks = 0
        self.late_records = 0  # records offered after close(), ignored
        self._file.flush()  # header and run metadata are on disk before the first message

    # -- Recorder protocol -------------------------------------------------------------------

    def record_sent(self, envelope: Envelope, raw: bytes, deliveries: dict[str, list[int]]) -> None:
        """Log one sent message (its exact wire bytes) and its fate on every link.

        Raises ValueError, before writing anything, for a negative tick or sequence number or a
        key under the reserved ``_coloco/`` prefix.
        """
        if self._closed:
            self.late_records += 1
            return
        if envelope.tick < 0 or envelope.seq < 0:
            raise ValueError(f"{envelope.key}: negative tick or seq in a logged envelope")
        channel = self._channels.get((envelope.key, envelope.type, envelope.version))
        if channel is None:
            channel = self._register_message_channel(envelope)
        log_time = envelope.tick * layout.NS_PER_TICK
        wall = max(envelope.wall_ns, 0)
        seq = envelope.seq & _U32
        data = bytes(raw)
        fate = msgpack.packb(
            {"key": envelope.key, "src": envelope.sender, "seq": envelope.seq, "tick": envelope.tick,
             "receivers": deliveries},
            use_bin_type=True,
        )
        self._add_message(channel, log_time, data, wall, seq)
        self._add_message(self._internal[layout.DELIVERIES_TOPIC], log_time, fate, wall, seq)
        self.sent += 1
        self._open_bytes += 2 * _RECORD_OVERHEAD + len(data) + len(fate)
        self._maybe_flush()

    def record_rejected(self, receiver: str, tick: int, full_key: str, raw: bytes, reason: str, detail: str) -> None:
        """Log a payload a receiver's transport rejected (size and first 64 bytes kept)."""
        if self._closed:
            self.late_records += 1
            return
        data = msgpack.packb(
            {"receiver": receiver, "tick": tick, "key": full_key, "reason": reason, "detail": detail,
             "size": len(raw), "head": bytes(raw[: layout.REJECTED_HEAD_BYTES])},
            use_bin_type=True,
        )
        self._add_message(self._internal[layout.REJECTED_TOPIC], max(tick, 0) * layout.NS_PER_TICK,
                          data, time.time_ns(), self.rejected & _U32)
        self.rejected += 1
        self._open_bytes += _RECORD_OVERHEAD + len(data)
        self._maybe_flush()

    def record_event(self, tick: int, kind: str, detail: Mapping[str, Any]) -> None:
        """Log a run event (``start``, ``end``, ``failure``, ``summary``, …) and flush the file.

        Values of ``detail`` that msgpack cannot hold are stored as lists (arrays), numbers
        (numpy scalars) or their ``str``.
        """
        if self._closed:
            self.late_records += 1
            return
        data = msgpack.packb(
            {"tick": tick, "kind": kind, "wall": time.time_ns(), "detail": dict(detail)},
            use_bin_type=True, default=_plain,
        )
        self._add_message(self._internal[layout.EVENTS_TOPIC], max(tick, 0) * layout.NS_PER_TICK,
                          data, time.time_ns(), self.events & _U32)
        self.events += 1
        self._open_bytes += _RECORD_OVERHEAD + len(data)
        self.flush()

    def close(self) -> None:
        """Close the open chunk, write the counters, the summary and the index; idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.add_metadata(layout.END_METADATA, {
                "messages": str(self.sent), "rejected": str(self.rejected), "events": str(self.events)})
            self._writer.finish()
        finally:
            self._file.close()

    # -- housekeeping --------------------------------------------------------------------------

    def flush(self) -> None:
        """Close the chunk in progress (if any) and flush the file to the OS."""
        if self._closed:
            return
        if self._open_bytes:
            self.chunks += 1
        self._writer.flush()
        self._open_bytes = 0
        self._last_flush = self._clock()

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has run."""
        return self._closed

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def _maybe_flush(self) -> None:
        if self._open_bytes >= self._chunk_bytes or self._clock() - self._last_flush >= self._flush_interval_s:
            self.flush()

    def _register_message_channel(self, envelope: Envelope) -> int:
        if envelope.key.startswith(layout.INTERNAL_PREFIX):
            raise ValueError(f"{envelope.key}: keys starting with {layout.INTERNAL_PREFIX!r} are reserved for the log")
        if len(self._channels) + len(self._internal) >= _MAX_CHANNELS:
            raise ValueError(f"{envelope.key}: more than {_MAX_CHANNELS} channels in one log")
        schema = self._schemas.get((envelope.type, envelope.version))
        if schema is None:
            schema = self._writer.register_schema(
                envelope.type, layout.SCHEMA_ENCODING, layout.envelope_schema(envelope.type, envelope.version))
            self._schemas[(envelope.type, envelope.version)] = schema
        channel = self._writer.register_channel(
            envelope.key, layout.MESSAGE_ENCODING, schema,
            {"type": envelope.type, "version": str(envelope.version)})
        self._channels[(envelope.key, envelope.type, envelope.version)] = channel
        return channel

    def _register_internal(self, topic: str) -> int:
        name, data = layout.record_schema(topic)
        schema = self._writer.register_schema(name, layout.SCHEMA_ENCODING, data)
        return self._writer.register_channel(topic, layout.MESSAGE_ENCODING, schema, {"type": name})


def _plain(value: Any) -> Any:
    """msgpack fallback for event details: arrays → lists, numpy scalars → numbers, else ``str``."""
    tolist = getattr(value, "tolist", None)
    if callable(tolist):
        try:
            return tolist()
        except Exception:  # a tolist() that fails: fall back to str below
            pass
    if isinstance(value, (set, frozenset, tuple)):
        return list(value)
    return str(value)


def collect_metadata(
    run_id: str,
    *,
    scenario_yaml: str = "",
    network_profile: str = "",
    seed: int | str = "",
    command_line: Sequence[str] | None = None,
    repo: str | Path | None = None,
    extra: Mapping[str, Any] | None = None,
) -> dict[str, str]:
    """Run metadata for :class:`RunLog`: str → str, never fails.

    Keys: ``run_id``, ``scenario`` (YAML text), ``network_profile`` (text), ``seed``,
    ``command_line`` (default: this process's), ``git_commit`` (``git rev-parse HEAD`` in ``repo``,
    default the coloco source tree; ``unknown`` if not a git checkout), ``git_dirty``
    (``true``/``false``/``unknown``: does tracked code, not ``studies/`` or ``docs/``, differ from
    the commit), ``python``, ``version.<distribution>`` for :data:`VERSIONED_PACKAGES` (``not
    installed`` when absent), then ``extra``.
    """
    argv = list(sys.argv) if command_line is None else list(command_line)
    commit, dirty = _git_state(Path(repo) if repo is not None else Path(__file__).resolve().parent.parent)
    meta = {
        "run_id": run_id,
        "scenario": scenario_yaml,
        "network_profile": network_profile,
        "seed": str(seed),
        "command_line": shlex.join(argv),
        "git_commit": commit,
        "git_dirty": dirty,
        "python": sys.version.split()[0],
    }
    for dist in VERSIONED_PACKAGES:
        try:
            meta[f"version.{dist}"] = importlib_metadata.version(dist)
        except importlib_metadata.PackageNotFoundError:
            meta[f"version.{dist}"] = "not installed"
    meta.update({str(k): str(v) for k, v in (extra or {}).items()})
    return meta


#: Folders of a checkout that hold outputs, prose and study specs, not code: a study writing its results
#: into the committed ``studies/`` (or a regenerated ``docs/RESULTS.md``) does not make the code dirty,
#: nor does extending a study's seeds in ``deploy/studies/`` to resume it (a sweep or study copies its
#: spec into its output folder, and every run its scenario and profile into its own).
NOT_CODE = ("studies", "docs", "deploy/studies")


def _git_state(repo: Path) -> tuple[str, str]:
    """(commit, dirty) of the git checkout at ``repo``; ``("unknown", "unknown")`` if unavailable.
    Dirty: a tracked file outside :data:`NOT_CODE` differs from the commit."""
    try:
        head = subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=5, check=False)
        if head.returncode != 0:
            return "unknown", "unknown"
        status = subprocess.run(["git", "-C", str(repo), "status", "--porcelain", "--untracked-files=no", "--",
                                 ".", *(f":(exclude){d}" for d in NOT_CODE)],
                                capture_output=True, text=True, timeout=5, check=False)  # fmt: skip
        dirty = "unknown" if status.returncode != 0 else str(bool(status.stdout.strip())).lower()
        return head.stdout.strip() or "unknown", dirty
    except (OSError, subprocess.SubprocessError):
        return "unknown", "unknown"
