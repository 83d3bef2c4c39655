# SPDX-License-Identifier: Apache-2.0
"""The Zenoh transport, one process per role: same messages as the memory bus, closed network,
bad payloads counted, dead processes reported and reaped."""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import msgpack
import numpy as np
import pytest
import toy_roles as toy
import zenoh
from procfs import ANY_HEX, LOOPBACK_HEX, multicast_groups, sockets_of

from coloco.bus import conductor, control
from coloco.bus.envelope import DecodeError, Envelope
from coloco.bus.memory import MemoryBus
from coloco.bus.result import RunResult
from coloco.bus.role import Publish
from coloco.bus.scheduler import Outbox, announce
from coloco.bus.zenoh_bus import ParticipantAbortError, Timeouts, ZenohRoleRunner
from coloco.bus.zenoh_config import (
    ZenohEndpoints,
    client_config,
    client_endpoints,
    mesh_endpoints,
    open_hub,
    open_session,
    peer_config,
)
from coloco.deploy.run.processes import LinksSpec, ProcessRun, RecorderSpec, RoleSpec, run_in_process

TIMEOUTS = Timeouts(startup_s=60.0, tick_s=30.0, shutdown_s=10.0, kill_grace_s=1.0)
LINKS = LinksSpec("toy_roles:ToyLinks")
_runs = itertools.count()


def run_id() -> str:
    return f"zt{os.getpid()}-{next(_runs)}"


def toy_specs(n_agents: int = 2) -> list[RoleSpec]:
    specs = [RoleSpec("toy_roles:make_world", {"finish_at": 40}), RoleSpec("toy_roles:make_supervisor")]
    return specs + [RoleSpec("toy_roles:make_agent", {"index": i}) for i in range(1, n_agents + 1)]


def assert_reaped(pids: list[int]) -> None:
    """Every child PID is gone (reaped: no /proc entry, or at least no longer our child)."""
    for pid in pids:
        stat = Path(f"/proc/{pid}/stat")
        if stat.exists():
            try:
                fields = stat.read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            assert int(fields[1]) != os.getpid(), f"child {pid} still exists (state {fields[0]})"


class LiveRun:
    """A ProcessRun whose conductor runs in a thread, so the test can act while it is live."""

    def __init__(self, run: ProcessRun):
        self.run = run
        self.result: RunResult | None = None
        self.thread = threading.Thread(target=self._wait, daemon=True)

    def _wait(self) -> None:
        self.result = self.run.wait()

    def start(self) -> LiveRun:
        self.run.start()
        self.thread.start()
        return self

    def wait_for(self, condition, timeout: float = 60.0) -> None:
        deadline = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < deadline, "condition not reached in time"
            assert self.thread.is_alive(), f"run ended early: {self.result and self.result.report()}"
            time.sleep(0.01)

    def join(self, timeout: float = 60.0) -> RunResult:
        self.thread.join(timeout)
        assert not self.thread.is_alive(), "run did not end in time"
        assert self.result is not None
        return self.result


@pytest.fixture
def live_run() -> Iterator:
    started: list[LiveRun] = []

    def make(*args, **kwargs) -> LiveRun:
        live = LiveRun(ProcessRun(*args, **kwargs))
        started.append(live)
        return live.start()

    yield make
    for live in started:
        pids = list(live.run.pids.values())
        live.run.close()
        live.thread.join(30)
        assert_reaped(pids)


@pytest.fixture(scope="module")
def memory_reference() -> tuple[RunResult, list]:
    recorder = toy.ListRecorder()
    result = MemoryBus("ref", toy.make_roles(2, finish_at=40), links=toy.ToyLinks(), recorder=recorder).run(100)
    return result, recorder.comparable()


def without_run(rows: list) -> list:
    return rows  # comparable rows carry no run id or wall time already


@pytest.fixture(scope="module")
def zenoh_reference(tmp_path_factory) -> tuple[RunResult, list, list]:
    log = tmp_path_factory.mktemp("zref") / "log.rec"
    with ProcessRun(run_id(), toy_specs(), LINKS, RecorderSpec("toy_roles:FileRecorder", {"path": str(log)}),
                    max_ticks=100, timeouts=TIMEOUTS) as run:
        run.start()
        pids = list(run.pids.values())
        result = run.wait()
    assert_reaped(pids)
    sent, rejected, closed = toy.read_file_records(str(log))
    assert closed, "the recorder did not close its log"
    return result, sent, rejected


