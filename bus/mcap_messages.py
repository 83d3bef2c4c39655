# SPDX-License-Identifier: Apache-2.0
"""Message records appended to an ``mcap`` :class:`~mcap.writer.Writer`'s open chunk in one write.

The library's ``Writer.add_message`` builds a ``Message`` object and writes its six fields one
``struct.pack`` and one ``BytesIO.write`` at a time, then seeks back to patch the record length:
≈ 35 µs per record here, two records per logged message (the envelope and its fates), which made
the run log the largest single cost of a one-process tick. :class:`MessageAppender` writes the same
bytes — opcode, length, channel, sequence, log time, publish time (one packed header) and the data —
and keeps the writer's chunk message index and statistics exactly as ``add_message`` does, so the
file is byte-identical to the library's (``tests/test_mcap_messages.py`` compares them). The chunk's message
indexes it creates write their entries in one pack too.

It reaches into the writer's private chunk builder and statistics. Where they are not what it
expects (another ``mcap`` release), it falls back to ``Writer.add_message``: slower, never wrong.
Chunks must be closed by the caller (``Writer.flush``), as :class:`~coloco.bus.mcap_log.RunLog`
does; the writer's own size-based chunk closing is not checked here.
"""

from __future__ import annotations

import struct
from io import BytesIO
from itertools import chain
from typing import Any

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import MessageIndex
from mcap.writer import Writer

#: Message record header: opcode (1), record length (8), channel id (2), sequence (4), log time (8),
#: publish time (8); little-endian, as the MCAP specification lays it out.
_HEADER = struct.Struct("<BQHIQQ")
_OPCODE_MESSAGE = 0x05
_FIELDS_LENGTH = 2 + 4 + 8 + 8  # the record's length counts the fields after it and the data


class _PackedMessageIndex(MessageIndex):
    """A chunk's message index for one channel, its (log time, offset) pairs written in one pack when the
    chunk closes (the library writes two ``struct.pack`` and two ``BytesIO.write`` per message)."""

    def write(self, stream: RecordBuilder) -> None:
        records = self.records
        stream.start_record(Opcode.MESSAGE_INDEX)
        stream.write2(self.channel_id)
        stream.write4(len(records) * 16)
        if records:
            stream.write(struct.pack(f"<{2 * len(records)}Q", *chain.from_iterable(records)))
        stream.finish_record()


class MessageAppender:
    """Appends message records to ``writer``'s open chunk (a chunking writer), as ``add_message`` would."""

    def __init__(self, writer: Writer):
        self._writer = writer
        self._chunk: Any = getattr(writer, "_Writer__chunk_builder", None)
        self._stats: Any = getattr(writer, "_Writer__statistics", None)
        self.fast = self._usable()

    def _usable(self) -> bool:
        chunk, stats = self._chunk, self._stats
        if chunk is None or stats is None:
            return False
        needed_chunk = ("message_indices", "num_messages", "message_start_time", "message_end_time", "record_writer")
        needed_stats = ("message_count", "message_start_time", "message_end_time", "channel_message_counts")
        if not all(hasattr(chunk, a) for a in needed_chunk) or not all(hasattr(stats, a) for a in needed_stats):
            return False
        return isinstance(getattr(chunk.record_writer, "_buffer", None), BytesIO)

    def add(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int) -> None:
        """One message record: ``log_time`` / ``publish_time`` ns (uint64), ``sequence`` uint32."""
        if not self.fast:
            self._writer.add_message(channel_id, log_time, data, publish_time, sequence)
            return
        stats = self._stats
        if stats.message_count == 0 or log_time < stats.message_start_time:
            stats.message_start_time = log_time
        if log_time > stats.message_end_time:
            stats.message_end_time = log_time
        stats.channel_message_counts[channel_id] += 1
        stats.message_count += 1
        chunk = self._chunk
        if chunk.num_messages == 0 or log_time < chunk.message_start_time:
            chunk.message_start_time = log_time
        if log_time > chunk.message_end_time:
            chunk.message_end_time = log_time
        buffer: BytesIO = chunk.record_writer._buffer  # replaced whenever a chunk is closed
        index = chunk.message_indices.get(channel_id)
        if index is None:
            index = chunk.message_indices[channel_id] = _PackedMessageIndex(channel_id=channel_id, records=[])
        index.records.append((log_time, buffer.tell()))
        chunk.num_messages += 1
        buffer.write(_HEADER.pack(_OPCODE_MESSAGE, _FIELDS_LENGTH + len(data), channel_id, sequence, log_time,
                                  publish_time))  # fmt: skip
        buffer.write(data)
