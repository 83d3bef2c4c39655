# SPDX-License-Identifier: Apache-2.0
"""10 000 random and mutated payloads on a live run's keys — over the in-memory bus and from a foreign
Zenoh session against a process run: nothing crashes, every payload is counted by each of its
receivers under the reason the protocol predicts, and the run's messages are exactly those of the
same run without the fuzzer."""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import procfs
import pytest
import zenoh
from fuzz_payloads import Fuzz, Fuzzer, KeyTraffic, traffic_of
from live_launch import LiveLaunch, capturing
from log_checks import content, rejections

from coloco.bus.keyexpr import KeyMatcher
from coloco.bus.links import ProfileLinks, load_profile
from coloco.bus.mcap_log import RunLog
from coloco.bus.memory import MemoryBus
from coloco.bus.result import RunResult
from coloco.bus.scheduler import MAX_REPORTED
from coloco.bus.zenoh_bus import Timeouts
from coloco.bus.zenoh_config import client_config, client_endpoints, open_session
from coloco.deploy.config.scenario import load_scenario
from coloco.deploy.run.cosim import build_roles, total_ticks
from coloco.deploy.run.launch import LaunchOptions
from coloco.deploy.run.processes import FactorySpec, RoleSpec

ROOT = Path(__file__).resolve().parents[1]
SHORT = Path(__file__).resolve().parent / "fixtures" / "short-n2.yaml"
LOSSY = ROOT / "deploy/net/lossy.yaml"
SEED = 5
RUN_ID = "fuzz-run"
N_PAYLOADS = 10_000
N_BAD_GOS = 20
BATCH, PAUSE_S = 500, 0.02  # the foreign session pauses between batches, so the run keeps ticking meanwhile
KEYS = ["state/agent/1", "state/agent/2", "cmd/agent/1", "cmd/agent/2", "com/agent/1", "com/agent/2", "plan/supervisor"]
SEQ_REASONS = {"stale", "mismatch", "unannounced", "type", "version", "schema", "nonfinite"}


@dataclass
class Reference:
    log: Path
    result: RunResult
    states: np.ndarray  # the world's trajectory
    traffic: dict[str, KeyTraffic]
    subscriptions: dict[str, list[str]]

    @property
    def roster(self) -> frozenset[str]:
        return frozenset(self.subscriptions)

    def sent_ticks(self, sender: str, key: str) -> list[int]:
        t = self.traffic.get(key)
        return t.sent_ticks if t is not None and t.sender == sender else []

    def receivers(self, key: str) -> list[str]:
        return sorted(n for n, subs in self.subscriptions.items() if KeyMatcher(subs)(key))


def memory_run(log: Path, payloads: list[Fuzz] = ()) -> tuple[RunResult, np.ndarray, dict[str, list[str]]]:
    scenario = load_scenario(SHORT)
    roles = build_roles(scenario)
    bus = MemoryBus(RUN_ID, roles, links=ProfileLinks(load_profile(LOSSY).with_seed(SEED)),
                    recorder=RunLog(log, {"test": "fuzz"}))  # fmt: skip
    for f in payloads:
        bus.inject(f.key, f.raw, f.tick)
    result = bus.run(total_ticks(scenario) + 10)
    return result, np.array(roles[0].record.states), {r.name: list(r.subscriptions()) for r in roles}


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Reference:
    log = tmp_path_factory.mktemp("fuzz-ref") / "log.mcap"
    result, states, subscriptions = memory_run(log)
    assert result.ok and result.rejection_total() == 0
    traffic = traffic_of(log, KEYS)
    assert sorted(traffic) == sorted(KEYS)
    return Reference(log, result, states, traffic, subscriptions)


def by_key(counts: dict[tuple[str, str], int]) -> Counter[str]:
    out: Counter[str] = Counter()
    for (key, _reason), n in counts.items():
        out[key] += n
    return out


@pytest.mark.slow
def test_memory_bus_fuzz_is_counted_exactly_and_changes_nothing(reference, tmp_path) -> None:
    payloads = Fuzzer(RUN_ID, reference.traffic, reference.roster, reference.result.ticks, seed=1).many(N_PAYLOADS)
    assert set(Counter(f.kind for f in payloads)) == set(Fuzzer.KINDS)
    log = tmp_path / "log.mcap"
    result, states, _ = memory_run(log, payloads)
    assert result.ok and (result.ticks, result.finished_by) == (reference.result.ticks, reference.result.finished_by)

    expected: dict[str, Counter] = {name: Counter() for name in reference.roster}
    for f in payloads:
        for name in reference.receivers(f.key):
            expected[name][(f.key, f.expected(name, reference.roster, reference.sent_ticks))] += 1
    for name in reference.roster:
        assert result.rejections[name] == dict(expected[name]), name
    counted = result.rejection_total()
    assert counted == sum(len(reference.receivers(f.key)) for f in payloads) >= N_PAYLOADS
    reasons = {reason for counts in result.rejections.values() for _key, reason in counts}
    assert reasons == {"msgpack", "not-a-map", "field", "protocol", "run", "key", "sender", *SEQ_REASONS}

    # The run is the same run: every message, every fate, every world state; only rejections were added.
    assert content(log) == content(reference.log)
    np.testing.assert_array_equal(states, reference.states)
    assert result.links == reference.result.links
    logged = Counter(r["receiver"] for r in rejections(log))
    assert logged == {name: min(sum(c.values()), MAX_REPORTED) for name, c in expected.items() if c}


