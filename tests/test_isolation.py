# SPDX-License-Identifier: Apache-2.0
"""Two process runs at once on one machine never see each other, and nothing of a real run listens off
loopback, speaks UDP or joins a multicast group. Multi-host configuration: the files of
deploy/multihost/ fit the installed Zenoh, are applied on top of the closed defaults (which hold
without them), a role served by a separate process over them gives the same run, and the hub's
access-control list drops what it does not allow."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import procfs
import pytest
import toy_roles as toy
import zenoh
from live_launch import LiveLaunch, capturing
from log_checks import content, rejections, run_ids

from coloco.bus.log_layout import RUN_METADATA
from coloco.bus.log_reader import inspect
from coloco.bus.memory import MemoryBus
from coloco.bus.zenoh_bus import Timeouts
from coloco.bus.zenoh_config import (
    ZenohEndpoints,
    client_config,
    free_tcp_port,
    hub_config,
    mesh_endpoints,
    open_session,
    peer_config,
)
from coloco.bus.zenoh_files import endpoints_from_files, read_zenoh_file
from coloco.deploy.run.launch import LaunchOptions, launch
from coloco.deploy.run.processes import LinksSpec, ProcessRun, RecorderSpec, RoleSpec
from coloco.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
SHORT = Path(__file__).resolve().parent / "fixtures" / "short-n2.yaml"
LOSSY = ROOT / "deploy/net/lossy.yaml"
SEEDS = (5, 6)  # different link fates: a message of the other run would show in the log content


def hub_port(endpoints: tuple[str, ...]) -> int:
    (endpoint,) = endpoints
    return int(endpoint.rpartition(":")[2])


@pytest.mark.slow
def test_two_runs_at_once_stay_apart_and_closed(tmp_path) -> None:
    solo = {}
    for seed in SEEDS:  # the same runs alone (in-memory bus: the same messages as processes, test_cosim.py)
        summary, out = launch(SHORT, LaunchOptions(transport="memory", out=tmp_path / f"solo{seed}", net=LOSSY,
                                                   seed=seed, plots=False))  # fmt: skip
        assert summary["ok"]
        solo[seed] = content(out / "log.mcap")
    assert solo[SEEDS[0]] != solo[SEEDS[1]]

    groups_before = procfs.multicast_groups()
    with capturing():
        runs = {seed: LiveLaunch(SHORT, LaunchOptions(out=tmp_path / f"run{seed}", net=LOSSY, seed=seed, plots=False))
                for seed in SEEDS}  # fmt: skip
        for live in runs.values():
            live.start()
        try:
            for live in runs.values():
                live.wait_tick(20)
            # Both runs are live: every socket is TCP on loopback, each child talks only to its own hub.
            children = {seed: list(live.pids.values()) for seed, live in runs.items()}
            everyone = [os.getpid(), *(pid for pids in children.values() for pid in pids)]
            assert procfs.exposure(everyone) == []
            ports = {seed: hub_port(live.run.hub_endpoints) for seed, live in runs.items()}
            assert ports[SEEDS[0]] != ports[SEEDS[1]]
            # The hubs listen in this process; each child listens on its own mesh port only (the port its
            # launcher picked) and talks only to its own run: its hub and the other roles' mesh ports.
            mesh = {seed: {pid: int(live.run.mesh[i].rpartition(":")[2]) for i, pid in live.pids.items()}
                    for seed, live in runs.items()}  # fmt: skip
            for seed in runs:
                assert sorted(mesh[seed]) == sorted(children[seed])
                assert len(set(mesh[seed].values())) == len(children[seed])
            listening = sorted((pid, s.local_port) for pid, s in procfs.sockets_of(everyone) if s.listening)
            expected = [(os.getpid(), port) for port in ports.values()]
            expected += [(pid, port) for by_pid in mesh.values() for pid, port in by_pid.items()]
            assert listening == sorted(expected)
            for seed, pids in children.items():
                # The socket tables are read one process after another: a connection being set up (or a duplicate
                # being dropped) may show one end only; read them again before calling it a stray.
                for _attempt in range(5):
                    held = [(pid, s) for pid, s in procfs.sockets_of(pids) if not s.listening]
                    own_ends = {ports[seed], *mesh[seed].values(), *(s.local_port for _pid, s in held)}
                    stray = [(pid, s) for pid, s in held if s.remote_port not in own_ends]
                    if not stray:
                        break
                    time.sleep(0.2)
                assert len(held) >= len(pids)  # each child holds its connection to the hub …
                assert stray == [], seed  # … and the others only to this run's hub and roles, whichever side dialled
            assert procfs.multicast_groups() <= groups_before
            outcomes = {seed: live.join() for seed, live in runs.items()}
        finally:
            for live in runs.values():
                if live.thread.is_alive():
                    live.abandon()
        for live in runs.values():
            assert procfs.wait_gone(live.pids.values(), 30.0) == []

    run_id = {seed: live.run.run_id for seed, live in runs.items()}
    assert run_id[SEEDS[0]] != run_id[SEEDS[1]]
    for seed, (summary, out) in outcomes.items():
        log = out / "log.mcap"
        assert summary["ok"] and summary["log_complete"], summary.get("failure")
        assert run_ids(log) == {run_id[seed]: summary["messages"]}
        assert inspect(log)["metadata"][RUN_METADATA]["run_id"] == run_id[seed]
        assert summary["rejected"] == {} and rejections(log) == []
        assert runs[seed].result.rejection_total() == 0  # no participant saw a payload of the other run
        assert content(log) == solo[seed]


# -- multi-host configuration (deploy/multihost/, bus/zenoh_files.py) ---------------------------------

MULTIHOST = ROOT / "deploy/multihost"
TOY_TIMEOUTS = Timeouts(startup_s=60.0, tick_s=30.0, shutdown_s=10.0, kill_grace_s=1.0)


def config_value(config: zenoh.Config, key: str) -> object:
    return json.loads(config.get_json(key))


def test_without_files_every_session_is_closed_and_on_loopback() -> None:
    endpoints = endpoints_from_files()
    assert endpoints == ZenohEndpoints()
    hub = hub_config(("tcp/127.0.0.1:7447",), (), endpoints.hub_session_overrides())
    client = client_config(endpoints.role_connect(("tcp/127.0.0.1:7447",)), endpoints.client_session_overrides())
    for config, mode in ((hub, "router"), (client, "client")):
        assert config_value(config, "mode") == mode
        assert config_value(config, "scouting/multicast/enabled") is False
        assert config_value(config, "scouting/gossip/enabled") is False
        assert config_value(config, "transport/shared_memory/enabled") is False
    assert config_value(hub, "listen/endpoints") == ["tcp/127.0.0.1:7447"]
    assert config_value(client, "listen/endpoints") == []
    assert config_value(client, "connect/endpoints") == ["tcp/127.0.0.1:7447"]


def test_a_mesh_peer_listens_on_its_own_loopback_port_only_and_multi_host_settings_keep_the_star() -> None:
    endpoints = ZenohEndpoints()
    own, other = mesh_endpoints(2)
    assert own != other and all(ep.startswith("tcp/127.0.0.1:") for ep in (own, other))
    peer = peer_config(own, ("tcp/127.0.0.1:7447", other), endpoints.client_session_overrides())
    assert config_value(peer, "mode") == "peer"
    assert config_value(peer, "scouting/multicast/enabled") is False
    assert config_value(peer, "scouting/gossip/enabled") is False
    assert config_value(peer, "transport/shared_memory/enabled") is False
    assert config_value(peer, "listen/endpoints") == [own]
    assert config_value(peer, "connect/endpoints") == ["tcp/127.0.0.1:7447", other]
    assert endpoints.meshed(remote_roles=False)
    assert not endpoints.meshed(remote_roles=True)
    for multi_host in (ZenohEndpoints(mesh=False), ZenohEndpoints(hub_connect=("tcp/10.0.0.6:7447",)),
                       ZenohEndpoints(client_connect=("tcp/10.0.0.5:7447",)),
                       ZenohEndpoints(hub_overrides={"access_control/enabled": True}),
                       ZenohEndpoints(client_overrides={"transport/link/tls/root_ca_certificate": "ca.pem"})):
        assert not multi_host.meshed(remote_roles=False), multi_host


def test_the_shipped_multihost_files_fit_the_installed_zenoh_and_are_applied() -> None:
    for name in ("hub-lan", "roles-lan", "hub-tls-acl", "roles-tls"):
        assert read_zenoh_file(MULTIHOST / f"{name}.yaml", check_files=False)  # every key known to Zenoh
    lan = endpoints_from_files(MULTIHOST / "hub-lan.yaml", MULTIHOST / "roles-lan.yaml")
    assert (lan.hub_listen, lan.client_connect) == (("tcp/10.0.0.5:7447",), ("tcp/10.0.0.5:7447",))
    assert lan.hub_overrides == {} and lan.client_overrides == {}

    tls = endpoints_from_files(MULTIHOST / "hub-tls-acl.yaml", MULTIHOST / "roles-tls.yaml", check_files=False)
    hub = hub_config(tls.hub_listen, tls.hub_connect, tls.hub_session_overrides())
    client = client_config(tls.role_connect(tls.hub_listen), tls.client_session_overrides())
    assert config_value(hub, "listen/endpoints") == ["tls/10.0.0.5:7447"]
    assert config_value(hub, "transport/link/tls/enable_mtls") is True
    assert config_value(hub, "access_control/default_permission") == "deny"
    assert config_value(client, "connect/endpoints") == ["tls/10.0.0.5:7447"]
    assert config_value(client, "transport/link/tls/connect_certificate") == "/etc/coloco/tls/role.pem"
    assert config_value(client, "listen/endpoints") == []  # still listening on nothing
    for config in (hub, client):  # the closed defaults hold under the files
        assert config_value(config, "scouting/multicast/enabled") is False
        assert config_value(config, "transport/link/tx/lease") == 3000
    with pytest.raises(ConfigError, match=r"hub-tls-acl.yaml: transport/link/tls/root_ca_certificate: no such file"):
        endpoints_from_files(MULTIHOST / "hub-tls-acl.yaml")  # the lab's certificates are not here


@pytest.mark.parametrize(("text", "field", "reason"), [
    ("listen: {endpoints: [tcp/127.0.0.1:1]}\ntransport: {link: {tls: {nope: 1}}}", "transport/link/tls/nope",
     "unknown key"),
    ("access_control: {enabled: true, default_permission: maybe}", "access_control/default_permission", "Zenoh"),
    ("mode: peer", "mode", "coloco sets the mode"),
    ("scouting: {multicast: {enabled: true}}", "scouting/multicast/enabled", "stays off"),
    ("[1, 2]", "", "expected a mapping"),
    ("listen: {endpoints: [tcp/127.0.0.1:1", "", "not YAML"),
])  # fmt: skip
def test_a_bad_zenoh_file_is_named_with_its_key(tmp_path, text, field, reason) -> None:
    path = tmp_path / "hub.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        endpoints_from_files(hub=path)
    assert (err.value.file, err.value.field) == (str(path), field) and reason in err.value.reason
    assert "\n" not in str(err.value)


def test_roles_may_not_listen(tmp_path) -> None:
    path = tmp_path / "roles.yaml"
    path.write_text("listen: {endpoints: [tcp/127.0.0.1:9]}")
    with pytest.raises(ConfigError, match="listen/endpoints: role sessions listen on nothing"):
        endpoints_from_files(roles=path)


def toy_specs() -> list[RoleSpec]:
    return [RoleSpec("toy_roles:make_world", {"finish_at": 40}), RoleSpec("toy_roles:make_supervisor"),
            RoleSpec("toy_roles:make_agent", {"index": 1}), RoleSpec("toy_roles:make_agent", {"index": 2})]


@pytest.fixture(scope="module")
def toy_reference() -> list:
    recorder = toy.ListRecorder()
    MemoryBus("ref", toy.make_roles(2, finish_at=40), links=toy.ToyLinks(), recorder=recorder).run(100)
    return recorder.comparable()


def serve_elsewhere(run_id: str, index: int, spec: RoleSpec, roles_file: Path) -> subprocess.Popen:
    """Start the process a role host would run (tests/remote_role.py), with tests/ importable."""
    here = Path(__file__).resolve().parent
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(here), os.environ.get("PYTHONPATH", "")])}
    args = {"run_id": run_id, "index": index, "factory": spec.factory, "kwargs": dict(spec.kwargs),
            "links": "toy_roles:ToyLinks", "roles": str(roles_file)}  # fmt: skip
    return subprocess.Popen([sys.executable, str(here / "remote_role.py"), json.dumps(args)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)  # fmt: skip


@pytest.mark.slow
def test_a_role_served_from_another_host_by_files_gives_the_same_run(tmp_path, toy_reference) -> None:
    """The split deployment on one machine: the hub listens where its file says, agent/2 is served by a
    separate process (what another host runs) that connects where the roles' file says."""
    port = free_tcp_port()
    (tmp_path / "hub.yaml").write_text(f"listen: {{endpoints: [tcp/127.0.0.1:{port}]}}\n")
    (tmp_path / "roles.yaml").write_text(f"connect: {{endpoints: [tcp/127.0.0.1:{port}]}}\n")
    endpoints = endpoints_from_files(tmp_path / "hub.yaml", tmp_path / "roles.yaml")
    log = tmp_path / "log.rec"
    specs = toy_specs()
    remote_index = 3
    run = ProcessRun("split-run", specs, LinksSpec("toy_roles:ToyLinks"),
                     RecorderSpec("toy_roles:FileRecorder", {"path": str(log)}), max_ticks=100, timeouts=TOY_TIMEOUTS,
                     endpoints=endpoints, remote={remote_index})  # fmt: skip
    remote = None
    with run:
        run.start()
        assert run.hub_endpoints == (f"tcp/127.0.0.1:{port}",) and remote_index not in run.pids
        remote = serve_elsewhere("split-run", remote_index, specs[remote_index], tmp_path / "roles.yaml")
        try:
            result = run.wait()
            assert remote.wait(timeout=60) == 0, remote.stderr.read() if remote.stderr else ""
        finally:
            if remote.poll() is None:
                remote.kill()
                remote.wait()
    assert result.ok, result.report()
    rows, rejected, closed = toy.read_file_records(str(log))
    assert closed and rows == toy_reference and rejected == []
    assert set(result.summaries) == {"simhost", "supervisor", "agent/1", "agent/2"}


