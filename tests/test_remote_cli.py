# SPDX-License-Identifier: Apache-2.0
"""Roles on other hosts from the command line: ``coloco launch … --listen EP --remote agent/2`` waits for the
role, ``coloco serve agent/2 --connect EP --run RUN_ID`` (a separate command, as on another host) joins the
run; the run is the all-local run, message for message. On 127.0.0.1, plain TCP: no certificates may be
made here, so the TLS files of deploy/multihost/ are checked as configuration only."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import procfs
import pytest
import zenoh
from log_checks import content
from procfs import sockets_of

from coloco.bus.zenoh_bus import Timeouts
from coloco.bus.zenoh_config import ZenohEndpoints, client_config, free_tcp_port, hub_config, open_hub, open_session
from coloco.bus.zenoh_files import endpoints_from_files
from coloco.cli import main
from coloco.deploy.cli.cmd_launch import _endpoints
from coloco.deploy.run.launch import LaunchOptions, launch
from coloco.deploy.run.processes import LinksSpec, ProcessRun, RoleSpec
from coloco.deploy.run.remote import SetupError, SetupResponder, request_setup

ROOT = Path(__file__).resolve().parents[1]
SHORT = ROOT / "tests/fixtures/short-n2.yaml"
LOSSY = ROOT / "deploy/net/lossy.yaml"
MULTIHOST = ROOT / "deploy/multihost"


def _value(config: zenoh.Config, key: str) -> object:
    return json.loads(config.get_json(key))


def test_the_sessions_the_commands_open_are_closed_and_explicit() -> None:
    """What ``launch --listen`` gives the hub and ``serve --connect`` (with a roles file) gives its session."""
    endpoints = _endpoints(argparse.Namespace(zenoh_config=None, listen="tcp/127.0.0.1:7447"))
    hub = hub_config(endpoints.hub_listen, endpoints.hub_connect, endpoints.hub_session_overrides())
    roles = endpoints_from_files(roles=MULTIHOST / "roles-tls.yaml", check_files=False)
    serve = client_config(("tcp/127.0.0.1:7447",), roles.client_session_overrides())
    for config in (hub, serve):
        assert _value(config, "scouting/multicast/enabled") is False
        assert _value(config, "scouting/gossip/enabled") is False
    assert _value(hub, "listen/endpoints") == ["tcp/127.0.0.1:7447"] and _value(hub, "connect/endpoints") == []
    assert _value(serve, "listen/endpoints") == [] and _value(serve, "connect/endpoints") == ["tcp/127.0.0.1:7447"]
    assert _value(serve, "transport/link/tls/connect_certificate") == "/etc/coloco/tls/role.pem"  # the TLS flag's file
    hub_tls = _endpoints(argparse.Namespace(zenoh_config=MULTIHOST / "hub-lan.yaml", listen=None))
    assert hub_tls.hub_listen == ("tcp/10.0.0.5:7447",)  # a hub file's own listen endpoint, when no --listen


def test_the_launcher_answers_a_role_host_with_its_setup_and_refuses_others() -> None:
    hub, listen = open_hub(ZenohEndpoints())
    client = open_session(client_config(listen))
    responder = SetupResponder(hub, "run-9", {"agent/2": {"index": 3, "scenario": {"name": "x"}}})
    try:
        assert request_setup(client, "run-9", "agent/2", 10.0) == {"index": 3, "scenario": {"name": "x"}}
        with pytest.raises(SetupError, match=r"expects no role 'agent/1' from another host \(remote roles: agent/2"):
            request_setup(client, "run-9", "agent/1", 10.0)
        with pytest.raises(SetupError, match="no launcher of run 'run-8' answered"):
            request_setup(client, "run-8", "agent/2", 0.6)
    finally:
        responder.close()
        client.close()
        hub.close()


def test_serve_without_a_launcher_says_so(capsys) -> None:
    port = free_tcp_port()
    assert main(["serve", "agent/2", "--connect", f"tcp/127.0.0.1:{port}", "--run", "nobody", "--timeout", "1"]) == 2
    err = capsys.readouterr().err
    assert "agent/2" in err and "could not connect" in err and f"tcp/127.0.0.1:{port}" in err


def test_a_remote_role_that_never_comes_is_named(tmp_path: Path) -> None:
    """Toy roles (quick to start): the local ones join, agent/2 is remote and never comes; the run fails at
    tick 0 naming it, ``remote_s`` after the others joined."""
    specs = [RoleSpec("toy_roles:make_world", {"finish_at": 40}), RoleSpec("toy_roles:make_supervisor"),
             RoleSpec("toy_roles:make_agent", {"index": 1}),  # agent/2: never built here, its name names it
             RoleSpec("toy_roles:make_agent", {"index": 2, "name": "agent/2"})]
    timeouts = Timeouts(startup_s=60.0, tick_s=30.0, shutdown_s=10.0, kill_grace_s=1.0, remote_s=1.0)
    with ProcessRun("lonely", specs, LinksSpec("toy_roles:ToyLinks"), max_ticks=100, timeouts=timeouts,
                    remote={3}) as run:  # fmt: skip
        run.start()
        pids = list(run.pids.values())
        result = run.wait()
    assert result.failure is not None and (result.failure.role, result.failure.tick) == ("agent/2", 0)
    assert "1 of 4 participants did not join within 1 s of the others (agent/2)" in result.failure.reason
    assert procfs.wait_gone(pids, 10.0) == []


@pytest.fixture(scope="module")
def local_lossy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """short-n2 over the lossy profile, every role local (in-memory bus: the same messages as processes)."""
    out = tmp_path_factory.mktemp("local")
    summary, _ = launch(SHORT, LaunchOptions(transport="memory", out=out, net=LOSSY, seed=7, plots=False))
    assert summary["ok"]
    return out


@pytest.mark.slow  # processes (≈ 20 s)
def test_a_role_served_by_coloco_serve_gives_the_all_local_run(tmp_path: Path, local_lossy: Path) -> None:
    port = free_tcp_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    out = tmp_path / "run"
    launcher = subprocess.Popen([sys.executable, "-m", "coloco", "launch", str(SHORT), "--net", str(LOSSY), "--seed",
                                 "7", "--listen", endpoint, "--remote", "agent/2", "--run-id", "split-1", "--out",
                                 str(out), "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                start_new_session=True)  # fmt: skip
    serve: subprocess.Popen | None = None
    pids: list[int] = []
    try:
        assert launcher.stderr is not None
        hint = next(line for line in launcher.stderr if line.startswith("waiting up to"))
        command = hint.split("there run: ", 1)[1].split()
        assert command == ["coloco", "serve", "agent/2", "--connect", endpoint, "--run", "split-1"]
        serve = subprocess.Popen([sys.executable, "-m", *command], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True, start_new_session=True)  # a separate command, as on another host
        deadline = time.monotonic() + 90
        served: set[tuple[int, procfs.InetSocket]] = set()  # every socket seen while it serves: the run is short
        while (titles := procfs.titled("split-1")).keys() != {"simhost", "supervisor", "agent/1", "agent/2",
                                                              "recorder"} or not (out / "log.mcap").exists():
            assert launcher.poll() is None and serve.poll() is None and time.monotonic() < deadline, titles
            served.update(sockets_of([serve.pid]))
            time.sleep(0.05)
        served.update(sockets_of([serve.pid]))
        assert titles["agent/2"] == serve.pid  # the remote role is the serve command itself, not a child here
        pids = [launcher.pid, serve.pid, *titles.values()]
        # Closed: nothing off loopback, no UDP; the hub listens on --listen only; the role host listens on
        # nothing and talks to the hub's endpoint only.
        assert procfs.exposure(pids) == []
        assert {s.local_port for _, s in sockets_of([launcher.pid]) if s.listening} == {port}
        assert served and not any(s.listening for _, s in served)
        assert {(s.remote, s.remote_port) for _, s in served} == {("0100007F", port)}
        stdout, _ = launcher.communicate(timeout=120)
        _, serve_err = serve.communicate(timeout=60)
    finally:
        for proc in (launcher, serve):
            if proc is not None and proc.poll() is None:
                proc.kill()
            if proc is not None:
                proc.wait(timeout=30)
        for pid in procfs.wait_gone(pids, 10.0):  # a failing test leaves nothing behind
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
    assert launcher.returncode == 0, stdout
    assert serve.returncode == 0, serve_err
    assert "serving agent/2 of run split-1 (launch index 3)" in serve_err
    assert content(out / "log.mcap") == content(local_lossy / "log.mcap")  # every message, fate and delivery tick
    remote, local = (json.loads((d / "summary.json").read_text()) for d in (out, local_lossy))
    for key in ("ticks", "final_error_m", "links", "messages", "converged"):
        assert remote[key] == local[key], key
