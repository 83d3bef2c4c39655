# SPDX-License-Identifier: Apache-2.0
"""The run log: exact bytes and fates round trip, summary figures, truncation, repair, export, memory."""

from __future__ import annotations

import gc
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import tracemalloc
from collections import Counter, defaultdict
from io import BytesIO
from pathlib import Path

import msgpack
import numpy as np
import pytest
from mcap.data_stream import ReadDataStream
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.records import Message as McapMessage
from mcap.stream_reader import breakup_chunk

from coloco.bus.envelope import Envelope
from coloco.bus.log_reader import (
    LogReader,
    export_json,
    histogram_stats,
    inspect,
    iter_events,
    iter_sent,
    repair,
)
from coloco.bus.mcap_log import VERSIONED_PACKAGES, RunLog, collect_metadata
from coloco.bus.messages import Message, array_field, message
from coloco.errors import ConfigError


@message
class LogProbe(Message):
    """A small message type for these tests."""

    TYPE = "test/LogProbe"
    VERSION = 1
    x: float
    n: int
    v: np.ndarray = array_field((3,), unit="m")


RUN = "run-7"
RECEIVERS = {"state/agent/1": ("supervisor", "simhost"), "state/agent/2": ("supervisor", "simhost"),
             "plan/all": ("agent/1", "agent/2")}
SENDERS = {"state/agent/1": "agent/1", "state/agent/2": "agent/2", "plan/all": "supervisor"}


def synthetic_run(n_ticks: int, seed: int = 0) -> list[tuple[Envelope, bytes, dict[str, list[int]]]]:
    """Messages of a fake run with random fates: drops, duplicates, delays of 1–30 ticks."""
    rng = np.random.default_rng(seed)
    seqs: Counter[str] = Counter()
    out = []
    for tick in range(n_ticks):
        keys = ["state/agent/1", "state/agent/2"] + (["plan/all"] if tick % 5 == 0 else [])
        for key in keys:
            probe = LogProbe(x=float(rng.normal()), n=tick, v=rng.normal(size=3))
            env = Envelope(RUN, key, SENDERS[key], seqs[key], tick, 1_700_000_000_000_000_000 + tick * 1000 + seqs[key],
                           LogProbe.TYPE, LogProbe.VERSION, probe.to_body())
            seqs[key] += 1
            fates = {}
            for receiver in RECEIVERS[key]:
                u = rng.random()
                copies = 0 if u < 0.1 else (2 if u > 0.95 else 1)
                fates[receiver] = sorted(tick + int(d) for d in rng.integers(1, 31, size=copies))
            out.append((env, env.encode(), fates))
    return out


def write_log(path: Path, run, meta=None, **kwargs) -> Path:
    with RunLog(path, meta or {"run_id": RUN}, **kwargs) as log:
        for env, raw, fates in run:
            log.record_sent(env, raw, fates)
    return path


@pytest.fixture(scope="module")
def run():
    return synthetic_run(400)


@pytest.fixture(scope="module")
def small_chunk_log(tmp_path_factory, run):
    """A log of many small chunks (≈ 4 KiB each) for truncation tests."""
    return write_log(tmp_path_factory.mktemp("log") / "small.mcap", run, chunk_bytes=4096)


def test_every_message_round_trips_with_exact_bytes_and_fates(tmp_path, run):
    path = write_log(tmp_path / "run.mcap", run)
    got = list(iter_sent(path))
    assert len(got) == len(run)
    for (env, raw, fates), (genv, graw, gfates) in zip(run, got, strict=True):
        assert graw == raw
        assert genv == env
        assert gfates == fates