@pytest.mark.slow
def test_processes_give_the_memory_bus_messages_and_delivery_ticks(memory_reference, zenoh_reference) -> None:
    mem, mem_rows = memory_reference
    zen, zen_rows, rejected = zenoh_reference
    assert zen.ok, zen.report()
    assert (zen.ticks, zen.finished_by) == (mem.ticks, mem.finished_by) == (41, ("simhost",))
    assert len(zen_rows) == len(mem_rows) > 100
    assert zen_rows == mem_rows  # key, sender, seq, tick, type, version, body, fates per receiver
    assert zen.summaries == mem.summaries  # includes each role's full delivery trace (tick, order, copy)
    assert zen.links == mem.links
    assert rejected == [] and zen.rejection_total() == 0


@pytest.mark.slow
def test_every_process_reports_its_cpu_and_wake_ups_over_the_ticking(memory_reference, zenoh_reference) -> None:
    mem, _ = memory_reference
    zen, _, _ = zenoh_reference
    assert mem.usage == {}  # one process: nothing to split
    assert sorted(zen.usage) == sorted([*zen.summaries, control.RECORDER, conductor.LAUNCHER])
    for name, (cpu_s, switches) in zen.usage.items():
        assert 0.0 < cpu_s < 60.0 and switches >= zen.ticks, (name, cpu_s, switches)  # it waited at least per tick
    # the roles' own ticks, on both transports: every role, no recorder, within its process's CPU
    assert sorted(mem.tick_cpu) == sorted(zen.tick_cpu) == sorted(zen.summaries)
    for name, tick_cpu in zen.tick_cpu.items():
        assert 0.0 < tick_cpu < zen.usage[name][0], (name, tick_cpu, zen.usage[name])
    assert all(t > 0.0 for t in mem.tick_cpu.values())


def test_a_bye_carries_its_process_usage_and_a_bad_one_is_refused() -> None:
    bye = control.Bye(3, {"a": 1}, (("k", "schema", 2),), (("simhost", (1, 1, 0, 1, 0)),), 0, 1.25, 42, 0.5)
    assert control.decode_bye(control.encode(bye)) == bye
    older = control.decode_bye(msgpack.packb({"ticks": 3, "summary": {}, "rej": [], "links": [], "reports": 0}))
    assert older.cpu_s == 0.0 and older.switches == 0 and older.tick_cpu_s == 0.0
    bad = [(-1.0, 0, 0.0), (float("nan"), 0, 0.0), (True, 0, 0.0), ("1", 0, 0.0), (1.0, -3, 0.0), (1.0, 2.5, 0.0),
           (1.0, 0, -0.1), (1.0, 0, float("inf")), (1.0, 0, False), (1.0, 0, "0.5")]  # fmt: skip
    for cpu, csw, tcpu in bad:
        raw = msgpack.packb({"ticks": 3, "summary": {}, "rej": [], "links": [], "reports": 0, "cpu": cpu, "csw": csw,
                             "tcpu": tcpu})  # fmt: skip
        with pytest.raises(DecodeError):
            control.decode_bye(raw)


def test_run_in_process_takes_the_same_specs(zenoh_reference, tmp_path) -> None:
    log = tmp_path / "log.rec"
    result = run_in_process("inproc", toy_specs(), LINKS, RecorderSpec("toy_roles:FileRecorder", {"path": str(log)}),
                            max_ticks=100)
    rows, _, closed = toy.read_file_records(str(log))
    assert result.ok and closed and rows == zenoh_reference[1]


@pytest.mark.slow
@pytest.mark.parametrize("mesh", [True, False], ids=["mesh", "star"])
def test_two_process_runs_are_identical(zenoh_reference, tmp_path, mesh) -> None:
    """Again, and as a star of clients around the hub (the multi-host topology): the same run."""
    log = tmp_path / "log.rec"
    with ProcessRun(run_id(), toy_specs(), LINKS, RecorderSpec("toy_roles:FileRecorder", {"path": str(log)}),
                    max_ticks=100, timeouts=TIMEOUTS, endpoints=ZenohEndpoints(mesh=mesh)) as run:
        run.start()
        assert bool(run.mesh) == mesh and len(run.mesh) in (0, len(run.specs))
        result = run.wait()
    first, first_rows, _ = zenoh_reference
    rows, _, closed = toy.read_file_records(str(log))
    assert result.ok and closed
    assert rows == first_rows
    assert result.summaries == first.summaries


