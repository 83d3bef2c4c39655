# SPDX-License-Identifier: Apache-2.0
"""``coloco view``: a run log served over Foxglove's WebSocket protocol, received by a client not
written here — the npm package ``@foxglove/ws-protocol`` (tests/foxglove_client/, installed from its
lock file), which decodes every message against the schema the server advertised (protobufjs for the
``foxglove.*`` protobuf schemas, ajv for the JSON schemas)."""

from __future__ import annotations

import json
import queue
import shutil
import signal
import socket
import subprocess
import sys
import threading
from pathlib import Path

import pytest
import yaml
from procfs import LOOPBACK_HEX, sockets_of

from coloco.cli import main
from coloco.deploy.run.launch import LaunchOptions, launch

ROOT = Path(__file__).resolve().parents[1]
CLIENT = ROOT / "tests/foxglove_client"
REDUCED_LOG = ROOT / "tests/fixtures/short-n2-lossy.mcap"
#: Topics the client subscribes to, and the schema each must advertise.
SUBSCRIBED = {
    "/tf": "foxglove.FrameTransforms", "/scene/robots": "foxglove.SceneUpdate", "/scene/bars": "foxglove.SceneUpdate",
    "/scene/com": "foxglove.SceneUpdate", "/scene/terrain": "foxglove.SceneUpdate",
    "/scene/plan/supervisor": "foxglove.SceneUpdate", "/events": "foxglove.Log",
    "/agent/1/outputs": "coloco.AgentOutputs", "/links/supervisor_to_agent1/plan/supervisor": "coloco.LinkFate",
}


@pytest.fixture(scope="module")
def client_dir() -> Path:
    """The npm client, installed from tests/foxglove_client/package-lock.json if not yet there."""
    if shutil.which("node") is None or shutil.which("npm") is None:
        pytest.skip("needs Node.js and npm (the Foxglove WebSocket client is an npm package)")
    if not (CLIENT / "node_modules/@foxglove/ws-protocol").is_dir():
        subprocess.run(["npm", "ci", "--ignore-scripts", "--no-audit", "--no-fund"], cwd=CLIENT, check=True,
                       timeout=600, capture_output=True)
    return CLIENT


@pytest.fixture(scope="module")
def full_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """full-n2 cut to 4 domains, in process, lossy links: the log."""
    tmp = tmp_path_factory.mktemp("view")
    data = yaml.safe_load((ROOT / "deploy/scenarios/full-n2.yaml").read_text())
    data["domains"] = 4
    path = tmp / "full-n2-view.yaml"
    path.write_text(yaml.safe_dump(data))
    launch(path, LaunchOptions(transport="memory", out=tmp / "run", net=ROOT / "deploy/net/lossy.yaml", plots=False))
    return tmp / "run" / "log.mcap"


class _Lines:
    """The lines a subprocess writes to a pipe, readable with a timeout."""

    def __init__(self, stream) -> None:
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        self._done = threading.Event()
        threading.Thread(target=self._pump, args=(stream,), daemon=True).start()

    def _pump(self, stream) -> None:
        for line in stream:
            self.lines.put(line)
        self._done.set()

    def rest(self, timeout: float) -> list[str]:
        """Every line not yet taken, once the stream has ended (or ``timeout`` s passed)."""
        self._done.wait(timeout)
        while not self.lines.empty():
            self.seen.append(self.lines.get())
        return self.seen

    def until(self, prefix: str, timeout: float) -> str:
        while True:
            try:
                line = self.lines.get(timeout=timeout)
            except queue.Empty:
                raise AssertionError(f"no line starting {prefix!r} within {timeout} s; got {self.seen}") from None
            self.seen.append(line)
            if line.startswith(prefix):
                return line


