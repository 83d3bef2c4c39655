# SPDX-License-Identifier: Apache-2.0
"""The fast message records write the very bytes ``mcap``'s own ``Writer.add_message`` writes."""

from __future__ import annotations

import random
from io import BytesIO

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from coloco.bus.mcap_messages import MessageAppender


def _write(fast: bool, ops: list[tuple]) -> tuple[bytes, bool]:
    out = BytesIO()
    writer = Writer(out, chunk_size=1 << 62, compression=CompressionType.ZSTD)
    writer.start(profile="", library="test")
    appender = MessageAppender(writer)
    schema = writer.register_schema("s", "jsonschema", b"{}")
    channels: list[int] = []
    for op in ops:
        if op[0] == "channel":
            channels.append(writer.register_channel(op[1], "msgpack", schema, {"n": op[1]}))
        elif op[0] == "flush":
            writer.flush()
        else:
            _, index, log_time, data, publish_time, seq = op
            if fast:
                appender.add(channels[index], log_time, data, publish_time, seq)
            else:
                writer.add_message(channels[index], log_time, data, publish_time, seq)
    writer.finish()
    return out.getvalue(), appender.fast


def _ops(seed: int) -> list[tuple]:
    """Channels registered between messages, log times out of order and repeated, empty and long data,
    chunks closed mid-way and twice in a row, the largest sequence number and times."""
    rng = random.Random(seed)
    ops: list[tuple] = [("channel", "a"), ("channel", "b")]
    for i in range(400):
        r = rng.random()
        if r < 0.02:
            ops.append(("channel", f"c{i}"))
        elif r < 0.06:
            ops.append(("flush",))
        else:
            n_channels = sum(op[0] == "channel" for op in ops)
            log_time = rng.choice([0, rng.randrange(10**12), 2**64 - 1, 5 * 10**9])
            data = bytes(rng.randrange(256) for _ in range(rng.choice([0, 1, 17, 300])))
            seq = rng.choice([0, 2**32 - 1, i])
            ops.append(("msg", rng.randrange(n_channels), log_time, data, rng.randrange(2**63), seq))
    ops.append(("flush",))
    ops.append(("flush",))
    return ops


def test_the_fast_records_are_byte_identical_to_add_message():
    for seed in range(5):
        ops = _ops(seed)
        library, _ = _write(False, ops)
        fast, used_fast = _write(True, ops)
        assert used_fast, "the installed mcap release no longer has the writer internals the fast path uses"
        assert fast == library, f"seed {seed}: the files differ"


def test_the_fast_records_read_back():
    ops = _ops(7)
    raw, _ = _write(True, ops)
    sent = [(op[2], op[3], op[4], op[5]) for op in ops if op[0] == "msg"]
    got = [(m.log_time, m.data, m.publish_time, m.sequence)
           for _, _, m in make_reader(BytesIO(raw)).iter_messages(log_time_order=False)]  # fmt: skip
    assert got == sent
    summary = make_reader(BytesIO(raw)).get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == len(sent)


def test_a_writer_without_the_expected_internals_falls_back_to_add_message():
    out = BytesIO()
    writer = Writer(out, use_chunking=False)
    writer.start()
    appender = MessageAppender(writer)
    assert not appender.fast
    schema = writer.register_schema("s", "jsonschema", b"{}")
    channel = writer.register_channel("a", "msgpack", schema)
    appender.add(channel, 5, b"x", 6, 7)
    writer.finish()
    (_, _, m), = make_reader(BytesIO(out.getvalue())).iter_messages()
    assert (m.log_time, m.data, m.publish_time, m.sequence) == (5, b"x", 6, 7)