@pytest.mark.slow
def test_the_hub_access_control_drops_what_its_rules_do_not_allow(tmp_path, toy_reference) -> None:
    """The ACL of deploy/multihost/hub-tls-acl.yaml with a subject this machine can tell apart without
    certificates: roles reach the hub over a Unix socket (allowed), a foreign session over TCP (not)."""
    port = free_tcp_port()
    socket_path = tmp_path / "hub.sock"
    acl = read_zenoh_file(MULTIHOST / "hub-tls-acl.yaml", check_files=False)
    acl = {k: v for k, v in acl.items() if k.startswith("access_control/")}
    acl["access_control/subjects"] = [{"id": "lab-roles", "link_protocols": ["unixsock-stream"]}]
    hub = {"listen": {"endpoints": [f"tcp/127.0.0.1:{port}", f"unixsock-stream/{socket_path}"]}}
    for key, value in acl.items():
        hub.setdefault("access_control", {})[key.split("/", 1)[1]] = value
    (tmp_path / "hub.yaml").write_text(json.dumps(hub))
    (tmp_path / "roles.yaml").write_text(json.dumps({"connect": {"endpoints": [f"unixsock-stream/{socket_path}"]}}))
    endpoints = endpoints_from_files(tmp_path / "hub.yaml", tmp_path / "roles.yaml")
    log = tmp_path / "log.rec"
    gate = tmp_path / "open"
    specs = [*toy_specs(), RoleSpec("toy_roles:make_gate", {"path": str(gate), "at_tick": 5})]
    with ProcessRun("acl-run", specs, LinksSpec("toy_roles:ToyLinks"),
                    RecorderSpec("toy_roles:FileRecorder", {"path": str(log)}), max_ticks=100, timeouts=TOY_TIMEOUTS,
                    endpoints=endpoints) as run:  # fmt: skip
        run.start()
        waiter = threading.Thread(target=lambda: results.append(run.wait()), daemon=True)
        results: list = []
        waiter.start()
        deadline = time.monotonic() + 60
        while not toy.gate_held(gate):  # every participant joined through the ACL; the gate holds tick 5
            assert time.monotonic() < deadline and waiter.is_alive(), "the run did not start through the ACL"
            time.sleep(0.01)
        garbage = b"\xc1 not msgpack"
        for connect, n in ((f"tcp/127.0.0.1:{port}", 7), (f"unixsock-stream/{socket_path}", 3)):
            foreign = open_session(client_config((connect,)))
            try:
                for _ in range(n):
                    foreign.put("coloco/acl-run/state/world", garbage, congestion_control=zenoh.CongestionControl.BLOCK)
                time.sleep(0.3)
            finally:
                foreign.close()
        gate.touch()
        waiter.join(60)
    (result,) = results
    assert result.ok, result.report()
    rows, _rejected, closed = toy.read_file_records(str(log))
    assert closed and rows == toy_reference
    for agent in ("agent/1", "agent/2"):  # only the 3 payloads from the allowed link reached the roles
        assert result.rejections[agent] == {("state/world", "msgpack"): 3}
