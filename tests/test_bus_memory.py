# SPDX-License-Identifier: Apache-2.0
"""The in-memory bus: delivery ticks, inbox order, determinism, rejection of bad payloads."""

from __future__ import annotations

import math
from collections.abc import Sequence

import msgpack
import numpy as np
import pytest
import toy_roles as toy

from coloco.bus.envelope import Envelope
from coloco.bus.memory import MemoryBus
from coloco.bus.role import Delivery, IdealLinks, Publish, Role

RUN = "mem-test"


def run_toy(links=None, max_ticks: int = 100, inject=(), n_agents: int = 2):
    recorder = toy.ListRecorder()
    bus = MemoryBus(RUN, toy.make_roles(n_agents, finish_at=40), links=links or toy.ToyLinks(), recorder=recorder)
    for key, raw, tick in inject:
        bus.inject(key, raw, tick)
    return bus.run(max_ticks), recorder


def expected_fate(receiver: str, seq: int, sent: int) -> list[int]:
    """ToyLinks' rule, written out independently: drop every 7th, delay base + seq % 3, dup every 5th."""
    if seq % 7 == 6:
        return []
    t = sent + (1 if receiver == "simhost" else 2) + seq % 3
    return [t, t + 2] if seq % 5 == 0 else [t]


def test_delivery_is_send_tick_plus_link_delay() -> None:
    result, recorder = run_toy()
    assert result.ok and result.finished_by == ("simhost",) and result.ticks == 41
    observed = {name: {tuple(row) for row in s["trace"]} for name, s in result.summaries.items()}
    expected: dict[str, set[tuple]] = {name: set() for name in observed}
    for env, _raw, fates in recorder.sent:
        subscribers = {
            "state/world": {"agent/1", "agent/2"},
            "answer/agent/1": {"simhost", "supervisor"},
            "answer/agent/2": {"simhost", "supervisor"},
            "plan/agent/1": {"agent/1", "agent/2"},
            "plan/agent/2": {"agent/1", "agent/2"},
            "status/world": set(),  # log only: no fates
        }[env.key]
        assert set(fates) == subscribers - {env.sender}
        for receiver, ticks in fates.items():
            assert ticks == expected_fate(receiver, env.seq, env.tick)
            for copy, tick in enumerate(ticks):
                if tick < result.ticks:
                    expected[receiver].add((tick, env.tick, env.sender, env.key, env.seq, copy))
    assert observed == expected
    assert sum(len(v) for v in observed.values()) > 150


def test_inbox_is_ordered_by_sent_tick_sender_key_seq_copy() -> None:
    result, _ = run_toy()
    mixed_senders = mixed_ticks = 0
    for summary in result.summaries.values():
        by_tick: dict[int, list[list]] = {}
        for row in summary["trace"]:
            by_tick.setdefault(row[0], []).append(row)
        for rows in by_tick.values():
            assert rows == sorted(rows, key=lambda r: (r[1], r[2], r[3], r[4], r[5]))
            mixed_senders += len({r[2] for r in rows}) > 1
            mixed_ticks += len({r[1] for r in rows}) > 1
    assert mixed_senders > 10 and mixed_ticks > 10  # the ordering rule was really exercised


def test_link_counts_match_the_fates() -> None:
    result, recorder = run_toy()
    for (sender, receiver), counts in result.links.items():
        fates = [f[receiver] for env, _, f in recorder.sent if env.sender == sender and receiver in f]
        assert counts.sent == len(fates)
        assert counts.dropped == sum(1 for f in fates if not f)
        assert counts.copies == sum(len(f) for f in fates)
        assert counts.delivered == sum(1 for f in fates for t in f if t < result.ticks)
        assert counts.rejected == 0


def test_two_runs_are_identical_and_depend_on_the_links() -> None:
    first, rec1 = run_toy()
    second, rec2 = run_toy()
    assert rec1.comparable() == rec2.comparable()
    assert first.summaries == second.summaries
    ideal, _ = run_toy(links=IdealLinks())
    assert ideal.summaries["simhost"]["value"] != first.summaries["simhost"]["value"]