def _forged_state(rid: str, **fields) -> bytes:
    env = {"run_id": rid, "key": "state/world", "sender": "simhost", "seq": 30, "tick": 30, "wall_ns": 0,
           "type": "toy/State", "version": 1, "body": {"tick": 30, "value": 1, "pos": [0.0, 0.0, 0.0]}}
    env.update(fields)
    return Envelope(**env).encode()


@pytest.mark.slow
def _gated_run(live_run, tmp_path: Path) -> tuple[str, Path, Path, LiveRun]:
    """The toy run with a gate that holds it at tick 5 until ``gate`` exists: (run id, gate, log, live run),
    once every process joined and the gate holds."""
    rid = run_id()
    gate = tmp_path / "open"
    log = tmp_path / "log.rec"
    specs = [*toy_specs(), RoleSpec("toy_roles:make_gate", {"path": str(gate), "at_tick": 5})]
    live = live_run(rid, specs, LINKS, RecorderSpec("toy_roles:FileRecorder", {"path": str(log)}),
                    max_ticks=100, timeouts=TIMEOUTS)
    live.wait_for(lambda: toy.gate_held(gate))
    return rid, gate, log, live


def test_closed_network_and_foreign_garbage_change_nothing(live_run, zenoh_reference, tmp_path) -> None:
    groups_before = multicast_groups()
    rid, gate, log, live = _gated_run(live_run, tmp_path)

    # Every socket of the run is on loopback; none is UDP (no scouting); no multicast group joined.
    seen = 0
    for pid, sock in sockets_of([os.getpid(), *live.run.pids.values()]):  # TCP/UDP only (no Unix, netlink)
        seen += 1
        assert sock.table.startswith("tcp"), f"pid {pid} has a {sock.table} socket"
        assert sock.local in LOOPBACK_HEX, f"pid {pid} bound {sock.local}"
        assert sock.remote in LOOPBACK_HEX | ANY_HEX, f"pid {pid} connected to {sock.remote}"
    assert seen >= 2 * len(live.run.pids)  # hub listener + each client's connection, both ends
    assert multicast_groups() == groups_before

    # A foreign session publishes garbage and forgeries on a key two roles subscribe to.
    bad = [b"\xc1garbage", msgpack.packb([1, 2]), _forged_state("other-run"), _forged_state(rid, version=9),
           _forged_state(rid, body={"tick": 1}), _forged_state(rid, sender="intruder"), _forged_state(rid)]
    foreign = open_session(client_config(client_endpoints(live.run.hub_endpoints)))
    try:
        for raw in bad:
            foreign.put(f"coloco/{rid}/state/world", raw, congestion_control=zenoh.CongestionControl.BLOCK)
        foreign.put(f"coloco/{rid}/_clock/done/simhost", b"\x00", congestion_control=zenoh.CongestionControl.BLOCK)
        # A garbage go and a replayed go of tick 2: every participant ignores and counts them.
        replay = control.encode(control.Go(2, ()))
        for raw in (b"\x00", replay):
            foreign.put(f"coloco/{rid}/_clock/go", raw, congestion_control=zenoh.CongestionControl.BLOCK)
        time.sleep(0.3)
    finally:
        foreign.close()
    gate.touch()
    result = live.join()
    assert result.ok, result.report()
    reference, ref_rows, _ = zenoh_reference
    rows, rejected, closed = toy.read_file_records(str(log))
    assert closed and rows == ref_rows
    assert {k: v for k, v in result.summaries.items() if k != "gate"} == reference.summaries
    expected = {("state/world", r): 1 for r in ("msgpack", "not-a-map", "run", "version", "schema", "sender")}
    expected[("state/world", "mismatch")] = 1  # well-formed, but not what simhost announced for seq 30
    expected[("_clock/go", "control")] = 2
    for agent in ("agent/1", "agent/2"):
        assert result.rejections[agent] == expected
    for other in ("simhost", "supervisor", "gate"):
        assert result.rejections[other] == {("_clock/go", "control"): 2}
    assert sorted({r[0] for r in rejected}) == ["agent/1", "agent/2"] and len(rejected) == 14
    assert result.rejections["_conductor"] == {("_clock/done/simhost", "control"): 1}