def _as_in_a_terminal() -> None:
    """SIGINT at its default in the child, as a terminal's foreground job has it: a shell that starts the tests
    in the background (``cmd &``) leaves it ignored, an ignored SIGINT is inherited, and the view's Ctrl-C
    below would never arrive (tests/test_interrupt.py does the same)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.slow  # a full-order walk, a server process and a Node client
def test_a_foxglove_client_receives_and_decodes_the_scene(full_log: Path, client_dir: Path) -> None:
    view = subprocess.Popen([sys.executable, "-m", "coloco", "view", str(full_log), "--port", "0", "--speed", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            preexec_fn=_as_in_a_terminal)  # fmt: skip
    try:
        out, err = _Lines(view.stdout), _Lines(view.stderr)  # both drained: a full pipe would block the server
        line = out.until("serving ", timeout=120)
        url = line.split(" on ", 1)[1].split()[0]
        host, port = url.removeprefix("ws://").rsplit(":", 1)
        assert host == "127.0.0.1"
        listening = [s for _, s in sockets_of([view.pid]) if s.listening]
        assert any(s.local_port == int(port) for s in listening), listening
        assert all(s.local in LOOPBACK_HEX for s in listening), listening  # this machine only

        # The run is 1.28 s simulated, played at twice its speed with a 2 s pause: 6 s see two passes.
        client = subprocess.run(["node", "client.mjs", url, ",".join(SUBSCRIBED), "6"], cwd=client_dir,
                                capture_output=True, text=True, timeout=120)
        assert client.returncode == 0, client.stderr
        report = json.loads(client.stdout)
        assert report["subprotocol"] == "foxglove.sdk.v1" and not report["errors"], report["errors"]
        assert report["server"] == f"coloco view {full_log.name}" and "time" in report["capabilities"]
        assert report["times"] > 0 and report["lastTime"] <= 1_279_000_000  # simulated ns, not wall clock
        for topic, schema in SUBSCRIBED.items():
            got = report["topics"][topic]
            assert got["schemaName"] == schema, topic
            assert got["received"] > 0 and got["decoded"] == got["received"], (topic, got["failures"])
        frames = report["topics"]["/tf"]["frames"]
        assert {"agent1/torso", "agent1/ee", "agent2/rr_foot", "agent2/arm_wrist"} <= set(frames) and len(frames) == 44
        robots = set(report["topics"]["/scene/robots"]["entities"])
        assert {"agent1/torso", "agent2/fl_thigh", "agent2/ee"} <= robots  # sent on subscription and at each pass
        assert report["topics"]["/scene/bars"]["entities"] == ["bar/1"]
        assert any("planned sample" in text for text in report["topics"]["/events"]["samples"])
        assert view.poll() is None  # still serving

        view.send_signal(signal.SIGINT)  # Ctrl-C
        try:
            code = view.wait(timeout=120)  # a hang detector: seconds on a loaded machine
        except subprocess.TimeoutExpired:
            status = Path(f"/proc/{view.pid}/status").read_text().splitlines()
            pytest.fail(f"coloco view ignored SIGINT for 120 s: {[s for s in status if s.startswith(('State', 'Sig'))]}"
                        f"; stderr {err.seen[-5:]}")  # fmt: skip
        assert code == 0
        assert any("stopped" in line for line in err.rest(timeout=10))
    finally:
        if view.poll() is None:
            view.kill()
        view.wait(timeout=30)
        for stream in (view.stdout, view.stderr):
            stream.close()


def test_view_plays_a_reduced_order_log_once_as_fast_as_possible(capsys) -> None:
    assert main(["view", str(REDUCED_LOG), "--port", "0", "--speed", "0", "--passes", "1"]) == 0
    out = capsys.readouterr().out
    assert "on ws://127.0.0.1:" in out and "Foxglove WebSocket" in out


def test_view_rejects_a_negative_speed(capsys) -> None:
    assert main(["view", str(REDUCED_LOG), "--speed", "-1"]) == 2
    assert "speed" in capsys.readouterr().err


def test_view_says_so_when_the_port_is_taken(capsys) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["view", str(REDUCED_LOG), "--port", str(port), "--passes", "1"]) == 2
    err = capsys.readouterr().err
    assert f"cannot serve on 127.0.0.1:{port}" in err and "in use" in err
