# SPDX-License-Identifier: Apache-2.0
"""Faults of the real reduced-order roles run as processes (tests/fixtures/short-n2.yaml): a killed or
frozen role, a killed recorder, a killed launcher, a controller producing NaN. Each run must end
within a bounded number of ticks with a summary naming the role and the tick, keep a log that holds
every message up to that tick, and leave no process behind."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import procfs
import pytest
from fault_roles import poisoned
from live_launch import LiveLaunch, capturing
from log_checks import content, rejections, seq_gaps
from mcap.reader import make_reader

from coloco.agents.plan_follower import PlanFollower
from coloco.bus import conductor
from coloco.bus.envelope import DecodeError
from coloco.bus.log_reader import inspect, iter_sent
from coloco.bus.messages import decode_message
from coloco.deploy.run.launch import LaunchOptions, launch
from coloco.deploy.run.processes import FactorySpec, RoleSpec

ROOT = Path(__file__).resolve().parents[1]
SHORT = Path(__file__).resolve().parent / "fixtures" / "short-n2.yaml"
KILL_AT = 200  # tick at which faults are injected (the run has 1280)
TICKS_PER_SAMPLE = 80  # short-n2: T_s = 80 ms


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> list:
    """The fault-free run's log content (in-memory bus: the same messages as processes, tests/test_cosim.py)."""
    out = tmp_path_factory.mktemp("ref")
    summary, _ = launch(SHORT, LaunchOptions(transport="memory", out=out, plots=False))
    assert summary["ok"] and summary["log_complete"]
    return content(out / "log.mcap")


@pytest.fixture
def live() -> Iterator:
    """Start LiveLaunches; at the end resume anything stopped, stop what still runs, check every PID is gone."""
    started: list[LiveLaunch] = []

    def make(out: Path, **kwargs) -> LiveLaunch:
        launch_ = LiveLaunch(SHORT, LaunchOptions(out=out, plots=False), **kwargs).start()
        started.append(launch_)
        return launch_

    with capturing():
        yield make
        for launch_ in started:
            pids = list(launch_.pids.values())
            for pid in pids:
                if procfs.state(pid) == "T":
                    with contextlib.suppress(ProcessLookupError):
                        os.kill(pid, signal.SIGCONT)
            if launch_.thread.is_alive():
                launch_.abandon()
            assert procfs.wait_gone(pids, 30.0) == [] and procfs.still_our_children(pids) == []


def signal_at(launch_: LiveLaunch, name: str, sig: signal.Signals, tick: int = KILL_AT) -> tuple[int, int]:
    """Send ``sig`` to the process of ``name`` once the run reaches ``tick``; the conductor's tick just
    before and just after."""
    launch_.wait_tick(tick)
    pid = launch_.pid_of(name)
    before = launch_.tick
    os.kill(pid, sig)
    return before, launch_.tick


#: Ticks a role may be ahead of the conductor's tick when it is hit (conservative lookahead, docs/COSIM.md
#: "Promises"). An agent promises the world its next command at the next COP sample boundary, so the world, and
#: with the world's states every agent, may run up to that boundary; the supervisor hears only the agents' COM
#: reports (every ``com_period_ms``, 10 ticks), so it may run one report and its link's delay beyond that.
SUPERVISOR_BEYOND_AGENTS = 20