@pytest.mark.slow
def test_log_only_messages_reach_the_log_in_digests_never_on_their_keys(live_run, zenoh_reference, tmp_path) -> None:
    """No role subscribes to the toy world's ``status/world``: it is never put on its key (a subscriber there
    hears nothing, while ``state/world`` flows), yet the log holds every one of them, as the memory bus's does."""
    rid, gate, log, live = _gated_run(live_run, tmp_path)
    heard: dict[str, int] = {}
    lock = threading.Lock()

    def hear(sample: zenoh.Sample) -> None:
        key = str(sample.key_expr).removeprefix(f"coloco/{rid}/")
        with lock:
            heard[key] = heard.get(key, 0) + 1

    foreign = open_session(client_config(client_endpoints(live.run.hub_endpoints)))
    try:
        subscriber = foreign.declare_subscriber(f"coloco/{rid}/**", hear)
        time.sleep(0.3)  # the subscription reaches the hub and the peers before the gate opens
        gate.touch()
        result = live.join()
        subscriber.undeclare()
    finally:
        foreign.close()
    assert result.ok, result.report()
    assert heard.get("state/world", 0) > 10 and "status/world" not in heard, heard
    rows, _, closed = toy.read_file_records(str(log))
    status = [row for row in rows if row[0] == "status/world"]
    assert closed and len(status) == result.ticks // 3 + (result.ticks % 3 > 0)  # ticks 0, 3, 6, …
    assert rows == zenoh_reference[1]


@pytest.mark.slow
def test_killed_role_is_reported_and_every_process_reaped(live_run) -> None:
    specs = [RoleSpec("toy_roles:make_world", {"finish_at": 10**6}), RoleSpec("toy_roles:make_agent", {"index": 1}),
             RoleSpec("toy_roles:make_sleeper", {"sleep_s": 0.001})]
    live = live_run(run_id(), specs, LINKS, None, max_ticks=10**6, timeouts=TIMEOUTS)
    conductor = live.run.conductor
    live.wait_for(lambda: conductor.tick > 20)
    pids = dict(live.run.pids)
    os.kill(pids[1], signal.SIGKILL)
    result = live.join(timeout=30)
    assert result.failure is not None
    assert result.failure.role == "agent/1", result.report()
    assert result.failure.tick > 20
    assert "SIGKILL" in result.failure.reason or "liveliness" in result.failure.reason
    assert set(result.summaries) == {"simhost", "sleeper"}  # the others closed cleanly
    assert_reaped(list(pids.values()))


@pytest.mark.slow
def test_a_role_that_cannot_be_built_is_named(live_run) -> None:
    specs = [RoleSpec("toy_roles:make_world"), RoleSpec("toy_roles:no_such_factory")]
    result = live_run(run_id(), specs, LINKS, None, max_ticks=10, timeouts=TIMEOUTS).join(timeout=60)
    assert result.failure is not None
    assert "toy_roles:no_such_factory" in result.failure.role
    assert "AttributeError" in result.failure.reason and result.ticks == 0


@pytest.mark.slow
def test_a_role_exception_is_reported_with_its_tick(live_run) -> None:
    specs = [RoleSpec("toy_roles:make_world", {"fail_at": 7}), RoleSpec("toy_roles:make_agent", {"index": 1})]
    result = live_run(run_id(), specs, LINKS, None, max_ticks=100, timeouts=TIMEOUTS).join(timeout=60)
    assert result.failure is not None
    assert (result.failure.role, result.failure.tick) == ("simhost", 7)
    assert "toy world fails at tick 7" in result.failure.reason and "Traceback" in result.failure.detail
    assert result.ticks == 7


def _launch(rid: str) -> tuple[subprocess.Popen, list[int]]:
    here = Path(__file__).parent
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(here), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, str(here / "launch_toy.py"), rid], stdout=subprocess.PIPE, text=True,
                            env=env, start_new_session=True)
    line = proc.stdout.readline()  # type: ignore[union-attr]
    return proc, json.loads(line)