def _forged(body_patch: dict | None = None, **fields) -> bytes:
    """A simhost state envelope with seq 3 at tick 3 (the slot of a real message), altered."""
    body = {"tick": 3, "value": 42, "pos": [0.0, 0.0, 0.0]}
    body.update(body_patch or {})
    env = {"run_id": RUN, "key": "state/world", "sender": "simhost", "seq": 3, "tick": 3, "wall_ns": 0,
           "type": "toy/State", "version": 1, "body": body}
    env.update(fields)
    return Envelope(**env).encode()


BAD_PAYLOADS = [
    (b"\xc1 not msgpack", "msgpack"),
    (msgpack.packb([1, 2, 3]), "not-a-map"),
    (msgpack.packb({"p": 1, "run": RUN}), "field"),
    (msgpack.packb({**msgpack.unpackb(_forged()), "p": 99}), "protocol"),
    (_forged(run_id="another-run"), "run"),
    (_forged(key="state/other"), "key"),
    (_forged(sender="intruder"), "sender"),
    (_forged(version=7), "version"),
    (_forged(type="toy/Nope"), "type"),
    (_forged({"pos": [1.0, 2.0]}), "schema"),
    (_forged({"value": math.nan}), "schema"),
    (_forged({"pos": [1.0, math.inf, 0.0]}), "nonfinite"),
    (_forged(), "mismatch"),  # well-formed, but not the message simhost announced for seq 3
]


def test_malformed_and_forged_payloads_are_counted_and_change_nothing() -> None:
    clean, clean_rec = run_toy()
    inject = [("state/world", raw, 3) for raw, _ in BAD_PAYLOADS]
    dirty, dirty_rec = run_toy(inject=inject)
    assert dirty.ok
    assert dirty_rec.comparable() == clean_rec.comparable()
    assert dirty.summaries == clean.summaries
    expected: dict[tuple[str, str], int] = {}
    for _, reason in BAD_PAYLOADS:
        expected[("state/world", reason)] = expected.get(("state/world", reason), 0) + 1
    for agent in ("agent/1", "agent/2"):
        assert dirty.rejections[agent] == expected
    assert dirty.rejections["simhost"] == {} and dirty.rejections["supervisor"] == {}
    receivers = sorted({r[0] for r in dirty_rec.rejected})
    assert receivers == ["agent/1", "agent/2"]
    assert len(dirty_rec.rejected) == 2 * len(BAD_PAYLOADS)
    assert all(r[2] == f"coloco/{RUN}/state/world" for r in dirty_rec.rejected)


class NanWorld(Role):
    """Publishes a state whose position is NaN at tick 2 (a bug in the role)."""

    name = "simhost"

    def subscriptions(self) -> Sequence[str]:
        return []

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        pos = np.array([math.nan if tick == 2 else 0.0, 0.0, 0.0])
        return [Publish("state/world", toy.ToyState(tick=tick, value=tick, pos=pos))]


def test_a_non_finite_message_is_refused_by_its_sender_which_is_named() -> None:
    agent = toy.Agent("agent/1")
    result = MemoryBus(RUN, [NanWorld(), agent]).run(6)
    assert result.failure is not None and (result.failure.role, result.failure.tick) == ("simhost", 2)
    assert "on 'state/world'" in result.failure.reason and "field 'pos' is not finite" in result.failure.reason
    assert result.ticks == 2 and [row[1] for row in agent.trace] == [0]  # tick 0's state, delivered at 1
    assert result.rejections["agent/1"] == {}  # nothing non-finite ever reached it


class FiniteWorld(NanWorld):
    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        return [Publish("state/world", toy.ToyState(tick=tick, value=tick, pos=np.zeros(3)))]