def test_plain_mcap_reader_sees_documented_layout(tmp_path, run):
    path = write_log(tmp_path / "run.mcap", run)
    with open(path, "rb") as f:
        rows = list(make_reader(f).iter_messages(log_time_order=False))
    sent = [(s, c, m) for s, c, m in rows if not c.topic.startswith("_coloco/")]
    fates = [m for _, c, m in rows if c.topic == "_coloco/deliveries"]
    assert len(sent) == len(fates) == len(run)
    for (schema, channel, msg), fate, (env, raw, deliveries) in zip(sent, fates, run, strict=True):
        assert channel.topic == env.key
        assert channel.message_encoding == "msgpack"
        assert schema.encoding == "jsonschema" and schema.name == LogProbe.TYPE
        assert msg.data == raw
        assert msg.log_time == env.tick * 1_000_000
        assert msg.publish_time == env.wall_ns
        assert msg.sequence == env.seq
        assert msgpack.unpackb(fate.data) == {"key": env.key, "src": env.sender, "seq": env.seq, "tick": env.tick,
                                              "receivers": deliveries}
    body = json.loads(sent[0][0].data)["properties"]["body"]
    assert set(body["properties"]) == {"x", "n", "v"}
    assert body["properties"]["v"] == {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3,
                                       "description": "m"}
    assert {c.topic for c in (r[1] for r in rows)} >= {"state/agent/1", "state/agent/2", "plan/all"}


def test_link_counts_and_delays_match_an_independent_count(tmp_path, run):
    path = write_log(tmp_path / "run.mcap", run)
    expected: dict[tuple[str, str, str], dict] = defaultdict(lambda: {"sent": 0, "delivered": 0, "dropped": 0,
                                                                       "duplicated": 0, "delays": []})
    for env, _, fates in run:
        for receiver, ticks in fates.items():
            e = expected[(env.sender, receiver, env.key)]
            e["sent"] += 1
            e["delivered"] += bool(ticks)
            e["dropped"] += not ticks
            e["duplicated"] += max(len(ticks) - 1, 0)
            e["delays"] += [t - env.tick for t in ticks]
    summary = inspect(path)
    assert summary["complete"] is True
    assert summary["messages"] == len(run)
    assert summary["ticks"] == {"first": 0, "last": 399}
    assert {(lk["from"], lk["to"], lk["key"]) for lk in summary["links"]} == set(expected)
    assert any(lk["dropped"] for lk in summary["links"]) and any(lk["duplicated"] for lk in summary["links"])
    for link in summary["links"]:
        e = expected[(link["from"], link["to"], link["key"])]
        assert (link["sent"], link["delivered"], link["dropped"], link["duplicated"]) == (
            e["sent"], e["delivered"], e["dropped"], e["duplicated"])
        d = np.array(e["delays"])
        stats = link["delay_ms"]
        assert stats["min"] == d.min() and stats["max"] == d.max()
        assert stats["p50"] == np.percentile(d, 50) and stats["p99"] == np.percentile(d, 99)
        assert stats["mean"] == pytest.approx(d.mean(), rel=1e-12)
    channels = {c["key"]: c for c in summary["channels"]}
    assert {k: c["messages"] for k, c in channels.items()} == Counter(env.key for env, _, _ in run)
    assert all(c["types"] == [LogProbe.TYPE] for c in channels.values())


@pytest.mark.parametrize("seed", range(5))
def test_histogram_percentiles_equal_numpy(seed):
    rng = np.random.default_rng(seed)
    values = rng.integers(0, 50, size=int(rng.integers(1, 300)))
    stats = histogram_stats(Counter(values.tolist()))
    for q in (50, 99):
        assert stats[f"p{q}"] == np.percentile(values, q)
    assert (stats["min"], stats["max"]) == (values.min(), values.max())
    assert histogram_stats({}) is None


def test_metadata_round_trips(tmp_path, run):
    meta = collect_metadata(RUN, scenario_yaml="agents: 2\nseed: 3\n", network_profile="links: []\n", seed=3,
                            command_line=["coloco", "launch", "s.yaml"], extra={"note": "ünïcode"})
    path = write_log(tmp_path / "run.mcap", run[:10], meta)
    assert inspect(path)["metadata"]["coloco.run"] == meta
    with open(path, "rb") as f:
        records = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert records["coloco.run"] == meta
    assert records["coloco.end"]["messages"] == "10"