def _wait_gone(pids: list[int], timeout: float = 30.0) -> list[int]:
    """PIDs still alive (not gone, not zombies) after up to ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while True:
        alive = []
        for pid in pids:
            try:
                state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
            except (OSError, IndexError):
                continue
            if state != "Z":
                alive.append(pid)
        if not alive or time.monotonic() > deadline:
            return alive


@pytest.mark.slow
def test_ctrl_c_ends_the_run_cleanly() -> None:
    proc, pids = _launch(run_id())
    try:
        # Interrupt a ticking run: wait (≤ 60 s) for the launcher's "ticking" line (a thread reads it:
        # the line may already sit in the pipe reader's buffer, where select() would not see it).
        line: list[str] = []
        reader = threading.Thread(target=lambda: line.append(proc.stdout.readline()), daemon=True)  # type: ignore[union-attr]
        reader.start()
        reader.join(60.0)
        assert line and line[0].strip() == "ticking"
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=120)  # generous: closing roles on a loaded 2-core machine
        outcome = json.loads(out.strip().splitlines()[-1])
        assert proc.returncode == 0
        assert outcome["ok"] is False and "interrupted by the user" in outcome["failure"]
        assert _wait_gone(pids) == []
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.slow
def test_children_die_with_their_launcher() -> None:
    proc, pids = _launch(run_id())
    try:
        time.sleep(2.0)
        proc.kill()  # SIGKILL: no clean-up code runs in the launcher
        proc.wait(timeout=30)
        assert _wait_gone(pids) == []
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for pid in _wait_gone(pids, timeout=0):  # last resort, so a failing test leaves nothing behind
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)


def _log_rows(path: Path) -> list:
    from coloco.bus.log_reader import iter_sent

    return [toy.comparable(m.envelope, m.deliveries) for m in iter_sent(path)]


@pytest.mark.slow
def test_real_link_profile_and_run_log_match_the_memory_bus(tmp_path) -> None:
    """ProfileLinks (a pure, seeded netem-like model) built in every process, RunLog in the recorder."""
    from coloco.bus.links import ProfileLinks
    from coloco.bus.mcap_log import RunLog
    from coloco.bus.profile_loader import load_profile

    profile = load_profile(Path(__file__).parents[1] / "deploy" / "net" / "wifi-like.yaml")
    mem_log = tmp_path / "mem.mcap"
    MemoryBus("ref", toy.make_roles(2, finish_at=120), links=ProfileLinks(profile),
              recorder=RunLog(mem_log, {"transport": "memory"})).run(200)
    zen_log = tmp_path / "zen.mcap"
    specs = [RoleSpec("toy_roles:make_world", {"finish_at": 120}), *toy_specs()[1:]]
    with ProcessRun(run_id(), specs, LinksSpec("coloco.bus.links:ProfileLinks", {"profile": profile}),
                    RecorderSpec("coloco.bus.mcap_log:RunLog", {"path": str(zen_log), "metadata": {"transport": "z"}}),
                    max_ticks=200, timeouts=TIMEOUTS) as run:
        run.start()
        result = run.wait()
    assert result.ok and result.ticks == 121, result.report()
    mem_rows, zen_rows = _log_rows(mem_log), _log_rows(zen_log)
    assert len(mem_rows) > 300 and zen_rows == mem_rows
    assert any(not fate for row in mem_rows for _, fate in row[-1])  # the profile really dropped some


@pytest.mark.slow
def test_the_run_wall_clock_limit_ends_the_run(live_run) -> None:
    specs = [RoleSpec("toy_roles:make_world", {"finish_at": 10**9}),
             RoleSpec("toy_roles:make_sleeper", {"sleep_s": 0.01})]
    limited = Timeouts(startup_s=60.0, tick_s=30.0, shutdown_s=10.0, kill_grace_s=1.0, run_s=0.5)
    result = live_run(run_id(), specs, LINKS, None, max_ticks=10**9, timeouts=limited).join(timeout=60)
    assert result.failure is not None and "wall-clock limit of 0.5 s" in result.failure.reason
    assert 0 < result.ticks < 10**9 and set(result.summaries) == {"simhost", "sleeper"}


@pytest.mark.slow
def test_killed_recorder_is_reported_and_the_roles_still_close(live_run, tmp_path) -> None:
    specs = [RoleSpec("toy_roles:make_world", {"finish_at": 10**6}), RoleSpec("toy_roles:make_agent", {"index": 1}),
             RoleSpec("toy_roles:make_sleeper", {"sleep_s": 0.001})]
    recorder = RecorderSpec("toy_roles:FileRecorder", {"path": str(tmp_path / "log.rec")})
    live = live_run(run_id(), specs, LINKS, recorder, max_ticks=10**6, timeouts=TIMEOUTS)
    conductor = live.run.conductor
    live.wait_for(lambda: conductor.tick > 20)
    pids = dict(live.run.pids)
    os.kill(pids[len(specs)], signal.SIGKILL)  # the recorder is launched last in index order
    result = live.join(timeout=30)
    assert result.failure is not None and result.failure.role == "_recorder", result.report()
    assert set(result.summaries) == {"simhost", "agent/1", "sleeper"}
    assert_reaped(list(pids.values()))


class _FailsAtTick(toy.Agent):
    def __init__(self, fail_at: int):
        super().__init__("agent/1")
        self.fail_at = fail_at

    def on_tick(self, tick: int, inbox):
        if tick == self.fail_at:
            raise RuntimeError(f"fails at tick {tick}")
        return super().on_tick(tick, inbox)


def test_a_failed_role_does_not_count_the_others_last_messages_as_unannounced() -> None:
    """The others' messages of the tick a role fails at arrive after its failure, never announced.

    Over processes they reach the failed role before or after it closes, as the scheduler has it
    (a CI run caught "simhost seq 399 was never announced"); either way they are not rejections.
    """
    rid = run_id()
    session, _listen = open_hub()
    try:
        runner = ZenohRoleRunner(session, rid, _FailsAtTick(fail_at=1), toy.ToyLinks(), TIMEOUTS)
        world = Outbox(rid, "simhost")
        roster = (("simhost", ("answer/*/*",)), ("agent/1", ("state/world",)))
        state = [Publish("state/world", toy.ToyState(tick=t, value=t, pos=np.zeros(3))) for t in range(3)]
        sent0 = world.publish(0, state[:1])
        runner.on_data("state/world", sent0[0].raw)
        runner.start(control.Go(0, (), roster))
        runner.execute(control.Go(0, ()))
        assert not runner.failed
        runner.start(control.Go(1, tuple(announce(sent0))))
        runner.execute(control.Go(1, ()))
        assert runner.failed and runner.ticks == 1
        runner.on_data("state/world", world.publish(1, state[1:2])[0].raw)  # the world's tick 1, after the failure
        bye = runner.bye()
        assert bye.rejections == () and runner.reports == 0
        # A message of an earlier tick that was never announced still is one.
        late = ZenohRoleRunner(session, rid + "b", _FailsAtTick(fail_at=1), toy.ToyLinks(), TIMEOUTS)
        other = Outbox(rid + "b", "simhost")
        late.start(control.Go(0, (), roster))
        late.on_data("state/world", other.publish(0, state[:1])[0].raw)
        late.execute(control.Go(0, ()))
        late.start(control.Go(1, ()))  # go 1 does not announce it
        late.execute(control.Go(1, ()))
        assert late.failed
        assert [(k, r) for k, r, _n in late.bye().rejections] == [("state/world", "unannounced")]
    finally:
        session.close()


def test_a_mesh_role_says_hello_only_once_it_knows_every_other_role() -> None:
    """In a mesh a role's hello waits for the other roles' liveliness tokens (their subscriptions came first on
    the same path): with one of its two peers never joining, it gives up naming that, not the conductor."""
    hub, listen = open_hub()
    own, absent = mesh_endpoints(2)
    session = open_session(peer_config(own, (*client_endpoints(listen), absent)))
    hellos: list[bytes] = []
    watch = hub.declare_subscriber("coloco/mesh-run/" + control.HELLO + "**", lambda s: hellos.append(b""))
    other = open_session(client_config(client_endpoints(listen)))
    token = other.liveliness().declare_token("coloco/mesh-run/" + control.ALIVE + "agent/2")
    try:
        runner = ZenohRoleRunner(session, "mesh-run", toy.make_agent(1), toy.ToyLinks(),
                                 Timeouts(startup_s=1.0, tick_s=1.0, shutdown_s=0.5, kill_grace_s=0.5))  # fmt: skip
        runner.mesh_peers = 2
        with pytest.raises(ParticipantAbortError, match="saw 1 of the 2 other roles join"):
            runner.serve()
        assert runner.peers_declared() == 1 and hellos == []
        runner.close_entities()
    finally:
        token.undeclare()
        watch.undeclare()
        for s in (other, session, hub):
            s.close()