def test_a_forged_non_finite_copy_is_rejected_by_its_receivers() -> None:
    agent = toy.Agent("agent/1")
    bus = MemoryBus(RUN, [FiniteWorld(), agent])
    forged = Envelope(RUN, "state/world", "simhost", 2, 2, 0, "toy/State", 1,
                      {"tick": 2, "value": 2, "pos": [math.nan, 0.0, 0.0]}).encode()  # fmt: skip
    bus.inject("state/world", forged, tick=2)
    result = bus.run(6)
    assert result.ok and result.ticks == 6
    assert result.rejections["agent/1"] == {("state/world", "nonfinite"): 1}
    assert [row[1] for row in agent.trace] == [0, 1, 2, 3, 4]  # the real seq 2 still arrived


class ClosingWorld(toy.World):
    closed = 0

    def close(self) -> None:
        ClosingWorld.closed += 1


def test_a_failing_role_ends_the_run_with_a_report_and_everything_closed() -> None:
    recorder = toy.ListRecorder()
    world = ClosingWorld(fail_at=5)
    result = MemoryBus(RUN, [world, toy.Agent("agent/1")], recorder=recorder).run(100)
    assert result.failure is not None
    assert (result.failure.role, result.failure.tick) == ("simhost", 5)
    assert "toy world fails at tick 5" in result.failure.reason
    assert ClosingWorld.closed == 1 and recorder.closed == 1
    assert result.ticks == 5


class ZeroDelay:
    def deliveries(self, sender: str, receiver: str, key: str, seq: int, sent_tick: int) -> list[int]:
        return [sent_tick]


def test_a_link_model_breaking_its_contract_is_a_reported_failure() -> None:
    result = MemoryBus(RUN, toy.make_roles(1), links=ZeroDelay()).run(10)
    assert result.failure is not None and "LinkModelError" in result.failure.reason


def test_tick_limit_and_role_name_checks() -> None:
    result, _ = run_toy(max_ticks=10)
    assert result.ok and result.ticks == 10 and result.finished_by == ()
    with pytest.raises(ValueError, match="used twice"):
        MemoryBus(RUN, [toy.Agent("agent/1"), toy.Agent("agent/1")])
    with pytest.raises(ValueError, match="reserved"):
        MemoryBus(RUN, [toy.Agent("_clock")])


def test_inbox_order_does_not_depend_on_arrival_order() -> None:
    """Offers in any order, before or after their announcement: the same inboxes."""
    import random

    from coloco.bus.scheduler import Outbox, RoleInbox, announce

    class SameTick:
        def deliveries(self, sender: str, receiver: str, key: str, seq: int, sent_tick: int) -> list[int]:
            return [10, 10 + seq % 2]  # everything lands at tick 10, odd seqs twice

    sent = []
    outboxes = {sender: Outbox(RUN, sender, wall_clock=lambda: 0) for sender in ("b", "a")}
    for tick in (3, 4):
        for sender, out in outboxes.items():
            pubs = [Publish(k, toy.ToyPlan(offset=i, label=sender)) for i, k in enumerate(["x/2", "x/1", "x/1"])]
            sent.append((tick, out.publish(tick, pubs)))
    inboxes = []
    rng = random.Random(7)
    for trial in range(6):
        inbox = RoleInbox(RUN, "me", ["x/*"], SameTick())
        inbox.inbound.roster = frozenset({"a", "b", "me"})
        batches = [announce([s for t, group in sent if t == tick for s in group]) for tick in (3, 4)]
        payloads = [(s.envelope.key, s.raw) for _, group in sent for s in group]
        rng.shuffle(payloads)
        half = len(payloads) // 2 if trial % 2 else 0
        for key, raw in payloads[:half]:
            inbox.inbound.offer(key, raw)
        for batch in batches:
            inbox.inbound.announce(batch)
        for key, raw in payloads[half:]:
            inbox.inbound.offer(key, raw)
        assert inbox.inbound.ready
        inboxes.append([(d.envelope.tick, d.envelope.sender, d.envelope.key, d.envelope.seq, d.copy)
                        for d in inbox.take(10)])
    assert all(i == inboxes[0] for i in inboxes)
    assert inboxes[0] == sorted(inboxes[0]) and len(inboxes[0]) == 18  # 12 messages, 6 with 2 copies at tick 10
