# SPDX-License-Identifier: Apache-2.0
"""``coloco launch --live``: the scene served over Foxglove's WebSocket protocol while the run goes, received
by the npm client ``@foxglove/ws-protocol`` (tests/foxglove_client/), which decodes every message against
the schema the server advertised; and the recorder's feed, which never waits for the live view."""

from __future__ import annotations

import json
import multiprocessing
import subprocess
import sys
import time
from pathlib import Path

import procfs
import pytest
import yaml
from procfs import LOOPBACK_HEX, sockets_of
from test_foxglove_view import _Lines, client_dir  # noqa: F401 - the npm client fixture

from coloco.bus.envelope import Envelope
from coloco.deploy.foxglove.feed import LiveFeed

ROOT = Path(__file__).resolve().parents[1]
#: Topics the client subscribes to during the live run, and the schema each must advertise.
LIVE_TOPICS = {
    "/tf": "foxglove.FrameTransforms", "/scene/robots": "foxglove.SceneUpdate", "/scene/bars": "foxglove.SceneUpdate",
    "/scene/com": "foxglove.SceneUpdate", "/scene/plan/supervisor": "foxglove.SceneUpdate",
    "/scene/support": "foxglove.SceneUpdate", "/events": "foxglove.Log", "/agent/1/outputs": "coloco.AgentOutputs",
    "/links/agent1_to_supervisor/com/agent/1": "coloco.LinkFate",
}


