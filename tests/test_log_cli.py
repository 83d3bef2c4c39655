# SPDX-License-Identifier: Apache-2.0
"""``coloco inspect / export / repair`` on complete and truncated run logs."""

from __future__ import annotations

import json
from pathlib import Path

import msgpack
import pytest
from mcap.reader import make_reader

from coloco import cli
from coloco.bus.envelope import Envelope
from coloco.bus.mcap_log import RunLog
from coloco.deploy.cli import cmd_log

LINK_FIELDS = {"from", "to", "key", "sent", "delivered", "dropped", "duplicated", "delay_ms"}


@pytest.fixture(autouse=True)
def only_log_commands(monkeypatch):
    """Run the real ``coloco`` entry point with just this module's sub-commands registered."""
    monkeypatch.setattr(cli, "command_modules", lambda: (cmd_log,))


def test_cmd_log_is_registered():
    import importlib

    importlib.reload(cli)  # the module's own tuple, not the fixture's
    assert cmd_log in cli.command_modules()


@pytest.fixture
def log_path(tmp_path) -> Path:
    """300 ticks: agent/1 → supervisor with delay 2 (every 10th dropped), supervisor → agent/1 on
    plan/1 duplicated every 4th tick with delays 3 and 5; two rejections; start and end events."""
    path = tmp_path / "run.mcap"
    with RunLog(path, {"run_id": "r1", "seed": "11", "git_commit": "0" * 40}, chunk_bytes=2048) as log:
        log.record_event(0, "start", {"roles": 2})
        for t in range(300):
            env = Envelope("r1", "state/agent/1", "agent/1", t, t, t, "test/State", 1, {"t": t})
            log.record_sent(env, env.encode(), {"supervisor": [] if t % 10 == 0 else [t + 2]})
            env = Envelope("r1", "plan/1", "supervisor", t, t, t, "test/Plan", 1, {"t": t})
            log.record_sent(env, env.encode(), {"agent/1": [t + 3, t + 5] if t % 4 == 0 else [t + 3]})
        log.record_rejected("agent/1", 7, "coloco/r1/plan/1", b"\xc1", "msgpack", "not msgpack")
        log.record_rejected("agent/1", 8, "coloco/r1/plan/1", b"\x80", "field", "missing p")
        log.record_event(299, "end", {"reason": "finished"})
    return path


def test_inspect_json_schema_and_values(log_path, capsys):
    assert cli.main(["inspect", str(log_path), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["complete"] is True and s["messages"] == 600
    assert {"complete", "messages", "channels", "links", "rejected", "events", "metadata"} <= set(s)
    assert all(c.pop("bytes") > 300 * 10 for c in s["channels"])  # envelope bytes as sent, summed
    assert s["channels"] == [{"key": "plan/1", "messages": 300, "types": ["test/Plan"]},
                             {"key": "state/agent/1", "messages": 300, "types": ["test/State"]}]
    links = {(lk["from"], lk["to"], lk["key"]): lk for lk in s["links"]}
    assert all(set(lk) == LINK_FIELDS for lk in s["links"])
    state = links[("agent/1", "supervisor", "state/agent/1")]
    assert (state["sent"], state["delivered"], state["dropped"], state["duplicated"]) == (300, 270, 30, 0)
    assert state["delay_ms"] == {"min": 2, "p50": 2.0, "p99": 2.0, "max": 2, "mean": 2.0}
    plan = links[("supervisor", "agent/1", "plan/1")]
    assert (plan["sent"], plan["delivered"], plan["dropped"], plan["duplicated"]) == (300, 300, 0, 75)
    # 375 delays: 300 of 3 ms and 75 of 5 ms; p99 sits at index 371.26 of the sorted list (all 5).
    assert plan["delay_ms"] == {"min": 3, "p50": 3.0, "p99": 5.0, "max": 5, "mean": (300 * 3 + 75 * 5) / 375}
    assert s["rejected"] == {"coloco/r1/plan/1": {"field": 1, "msgpack": 1}}
    assert [(e["tick"], e["kind"]) for e in s["events"]] == [(0, "start"), (299, "end")]
    assert s["metadata"]["coloco.run"]["seed"] == "11"


def test_inspect_table(log_path, capsys):
    assert cli.main(["inspect", str(log_path)]) == 0
    out = capsys.readouterr().out
    assert "closed normally" in out and "not closed" not in out
    row = next(line.split() for line in out.splitlines() if line.split()[:3] == ["agent/1", "supervisor",
                                                                                    "state/agent/1"])
    assert row[3:] == ["300", "270", "30", "0", "2", "2", "2", "2"]
    assert any(line.split() == ["coloco/r1/plan/1", "msgpack", "1"] for line in out.splitlines())
    assert "run r1, seed 11, git 000000000000" in out


def test_truncated_log_is_reported_and_repaired(log_path, tmp_path, capsys):
    cut = tmp_path / "cut.mcap"
    data = log_path.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    assert cli.main(["inspect", str(cut), "--json"]) == 0
    n = json.loads(capsys.readouterr().out)["messages"]
    assert 0 < n < 600
    assert cli.main(["inspect", str(cut)]) == 0
    assert f"log was not closed (truncated after {n} messages)" in capsys.readouterr().out
    fixed = tmp_path / "fixed.mcap"
    assert cli.main(["repair", str(cut), "--out", str(fixed)]) == 0
    assert "was not closed" in capsys.readouterr().out
    with open(fixed, "rb") as f:
        topics = [c.topic for _, c, _ in make_reader(f).iter_messages()]
    assert sum(not t.startswith("_coloco/") for t in topics) == n
    assert cli.main(["inspect", str(fixed), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["complete"] is True


def test_export_json(log_path, tmp_path, capsys):
    out = tmp_path / "run.json.mcap"
    assert cli.main(["export", str(log_path), "--format", "json", "--out", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    with open(out, "rb") as f:
        rows = list(make_reader(f).iter_messages())
    assert all(c.message_encoding == "json" for _, c, _ in rows)
    bodies = [json.loads(m.data) for _, c, m in rows if c.topic == "state/agent/1"]
    assert [b["body"]["t"] for b in bodies] == list(range(300))
    rejected = [json.loads(m.data) for _, c, m in rows if c.topic == "_coloco/rejected"]
    assert rejected[0]["head"] == "c1" and rejected[1]["head"] == msgpack.packb({}).hex()


def test_bad_input_is_one_line_with_status_2(tmp_path, capsys):
    assert cli.main(["inspect", str(tmp_path / "nope.mcap")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("coloco inspect: error:") and "nope.mcap" in err and "\n" not in err
    junk = tmp_path / "junk.mcap"
    junk.write_text("hello")
    assert cli.main(["repair", str(junk), "--out", str(tmp_path / "o.mcap")]) == 2
    assert "not an MCAP file" in capsys.readouterr().err