def test_collect_metadata_never_fails(tmp_path):
    from importlib.metadata import version

    meta = collect_metadata("r", repo=tmp_path / "not-a-repo")
    assert meta["git_commit"] == "unknown" and meta["git_dirty"] == "unknown"
    assert meta["version.mcap"] == version("mcap") and meta["version.msgpack"] == version("msgpack")
    assert {f"version.{d}" for d in VERSIONED_PACKAGES} <= set(meta)
    assert all(isinstance(k, str) and isinstance(v, str) for k, v in meta.items())
    here = collect_metadata("r")  # the coloco checkout itself
    assert here["git_commit"] == "unknown" or len(here["git_commit"]) == 40


def test_git_dirty_means_changed_code_not_changed_study_outputs(tmp_path):
    def git(*args: str) -> None:
        subprocess.run(["git", "-C", str(tmp_path), "-c", "user.name=t", "-c", "user.email=t@localhost", *args],
                       check=True, capture_output=True)  # fmt: skip

    for name in ("agents/a.py", "studies/s/results.csv", "docs/RESULTS.md", "deploy/studies/s.yaml",
                 "deploy/scenarios/s.yaml"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("0\n")
    git("init", "-q")
    git("add", ".")
    git("commit", "-qm", "init")
    assert collect_metadata("r", repo=tmp_path)["git_dirty"] == "false"
    (tmp_path / "studies/s/results.csv").write_text("1\n")
    (tmp_path / "docs/RESULTS.md").write_text("1\n")
    (tmp_path / "studies/s/new-run.json").write_text("{}")
    (tmp_path / "deploy/studies/s.yaml").write_text("1\n")  # more seeds for a study
    assert collect_metadata("r", repo=tmp_path)["git_dirty"] == "false"
    (tmp_path / "deploy/scenarios/s.yaml").write_text("1\n")  # a scenario is what a run runs
    assert collect_metadata("r", repo=tmp_path)["git_dirty"] == "true"
    git("checkout", "deploy/scenarios/s.yaml")
    (tmp_path / "agents/a.py").write_text("1\n")
    assert collect_metadata("r", repo=tmp_path)["git_dirty"] == "true"


def test_rejections_and_events_are_logged(tmp_path):
    path = tmp_path / "run.mcap"
    with RunLog(path, {"run_id": RUN}) as log:
        log.record_event(0, "start", {"roles": ["simhost", "agent/1"], "gain": np.float64(2.5), "arr": np.arange(3)})
        log.record_rejected("supervisor", 3, f"coloco/{RUN}/state/agent/1", b"\xc1" * 100, "msgpack", "not msgpack")
        log.record_rejected("supervisor", 4, f"coloco/{RUN}/state/agent/1", b"\x01", "not-a-map", "an int")
        log.record_rejected("simhost", 5, f"coloco/{RUN}/state/agent/1", b"\xc1", "msgpack", "not msgpack")
        log.record_event(9, "failure", {"role": "agent/2", "reason": "exited with status 1"})
    summary = inspect(path)
    assert summary["rejected"] == {f"coloco/{RUN}/state/agent/1": {"msgpack": 2, "not-a-map": 1}}
    events = list(iter_events(path))
    assert [(e.tick, e.kind) for e in events] == [(0, "start"), (9, "failure")]
    assert events[0].detail == {"roles": ["simhost", "agent/1"], "gain": 2.5, "arr": [0, 1, 2]}
    assert [e["kind"] for e in summary["events"]] == ["start", "failure"]
    with open(path, "rb") as f:
        rec = [msgpack.unpackb(m.data) for _, c, m in make_reader(f).iter_messages() if c.topic == "_coloco/rejected"]
    assert rec[0] == {"receiver": "supervisor", "tick": 3, "key": f"coloco/{RUN}/state/agent/1", "reason": "msgpack",
                      "detail": "not msgpack", "size": 100, "head": b"\xc1" * 64}


def test_key_filter(tmp_path, run):
    path = write_log(tmp_path / "run.mcap", run[:50])
    assert {m.envelope.key for m in iter_sent(path, keys=["state/*/1"])} == {"state/agent/1"}
    assert {m.envelope.key for m in iter_sent(path, keys=["state/**"])} == {"state/agent/1", "state/agent/2"}
    assert [m.raw for m in iter_sent(path, keys=["**"])] == [raw for _, raw, _ in run[:50]]


def _chunk_spans(path: Path) -> list[tuple[int, int]]:
    """(end offset, message count) of every chunk, from the index, counted with the mcap library."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
        spans = []
        for ci in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            f.seek(ci.chunk_start_offset + 9)
            chunk = Chunk.read(ReadDataStream(BytesIO(f.read(ci.chunk_length - 9))))
            n = sum(isinstance(r, McapMessage) for r in breakup_chunk(chunk, validate_crc=True))
            spans.append((ci.chunk_start_offset + ci.chunk_length, n))
    return spans


@pytest.mark.slow
def test_truncated_copies_read_to_their_last_complete_chunk_and_repair(tmp_path, small_chunk_log):
    full = small_chunk_log.read_bytes()
    spans = _chunk_spans(small_chunk_log)
    assert len(spans) > 20
    with open(small_chunk_log, "rb") as f:
        all_data = [m.data for _, _, m in make_reader(f).iter_messages(log_time_order=False)]
    cuts = [0, 5, 8, 30, spans[0][0] - 1, spans[0][0], spans[3][0] + 7, spans[-1][0] - 100, spans[-1][0],
            len(full) - 9, len(full) - 1, *np.linspace(100, len(full) - 2, 12).astype(int).tolist()]
    for cut in cuts:
        cut_path = tmp_path / f"cut{cut}.mcap"
        cut_path.write_bytes(full[:cut])
        reader = LogReader(cut_path)
        data = [m.data for m in reader.messages()]
        expected = sum(n for end, n in spans if end <= cut)
        assert reader.status.complete is False, cut
        # Every chunk that ends before the cut is read, none after it, and nothing is altered.
        assert len(data) == expected, cut
        assert data == all_data[: len(data)]
        fixed = tmp_path / f"fixed{cut}.mcap"
        counts = repair(cut_path, fixed)
        assert counts["messages"] == expected and counts["source_complete"] is False
        with open(fixed, "rb") as f:
            reader2 = make_reader(f)
            assert [m.data for _, _, m in reader2.iter_messages(log_time_order=False)] == data
            assert reader2.get_summary().statistics.message_count == expected
        assert inspect(fixed)["complete"] is True


def test_truncated_summary_reports_incomplete(tmp_path, small_chunk_log, run):
    full = small_chunk_log.read_bytes()
    cut_path = tmp_path / "cut.mcap"
    cut_path.write_bytes(full[: len(full) // 2])
    summary = inspect(cut_path)
    assert summary["complete"] is False and summary["stop_reason"]
    n = summary["messages"]
    assert 0 < n < len(run)
    assert [m.raw for m in iter_sent(cut_path)] == [raw for _, raw, _ in run[:n]]
    assert sum(lk["sent"] for lk in summary["links"]) == sum(len(f) for _, _, f in run[:n])


def test_damaged_chunk_is_skipped_and_counted(tmp_path, small_chunk_log):
    spans = _chunk_spans(small_chunk_log)
    data = bytearray(small_chunk_log.read_bytes())
    data[spans[5][0] - 20] ^= 0xFF  # inside the compressed data of chunk 6
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    reader = LogReader(bad)
    n = sum(1 for _ in reader.messages())
    assert reader.status.bad_chunks == 1 and reader.status.complete is True
    assert n == sum(c for _, c in spans) - spans[5][1]


_KILLED_WRITER = textwrap.dedent("""
    import sys
    from coloco.bus.envelope import Envelope
    from coloco.bus.mcap_log import RunLog
    log = RunLog(sys.argv[1], {"run_id": "killed"}, chunk_bytes=8192, flush_interval_s=0.05)
    seq = 0
    while True:
        env = Envelope("killed", "state/agent/1", "agent/1", seq, seq, seq, "test/Any", 1, {"i": seq, "pad": "x" * 40})
        log.record_sent(env, env.encode(), {"supervisor": [seq + 1]})
        seq += 1
""")


@pytest.mark.slow
def test_writer_killed_with_sigkill_leaves_a_readable_log(tmp_path):
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_WRITER, str(path)], stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 30
        while (not path.exists() or path.stat().st_size < 200_000) and time.monotonic() < deadline:
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait(timeout=10)
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    reader = LogReader(path)
    sent = list(reader.sent())
    assert reader.status.complete is False
    assert len(sent) > 1000
    for seq, (env, raw, fates) in enumerate(sent):
        body = {"i": seq, "pad": "x" * 40}
        expect = Envelope("killed", "state/agent/1", "agent/1", seq, seq, seq, "test/Any", 1, body)
        assert raw == expect.encode() and env == expect and fates == {"supervisor": [seq + 1]}
    with open(path, "rb") as f, pytest.raises(Exception):  # noqa: B017 - the plain reader fails on an unclosed file
        list(make_reader(f).iter_messages())
    fixed = tmp_path / "fixed.mcap"
    assert repair(path, fixed)["messages"] == 2 * len(sent)
    with open(fixed, "rb") as f:
        assert sum(1 for _ in make_reader(f).iter_messages()) == 2 * len(sent)


def test_periodic_flush_puts_messages_on_disk(tmp_path, run):
    now = [0.0]
    path = tmp_path / "live.mcap"
    log = RunLog(path, {"run_id": RUN}, flush_interval_s=0.5, clock=lambda: now[0])
    try:
        for env, raw, fates in run[:5]:
            log.record_sent(env, raw, fates)
        assert sum(1 for _ in iter_sent(path)) == 0  # still in the open chunk
        now[0] = 0.6
        env, raw, fates = run[5]
        log.record_sent(env, raw, fates)
        reader = LogReader(path)
        assert [m.raw for m in reader.sent()] == [r for _, r, _ in run[:6]]
        assert reader.status.complete is False
        log.record_event(0, "summary", {"ok": True})  # events flush at once
        assert [e.kind for e in iter_events(path)] == ["summary"]
    finally:
        log.close()
    reader = LogReader(path)
    list(reader.messages())
    assert reader.status.complete is True


def test_export_json_has_json_bodies_and_schemas(tmp_path, run):
    path = write_log(tmp_path / "run.mcap", run[:30])
    out = tmp_path / "run.json.mcap"
    counts = export_json(path, out)
    assert counts["messages"] == 60
    with open(out, "rb") as f:
        rows = list(make_reader(f).iter_messages(log_time_order=False))
    sent = [(s, c, m) for s, c, m in rows if not c.topic.startswith("_coloco/")]
    for (schema, channel, msg), (env, raw, _) in zip(sent, run[:30], strict=True):
        assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
        decoded = json.loads(msg.data)
        assert decoded == msgpack.unpackb(raw)
        assert decoded["body"]["v"] == list(env.body["v"])
        assert msg.log_time == env.tick * 1_000_000
    fates = [json.loads(m.data) for _, c, m in rows if c.topic == "_coloco/deliveries"]
    assert [f["receivers"] for f in fates] == [f for _, _, f in run[:30]]


def test_bad_inputs_give_clear_errors(tmp_path, run):
    with pytest.raises(ConfigError, match="cannot read log"):
        LogReader(tmp_path / "missing.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(ConfigError, match="not an MCAP file"):
        inspect(junk)
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    assert inspect(empty)["complete"] is False and inspect(empty)["messages"] == 0
    path = tmp_path / "run.mcap"
    with RunLog(path, {"run_id": RUN}) as log:
        env, raw, fates = run[0]
        log.record_sent(env, raw, fates)
        bad = Envelope(RUN, "x", "a", 0, -1, 0, "t", 1, {})
        with pytest.raises(ValueError, match="negative"):
            log.record_sent(bad, bad.encode(), {})
        reserved = Envelope(RUN, "_coloco/deliveries", "a", 0, 1, 0, "t", 1, {})
        with pytest.raises(ValueError, match="reserved"):
            log.record_sent(reserved, reserved.encode(), {})
    log.record_sent(env, raw, fates)  # after close: ignored, counted
    assert log.late_records == 1
    with pytest.raises(ConfigError, match="overwrite"):
        repair(path, path)
    assert [m.raw for m in iter_sent(path)] == [raw]


def test_undecodable_payload_is_kept_and_skipped_by_replay(tmp_path, run):
    path = tmp_path / "run.mcap"
    env, raw, fates = run[0]
    with RunLog(path, {"run_id": RUN}) as log:
        log.record_sent(env, b"\xc1garbage", fates)
        log.record_sent(env, raw, fates)
    reader = LogReader(path)
    assert [m.raw for m in reader.sent()] == [raw]
    assert reader.status.undecodable == 1
    assert inspect(path)["channels"][0]["messages"] == 2


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.slow
def test_writer_memory_holds_no_per_message_data(tmp_path):
    """200k messages of 600 bytes (120 MB of data): resident memory barely moves, and over the last
    20k messages the traced Python allocations neither peak high nor keep anything per message."""
    n, traced = 200_000, 20_000
    body = {"x": 0.5, "n": 1, "v": [0.1, 0.2, 0.3], "pad": "p" * 500}
    raw = Envelope(RUN, "state/agent/1", "agent/1", 0, 0, 0, LogProbe.TYPE, 1, body).encode()
    gc.collect()
    # Chunks close by size only (a frozen clock: no time-based flush), and the traced window starts and
    # ends at a chunk boundary, so that the open chunk's buffer is in neither reading (under load the
    # wall-clock flushes used to leave up to a whole 256 KB chunk open at the end: 292 KB / 59 chunks).
    log = RunLog(tmp_path / "big.mcap", {"run_id": RUN}, chunk_bytes=256 * 1024, clock=lambda: 0.0)
    try:
        rss0, rss_max = _rss_bytes(), 0
        for i in range(n - traced):
            env = Envelope(RUN, "state/agent/1", "agent/1", i, i, i, LogProbe.TYPE, 1, body)
            log.record_sent(env, raw, {"supervisor": [i + 1]})
            if i % 10_000 == 0:
                rss_max = max(rss_max, _rss_bytes())
        log.flush()
        tracemalloc.start()
        try:
            start, _ = tracemalloc.get_traced_memory()
            chunks0 = log.chunks
            for i in range(n - traced, n):
                env = Envelope(RUN, "state/agent/1", "agent/1", i, i, i, LogProbe.TYPE, 1, body)
                log.record_sent(env, raw, {"supervisor": [i + 1]})
            log.flush()
            current, peak = tracemalloc.get_traced_memory()
            chunks = log.chunks - chunks0
        finally:
            tracemalloc.stop()
    finally:
        log.close()
    assert n * len(raw) > 100_000_000
    assert rss_max - rss0 < 20_000_000
    assert peak - start < 3_000_000  # the open chunk and compression buffers, not the data
    # Left behind: one chunk-index entry per chunk (≈ 1.4 KB), nothing per message (a kept 600-byte
    # message, or even a reference to it, would show as ≥ 8 bytes per message).
    assert chunks > 20
    assert (current - start) / chunks < 4000
    assert (current - start) / traced < 8
    assert inspect(tmp_path / "big.mcap")["messages"] == n