@pytest.fixture(scope="module")
def short_full(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """deploy/scenarios/full-n2.yaml cut to 3 domains (start, trot, stop): 0.96 s simulated."""
    data = yaml.safe_load((ROOT / "deploy/scenarios/full-n2.yaml").read_text())
    data["domains"] = 3
    path = tmp_path_factory.mktemp("live") / "full-n2-live.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.slow  # a full-order run as processes (≈ 20 s) with a Node client
def test_a_foxglove_client_receives_the_scene_of_a_running_launch(short_full: Path, client_dir: Path,  # noqa: F811
                                                                  tmp_path: Path) -> None:  # fmt: skip
    out = tmp_path / "run"
    launcher = subprocess.Popen([sys.executable, "-m", "coloco", "launch", str(short_full), "--out", str(out),
                                 "--no-plots", "--live", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, cwd=ROOT)  # fmt: skip
    try:
        err = _Lines(launcher.stderr)
        run_id = err.until("full-n2-", timeout=60).split(":", 1)[0]
        url = err.until("live view on ", timeout=120).split(" on ", 1)[1].split()[0].rstrip(":")
        assert url.startswith("ws://127.0.0.1:"), url
        live_pid = procfs.titled(run_id)["live"]  # its own process, titled as the roles are
        listening = [s for _, s in sockets_of([live_pid]) if s.listening]
        assert listening and all(s.local in LOOPBACK_HEX for s in listening), listening  # this machine only
        client = subprocess.run(["node", "client.mjs", url, ",".join(LIVE_TOPICS), "90"], cwd=client_dir,
                                capture_output=True, text=True, timeout=150)
        stdout, _ = launcher.communicate(timeout=120)
    finally:
        if launcher.poll() is None:
            launcher.kill()
        launcher.wait(timeout=30)
    assert client.returncode == 0, client.stderr
    report = json.loads(client.stdout)
    assert launcher.returncode == 0, stdout
    assert report["subprotocol"] == "foxglove.sdk.v1" and not report["errors"], report["errors"]
    assert report["server"] == f"coloco live {run_id}" and "time" in report["capabilities"]
    assert report["closedByServer"]  # the run ended, and the live view with it
    assert 0 < report["lastTime"] <= 970_000_000  # simulated ns of the run, not wall clock
    for topic, schema in LIVE_TOPICS.items():
        got = report["topics"][topic]
        assert got["schemaName"] == schema, topic
        assert got["received"] > 0 and got["decoded"] == got["received"], (topic, got["failures"])
    assert {"agent1/torso", "agent2/arm_wrist"} <= set(report["topics"]["/tf"]["frames"])
    assert report["topics"]["/scene/bars"]["entities"] == ["bar/1"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ok"] and summary["live"]["dropped"] == 0 and summary["live"]["undecodable"] == 0
    assert summary["live"]["received"] == summary["live"]["forwarded"] > 0
    assert set(LIVE_TOPICS) <= set(summary["live"]["subscribed_topics"])
    assert "live view ws://127.0.0.1:" in stdout


def _envelope(tick: int, key: str = "state/agent/1") -> Envelope:
    return Envelope(run_id="r", key=key, sender="simhost", seq=tick, tick=tick, wall_ns=0, type="coloco/Probe",
                    version=1, body={})


class _Log:
    def __init__(self) -> None:
        self.sent = 0
        self.closed = False

    def record_sent(self, envelope, raw, deliveries) -> None:
        self.sent += 1

    def record_rejected(self, *args) -> None:
        return None

    def close(self) -> None:
        self.closed = True


def test_a_live_view_that_never_reads_costs_drops_not_time() -> None:
    """Nobody reads the pipe (a stalled live process): recording goes on, the oldest entries are dropped and
    counted, and closing does not hang."""
    reader, writer = multiprocessing.Pipe(duplex=False)
    log = _Log()
    feed = LiveFeed(log, writer, period=20, queue=1000)
    env, n = _envelope(0, "plan/supervisor"), 50_000
    raw = b"x" * 2000  # the wire bytes are passed on as they are: big enough to fill the pipe's buffer at once
    t0 = time.perf_counter()
    for _ in range(n):
        feed.record_sent(env, raw, {"agent/1": [1]})
    elapsed = time.perf_counter() - t0
    feed.close(wait_s=0.5)
    assert log.sent == n and log.closed  # the log got everything
    assert feed.dropped > 0 and feed.forwarded + feed.dropped <= n
    print(f"{n} records in {elapsed:.3f} s with a stalled reader")  # a figure, not a bound
    reader.close()


def test_the_feed_sends_per_tick_messages_whole_only_at_sampled_ticks() -> None:
    reader, writer = multiprocessing.Pipe(duplex=False)
    feed = LiveFeed(_Log(), writer, period=20)
    for tick in range(40):
        feed.record_sent(_envelope(tick), b"raw", {"agent/1": [tick + 1]})
        feed.record_sent(_envelope(tick, "diag/agent/1"), b"diag", {})  # log only: whole at samples, else nothing
    feed.record_sent(_envelope(7, "plan/supervisor"), b"plan", {"agent/1": [9]})
    feed.close()
    items = []
    while reader.poll(1.0):
        items += reader.recv()
        if items[-1][0] == "end":
            break
    whole = [i for i in items if i[0] == "m"]
    assert [i[1] for i in whole] == [b"raw", b"diag", b"raw", b"diag", b"plan"]  # ticks 0 and 20, and the plan
    end = items[-1][1]
    assert sum(i[0] == "f" for i in items) == 38 and items[-1][0] == "end"
    assert (end["forwarded"], end["dropped"], end["fates_only"], end["skipped"]) == (43, 0, 38, 38)
    assert end["feed_cpu_s"] >= 0.0


def test_a_channel_no_viewer_took_is_advertised_once_more() -> None:
    """The workaround of the SDK's advertise-before-register race (deploy/foxglove/live.py): a channel first
    advertised while a viewer is connected and not subscribed to within READVERTISE_S is closed and opened
    again, once; a subscribed one is left alone, and so is every channel while no viewer is there."""
    from coloco.deploy.foxglove import live
    from coloco.deploy.foxglove.scene import Emission

    scenario = yaml.safe_load((ROOT / "tests/fixtures/short-n2.yaml").read_text())
    player = live._LivePlayer(live._LiveArgs("r", scenario, "short-n2.yaml", live.LiveOptions(port=0), 0))
    try:
        log = Emission("/events", 0, __import__("foxglove").messages.Log(message="x"))
        plan = log._replace(topic="/scene/plan/supervisor")
        player._emit(0, [log, plan])
        assert set(player._fresh) == {"/events", "/scene/plan/supervisor"}
        before, emitted = dict(player.sink.channels), player.sink.count
        for topic in player._fresh:
            player._fresh[topic] -= live.READVERTISE_S
        player.watch.subscribed.add("/events")  # a viewer took /events, not the plan topic
        player._readvertise_unheard()
        assert player.readvertised == 1 and not player._fresh
        assert player.sink.channels["/events"] is before["/events"]
        assert player.sink.channels["/scene/plan/supervisor"] is not before["/scene/plan/supervisor"]
        player._emit(1, [plan])  # the reopened channel carries on
        assert player.sink.count == emitted + 1
        player.watch.subscribed.clear()
        player._emit(2, [log._replace(topic="/scene/support")])
        player._fresh["/scene/support"] -= live.READVERTISE_S
        player._readvertise_unheard()  # nobody connected: nothing to repair
        assert player.readvertised == 1
    finally:
        player.close()