def latest_failure_tick(role: str, after: int) -> int:
    """The last tick a failure of ``role`` hit when the conductor was at ``after`` may be reported at: the
    role may have run to the next sample boundary (the supervisor a few ticks more), and the hit may land
    after its done of that tick."""
    boundary = ((after + 1) // TICKS_PER_SAMPLE + 1) * TICKS_PER_SAMPLE
    return boundary + 1 + (SUPERVISOR_BEYOND_AGENTS if role == "supervisor" else 0)


def assert_named(summary: dict, role: str, before: int, after: int) -> int:
    """The run failed, naming ``role`` at a tick between the one it was hit at and
    :func:`latest_failure_tick`."""
    assert summary["ok"] is False
    failure = summary["failure"]
    assert failure["role"] == role, failure
    assert before <= failure["tick"] <= latest_failure_tick(role, after), (failure, before, after)
    assert summary["ticks"] == failure["tick"]  # ticks 0 … T − 1 completed
    return failure["tick"]


def assert_log_holds_every_message_before(log: Path, reference: list, tick: int) -> None:
    """Closed, readable, and exactly the fault-free run's messages (and fates) of ticks 0 … tick − 1."""
    summary = inspect(log)
    assert summary["complete"] and summary["bad_chunks"] == 0
    assert seq_gaps(log) == []
    assert content(log) == [row for row in reference if row[3] < tick]
    # The survivors' messages of the failing tick are discarded, not reported as rejected.
    assert rejections(log) == [] and summary["rejected"] == {}


@pytest.mark.slow
@pytest.mark.parametrize(("role", "relayed"), [("agent/1", False), ("supervisor", False), ("agent/1", True)])
def test_a_killed_role_ends_the_run_at_its_tick_and_the_log_holds_everything_before(live, reference, tmp_path,
                                                                                     monkeypatch, role,
                                                                                     relayed) -> None:  # fmt: skip
    if relayed:  # grants through the conductor's relay (the conductor runs in this process)
        monkeypatch.setattr(conductor, "DIRECT_MAX_ROLES", 0)
    launch_ = live(tmp_path / "run")
    before, after = signal_at(launch_, role, signal.SIGKILL)
    summary, out = launch_.join()
    tick = assert_named(summary, role, before, after)
    reason = summary["failure"]["reason"]
    assert "SIGKILL" in reason or "liveliness" in reason
    assert summary["log_complete"] is True
    assert_log_holds_every_message_before(out / "log.mcap", reference, tick)
    assert procfs.wait_gone(launch_.pids.values(), 30.0) == []


@pytest.mark.slow
def test_a_frozen_role_is_found_by_its_session_lease_and_ends_the_run(live, reference, tmp_path) -> None:
    launch_ = live(tmp_path / "run")
    before, after = signal_at(launch_, "agent/2", signal.SIGSTOP)
    summary, out = launch_.join()  # the Zenoh lease (3 s) expires; the frozen child is SIGKILLed
    tick = assert_named(summary, "agent/2", before, after)
    assert "liveliness token vanished" in summary["failure"]["reason"]
    assert_log_holds_every_message_before(out / "log.mcap", reference, tick)
    assert procfs.wait_gone(launch_.pids.values(), 30.0) == []


def coloco(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "coloco", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.slow
def test_a_killed_recorder_leaves_a_log_read_to_its_last_chunk_and_repaired(live, reference, tmp_path) -> None:
    launch_ = live(tmp_path / "run")
    before, after = signal_at(launch_, "_recorder", signal.SIGKILL, tick=600)
    summary, out = launch_.join()
    # The roles may run up to recorder_lag = 4 ticks ahead of the recorder's last acknowledgement.
    assert summary["failure"]["role"] == "_recorder" and before <= summary["failure"]["tick"] <= after + 4
    assert summary["log_complete"] is False
    log = out / "log.mcap"

    shown = coloco("inspect", str(log))
    assert shown.returncode == 0 and "log was not closed" in shown.stdout, shown.stdout + shown.stderr
    truncated = inspect(log)  # what `coloco inspect --json` prints
    assert truncated["complete"] is False and truncated["bad_chunks"] == 0
    # Whatever was flushed is exactly the start of the fault-free run (chunks flush at least every 0.5 s).
    kept = content(log)
    assert 0 < len(kept) == truncated["messages"] and kept == reference[: len(kept)]
    with pytest.raises(Exception), log.open("rb") as f:  # noqa: B017 - mcap's own reader needs the index
        list(make_reader(f).iter_messages())

    fixed = tmp_path / "fixed.mcap"
    repaired = coloco("repair", str(log), "--out", str(fixed))
    assert repaired.returncode == 0, repaired.stderr
    closed = inspect(fixed)
    assert closed["complete"] is True and closed["messages"] == truncated["messages"]
    with fixed.open("rb") as f:
        reader = make_reader(f)
        assert reader.get_summary() is not None and reader.get_summary().chunk_indexes
        topics = [channel.topic for _schema, channel, _message in reader.iter_messages()]
    assert sum(1 for t in topics if not t.startswith("_coloco/")) == len(kept)
    assert content(fixed) == kept


@pytest.mark.slow
def test_the_children_of_a_killed_launcher_do_not_outlive_it(tmp_path) -> None:
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "coloco", "launch", str(SHORT), "--out", str(out), "--no-plots",
                             "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)  # fmt: skip
    children: list[int] = []
    try:
        deadline = time.monotonic() + 90.0
        while time.monotonic() < deadline:  # 4 roles + the recorder spawned, and the run ticking
            children = procfs.children(proc.pid)
            spawned = [p for p in children if procfs.spawned_child(p)]
            log = out / "log.mcap"
            if len(spawned) == 5 and log.exists() and log.stat().st_size > 20_000:
                break
            assert proc.poll() is None, "the launcher ended early"
            time.sleep(0.05)
        else:
            pytest.fail("the launched run did not start ticking")
        proc.kill()  # SIGKILL: none of the launcher's clean-up runs
        proc.wait(timeout=30)
        assert procfs.wait_gone(children, 30.0) == []
        # Each child got SIGTERM from the kernel (PR_SET_PDEATHSIG): the recorder closed its log.
        summary = inspect(out / "log.mcap")
        assert summary["messages"] > 0 and summary["bad_chunks"] == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for pid in procfs.wait_gone(children, 0.0):  # last resort, so a failing test leaves nothing behind
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)


NAN_SAMPLE = 5  # the poisoned controller's COPs are NaN from this MPC sample on
NAN_TICK = NAN_SAMPLE * TICKS_PER_SAMPLE - 1  # an agent computes sample s's COP one tick before it acts


def assert_nan_stopped_at_the_sender(summary: dict, out: Path) -> None:
    """agent/1 failed at NAN_TICK naming the key and field; no non-finite value is in the log."""
    failure = summary["failure"]
    assert (failure["role"], failure["tick"]) == ("agent/1", NAN_TICK), failure
    assert "on 'cmd/agent/1'" in failure["reason"] and "field 'cop' is not finite" in failure["reason"]
    assert summary["ticks"] == NAN_TICK and summary["log_complete"] is True
    log = out / "log.mcap"
    assert seq_gaps(log) == [] and rejections(log) == []
    cops, truths = [], []
    for env, _raw, _fates in iter_sent(log):
        try:
            msg = decode_message(env)  # rejects any non-finite field (reason "nonfinite")
        except DecodeError as exc:
            pytest.fail(f"{env.key} seq {env.seq}: {exc}")
        if env.key == "cmd/agent/1":
            cops.append(msg.cop)
        elif env.key == "truth/world":
            truths.append(env.tick)
    assert cops and np.isfinite(cops).all()
    assert truths[-1] == NAN_TICK - 1  # the world ran every tick before, on finite commands only


def test_nan_from_a_controller_stops_at_the_sender_in_process(monkeypatch, tmp_path) -> None:
    original = PlanFollower.covering

    def covering(self: PlanFollower, sample: int):
        bound = original.__get__(self)
        return poisoned(bound, NAN_SAMPLE)(sample) if self.index == 1 else bound(sample)

    monkeypatch.setattr(PlanFollower, "covering", covering)
    summary, out = launch(SHORT, LaunchOptions(transport="memory", out=tmp_path / "run", plots=False))
    assert_nan_stopped_at_the_sender(summary, out)


def poison_agent_1(specs: list[FactorySpec]) -> list[FactorySpec]:
    out = []
    for spec in specs:
        if spec.kwargs.get("name") == "agent/1":
            spec = RoleSpec("fault_roles:make_poisoned_role", {**spec.kwargs, "from_sample": NAN_SAMPLE})
        out.append(spec)
    return out


@pytest.mark.slow
def test_nan_from_a_controller_stops_at_the_sender_over_processes(live, tmp_path) -> None:
    launch_ = live(tmp_path / "run", transform=poison_agent_1)
    summary, out = launch_.join()
    assert_nan_stopped_at_the_sender(summary, out)
    assert set(summary["roles"]) == {"simhost", "supervisor", "agent/1", "agent/2"}  # all closed, agent/1 too