def with_gate(path: Path, at_tick: int) -> callable:
    """Add a role that holds tick ``at_tick`` until ``path`` exists: the run cannot end before every
    fuzz payload is in. It subscribes to nothing and sends nothing, so no other message changes."""

    def transform(specs: list[FactorySpec]) -> list[FactorySpec]:
        return [*specs, RoleSpec("toy_roles:make_gate", {"path": str(path), "at_tick": at_tick, "max_wait_s": 45.0})]

    return transform


@pytest.mark.slow
def test_a_foreign_zenoh_session_fuzzing_a_process_run_is_counted_and_changes_nothing(reference, tmp_path) -> None:
    gate = tmp_path / "fuzzing-done"
    options = LaunchOptions(out=tmp_path / "run", net=LOSSY, seed=SEED, plots=False)
    timeouts = Timeouts(startup_s=90.0, tick_s=60.0, shutdown_s=10.0, kill_grace_s=1.0)
    with capturing():
        live = LiveLaunch(SHORT, options, timeouts, transform=with_gate(gate, reference.result.ticks - 20)).start()
        try:
            live.wait_tick(10)  # every participant has the roster
            run = live.run
            fuzzer = Fuzzer(run.run_id, reference.traffic, reference.roster, reference.result.ticks, seed=2,
                            huge_elements=20_000)  # fmt: skip
            payloads = fuzzer.many(N_PAYLOADS)
            first_tick = live.tick
            foreign = open_session(client_config(client_endpoints(run.hub_endpoints)))
            try:
                block = zenoh.CongestionControl.BLOCK
                for i, f in enumerate(payloads):
                    foreign.put(f"coloco/{run.run_id}/{f.key}", f.raw, congestion_control=block)
                    if i % BATCH == BATCH - 1:
                        time.sleep(PAUSE_S)
                for _ in range(N_BAD_GOS):
                    foreign.put(f"coloco/{run.run_id}/_clock/go", b"\x00", congestion_control=block)
                last_tick = live.tick
                time.sleep(1.0)  # let the last samples reach every participant
            finally:
                foreign.close()
            # The run goes on after the payloads (the gate holds it short of its end until then). The
            # conductor sees progress in steps (roles skip grants while their promises hold, up to 50 ticks),
            # so a short burst may fall within one step: the check is that it moves on, not when.
            assert live.wait_tick(last_tick + 1, timeout=60.0) > first_tick
            gate.touch()
            summary, out = live.join()
        finally:
            if live.thread.is_alive():
                live.abandon()
        assert procfs.wait_gone(live.pids.values(), 30.0) == []

    result = live.result
    assert result is not None and result.ok, result and result.report()
    assert summary["ok"] and summary["log_complete"]
    assert content(out / "log.mcap") == content(reference.log)  # the fuzzer changed no message or fate

    roster = reference.roster | {"gate"}
    # The recorder subscribes to no data key (the messages reach it in their senders' digests): it hears none.
    participants = {**{name: reference.receivers for name in reference.roster}, "_recorder": lambda key: []}
    for name, receivers_of in participants.items():
        counts = dict(result.rejections[name])
        control = counts.pop(("_clock", "control") if name == "_recorder" else ("_clock/go", "control"))
        assert control == N_BAD_GOS
        mine = [f for f in payloads if name in receivers_of(f.key)]
        assert by_key(counts) == Counter(f.key for f in mine), name  # each payload counted exactly once
        sure: Counter[str] = Counter()
        could: Counter[str] = Counter()
        for f in mine:
            options_ = f.possible(name, roster, reference.sent_ticks, checks_bodies=name != "_recorder")
            for reason in options_:
                could[reason] += 1
            if len(options_) == 1:
                sure[next(iter(options_))] += 1
        got: Counter[str] = Counter()
        for (_key, reason), n in counts.items():
            got[reason] += n
        for reason in set(got) | set(sure):
            assert sure[reason] <= got[reason] <= could[reason], (name, reason, sure[reason], got[reason])
    assert result.rejections["gate"] == {("_clock/go", "control"): N_BAD_GOS}
    logged = Counter(r["receiver"] for r in rejections(out / "log.mcap"))
    for name in reference.roster:
        total = sum(n for (key, _r), n in result.rejections[name].items() if not key.startswith("_"))
        assert logged[name] == min(total, MAX_REPORTED)
