# SPDX-License-Identifier: Apache-2.0
"""The Zenoh runner's conservative lookahead, driven by hand: which tick a role may run given the
other roles' grants, promises, the links' least delays, the roles that may end the run and the
recorder's window; grants skipped while promises hold; a broken promise is the role's failure."""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterator, Sequence

import msgpack
import numpy as np
import pytest
import toy_roles as toy

from coloco.bus import control, zenoh_bus
from coloco.bus.envelope import DecodeError
from coloco.bus.keyexpr import matches
from coloco.bus.role import NEVER, Delivery, Publish, Role
from coloco.bus.scheduler import Announcement
from coloco.bus.zenoh_bus import Timeouts, ZenohRoleRunner
from coloco.bus.zenoh_config import open_hub

TIMEOUTS = Timeouts(startup_s=5.0, tick_s=5.0, shutdown_s=2.0, kill_grace_s=1.0)
ROSTER = (("agent/1", ("state/world", "plan/agent/1")), ("simhost", ("answer/*/*",)),
          ("supervisor", ("answer/**",)))
_ids = itertools.count()


@pytest.fixture(scope="module")
def session() -> Iterator:
    hub, _listen = open_hub()
    yield hub
    hub.close()


def grant(tick: int, finished: bool = False, promises: Sequence[tuple[str, int]] = ()) -> bytes:
    return control.encode(control.Done(tick, (), finished, tuple(promises)))


def agent_runner(session, links=None, window: int = 0, finishers=("simhost",), limit: int = 0) -> ZenohRoleRunner:
    runner = ZenohRoleRunner(session, f"la{os.getpid()}-{next(_ids)}", toy.Agent("agent/1"),
                             links or toy.ToyLinks(), TIMEOUTS)
    runner.start(control.Go(0, (), ROSTER, finishers=tuple(finishers), limit=limit, window=window))
    return runner


def test_a_role_waits_for_every_sender_unless_a_promise_or_a_delay_lets_it_run_ahead(session) -> None:
    # ToyLinks: least delay 2 into agent/1 (1 into simhost); nobody may end the run here.
    runner = agent_runner(session, finishers=())
    assert runner.horizon() == 1  # nothing granted yet: ticks 0 and 1 (delay 2) are safe
    runner.on_grant("simhost", grant(5))
    assert runner.horizon() == 1  # the supervisor has granted nothing
    runner.on_grant("supervisor", grant(3, promises=[("agent/1", 20)]))  # no plan before tick 20
    assert runner.horizon() == 5 + 2  # now the world bounds it: its grant of 5, delay 2
    runner.on_grant("simhost", grant(30))
    assert runner.horizon() == 20 + 2 - 1  # the supervisor's promise, delay 2
    runner.on_grant("supervisor", grant(21))  # no promise beyond its next tick
    assert runner.horizon() == 21 + 2


def test_a_role_that_may_end_the_run_holds_everyone_to_its_next_tick_and_the_end_is_exact(session) -> None:
    runner = agent_runner(session, limit=100)
    runner.on_grant("supervisor", grant(50, promises=[("agent/1", 90)]))
    runner.on_grant("simhost", grant(9))
    assert runner.horizon() == 10  # the world's next tick, not 9 + 2
    runner.on_grant("simhost", grant(12, finished=True))
    assert runner.end_tick == 12 and runner.horizon() == 12  # ticks 0 … 12, the world's last one
    runner.on_grant("simhost", grant(12))  # out of sequence: counted, ignored
    assert runner.grant_rejections == 1 and runner.end_tick == 12


def test_the_tick_limit_and_the_recorders_window_bound_the_horizon(session) -> None:
    runner = agent_runner(session, window=8, finishers=(), limit=40)
    runner.on_grant("simhost", grant(100))
    runner.on_grant("supervisor", grant(100))
    assert runner.horizon() == -1 + 8  # no acknowledgement yet
    runner.recorder_ack = 30
    assert runner.horizon() == 38
    runner.recorder_ack = 35
    assert runner.horizon() == 39  # the limit: no tick 40


class _Promiser(Role):
    """Publishes ``news`` at the ticks in ``at``; promises exactly that (or, ``lie``, never)."""

    def __init__(self, at: Sequence[int], lie: bool = False):
        self.name = "simhost"
        self.at = sorted(at)
        self.lie = lie

    def subscriptions(self) -> Sequence[str]:
        return ["answer/*/*"]

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        if tick in self.at:
            return [Publish("state/world", toy.ToyState(tick=tick, value=1, pos=np.zeros(3)))]
        return []

    def next_send_tick(self, key: str, tick: int) -> int:
        if self.lie:
            return NEVER
        return next((t for t in self.at if t > tick), NEVER) if key == "state/world" else NEVER


Sent = dict[str, list[control.Done]]  # per receiver (``*``: every role), the grants sent to it


def _world_runner(session, role: Role) -> tuple[ZenohRoleRunner, Sent]:
    runner, grants, _ = _world_runner_with_digests(session, role)
    return runner, grants


def _world_runner_with_digests(session, role: Role) -> tuple[ZenohRoleRunner, Sent, list[control.Done]]:
    """The runner, the grants it sends the other roles, and the digests it sends the conductor and the recorder."""
    return _captured(ZenohRoleRunner(session, f"la{os.getpid()}-{next(_ids)}", role, toy.ToyLinks(), TIMEOUTS))


def _captured(runner: ZenohRoleRunner) -> tuple[ZenohRoleRunner, Sent, list[control.Done]]:
    runner.start(control.Go(0, (), ROSTER))
    grants: Sent = {}
    runner._grant_pub = _Capture(runner._grant_pub, grants.setdefault("*", []))
    for name, _subs in ROSTER:  # a role that promises and may not end the run grants each receiver on its own key
        if name != runner.name:
            key = runner.prefix + control.TO + control.chunk_of(name) + "/" + runner.name
            runner._to_pubs[name] = _Capture(runner.session.declare_publisher(key), grants.setdefault(name, []))
    digests = _Capture(runner._digest_pub, [])
    runner._digest_pub = digests
    return runner, grants, digests.sent


def ticks(grants: list[control.Done]) -> list[int]:
    return [g.tick for g in grants]


class _Capture:
    """Stands in for one of the runner's grant publishers: keeps every grant, then publishes it."""

    def __init__(self, publisher, sent: list[control.Done]) -> None:
        self.publisher = publisher
        self.sent = sent

    def put(self, payload: bytes) -> None:
        self.sent.append(control.decode_done(payload, "simhost"))
        self.publisher.put(payload)


def test_grants_are_skipped_while_every_promise_holds(session) -> None:
    runner, sent = _world_runner(session, _Promiser(at=[0, 7]))
    for tick in range(12):
        runner.execute(control.Go(tick, ()))
    assert not runner.failed
    # Each receiver hears only what it can use, on its own key: agent/1 (subscribed to the news) tick 0 (news,
    # promise 7) and tick 7 (news); the supervisor tick 0 (never anything for it); then nothing until the next
    # grant is due (every 50 ticks).
    assert sent["*"] == [] and ticks(sent["agent/1"]) == [0, 7] and ticks(sent["supervisor"]) == [0]
    assert sent["agent/1"][0].promises == (("agent/1", 7),)
    assert sent["supervisor"][0].promises == (("supervisor", NEVER),)
    assert [a.key for a in sent["agent/1"][1].announcements] == ["state/world"]
    assert sent["agent/1"][1].announcements[0].first_seq == 1 and sent["supervisor"][0].announcements == ()


def test_digests_carry_every_announcement_at_most_digest_every_ticks_apart(session) -> None:
    every = control.DIGEST_EVERY
    runner, grants, digests = _world_runner_with_digests(session, _Promiser(at=list(range(0, 3 * every, 2))))
    for tick in range(2 * every + 5):
        runner.execute(control.Go(tick, ()))
    assert ticks(grants["agent/1"]) == list(range(0, 2 * every + 5, 2))  # the roles hear each news at once
    assert [d.tick for d in digests] == [every - 1, 2 * every - 1]  # the log and the progress: every 10 ticks
    seqs = [(a.first_seq, len(a.crcs)) for d in digests for a in d.announcements]
    assert seqs == [(0, every // 2), (every // 2, every // 2)]  # everything published, contiguous, once
    assert all(d.promises == () for d in digests)
    runner.on_go(control.Go(2 * every + 5, (), stop=True, abort="agent/1 failed"))
    assert runner._advance() and runner.closed
    # Before it closes: a digest of every tick it ran, with what it published since the last one.
    assert digests[-1].tick == 2 * every + 4 and digests[-1].announcements[0].first_seq == every


def test_a_digest_carries_its_log_only_payloads_and_a_bad_one_is_refused() -> None:
    ann = (Announcement("simhost", "truth/world", 4, (11, 12)),)
    digest = control.Done(9, ann, payloads=(("truth/world", b"\x01\x02"), ("truth/world", b"")))
    assert control.decode_done(control.encode(digest), "simhost") == digest
    assert control.decode_done(control.encode(control.Done(9, ann)), "simhost").payloads == ()
    for bad in ([["truth/world"]], [["truth/world", "text"]], [[3, b"x"]], ["x"]):
        raw = msgpack.packb({"tick": 9, "ann": [], "fin": False, "raw": bad})
        with pytest.raises(DecodeError):
            control.decode_done(raw, "simhost")


def test_a_broken_promise_is_the_roles_failure(session) -> None:
    runner, sent = _world_runner(session, _Promiser(at=[0, 3], lie=True))
    for tick in range(4):
        runner.execute(control.Go(tick, ()))
    assert runner.failed and runner.ticks == 3 and runner.aborted_at == 3
    # Tick 0's grant, then — before the failure report — ticks 1 and 2 (skipped while the promise held), so the
    # recorder can log every tick before the failing one; tick 3 published nothing.
    for receiver in ("agent/1", "supervisor"):
        assert ticks(sent[receiver]) == [0, 2] and sent[receiver][1].promises == () == sent[receiver][1].announcements


def test_an_aborted_role_grants_every_tick_it_ran_before_it_closes(session) -> None:
    runner, sent = _world_runner(session, _Promiser(at=[0, 5]))
    for tick in range(9):
        runner.execute(control.Go(tick, ()))
    assert ticks(sent["agent/1"]) == [0, 5]  # ticks 6 … 8 skipped: agent/1 was promised silence
    assert ticks(sent["supervisor"]) == [0]  # promised silence at tick 0
    runner.on_go(control.Go(9, (), stop=True, abort="agent/1 failed"))  # the run stops at tick 9
    assert runner.end_tick == 8
    assert runner._advance() and runner.closed
    assert ticks(sent["agent/1"]) == [0, 5, 8] and ticks(sent["supervisor"]) == [0, 8]  # every tick it ran


class _Reactor(Role):
    """agent/1: answers the world every ``period`` ticks and at once whenever a plan arrives; promises the
    period, naming the plans as what can bring its answer forward (or, ``lie``, naming nothing)."""

    def __init__(self, period: int, lie: bool = False):
        self.name = "agent/1"
        self.period = period
        self.lie = lie

    def subscriptions(self) -> Sequence[str]:
        return ["state/world", "plan/agent/1"]

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        if tick % self.period == 0 or any(isinstance(d.message, toy.ToyPlan) for d in inbox):
            return [Publish("answer/agent/1", toy.ToyAnswer(tick, 1, 1.0))]
        return []

    def next_send_tick(self, key: str, tick: int) -> int:
        return (tick // self.period + 1) * self.period if matches(key, "answer/agent/1") else NEVER

    def send_triggers(self, key: str) -> Sequence[str]:
        return [] if self.lie or not matches(key, "answer/agent/1") else ["plan/agent/1"]


def _reactor_runner(session, role: Role) -> tuple[ZenohRoleRunner, list[control.Done]]:
    """The runner and the grants it sends the world."""
    runner, sent, _ = _captured(ZenohRoleRunner(session, f"la{os.getpid()}-{next(_ids)}", role, toy.ToyLinks(),
                                                TIMEOUTS))  # fmt: skip
    return runner, sent["simhost"]


def _plan_from_supervisor(runner: ZenohRoleRunner, tick: int, promise: int) -> None:
    """The supervisor publishes its first plan for agent/1 at ``tick`` (delivered 2 and 4 ticks later on
    ToyLinks) and grants ``tick`` with no plan before ``promise``; the payload reaches agent/1 first."""
    from coloco.bus.scheduler import Outbox, announce

    sent = Outbox(runner.run_id, "supervisor").publish(tick, [Publish("plan/agent/1", toy.ToyPlan(1, "p"))])
    runner.on_data("plan/agent/1", sent[0].raw)
    runner.on_grant("supervisor", control.encode(control.Done(tick, tuple(announce(sent)), False,
                                                              (("agent/1", promise),))))  # fmt: skip


def test_a_promise_hanging_on_inputs_holds_until_the_first_tick_one_could_be_delivered(session) -> None:
    runner, sent = _reactor_runner(session, _Reactor(period=30))
    # The world sends on state/world every tick, never on plan/agent/1; the supervisor: no plan before 20.
    runner.on_grant("simhost", control.encode(control.Done(0, (), False, (), (("agent/1", "plan/agent/1", NEVER),))))
    runner.on_grant("supervisor", grant(3, promises=[("agent/1", 20)]))
    assert runner.earliest_delivery(("plan/agent/1",)) == 20 + 2  # its promise, the link's least delay 2
    assert runner.earliest_delivery(("state/world",)) == 1 + 2  # the world may send states at its next tick
    runner.execute(control.Go(0, ()))
    assert dict(sent[-1].promises)["simhost"] == 22  # not 30: a plan could arrive at 22 and be answered at once
    _plan_from_supervisor(runner, 20, promise=40)  # it does send one at 20
    runner.on_grant("simhost", grant(30))
    assert runner.earliest_delivery(("plan/agent/1",)) == 22  # scheduled: the plan's first copy
    for tick in range(1, 30):
        runner.execute(control.Go(tick, ()))
    assert not runner.failed  # answers at 22 and 24 (the copy), each promised
    # Granted at 0, then only where the promise grows: after each answer (the copy at 24, then the period).
    assert [(g.tick, dict(g.promises)["simhost"]) for g in sent] == [(0, 22), (22, 24), (24, 30)]
    assert all(len(g.promises) == 1 for g in sent)  # its own promise only


def test_an_input_a_role_did_not_name_breaks_its_promise_and_fails_it(session) -> None:
    runner, _sent = _reactor_runner(session, _Reactor(period=30, lie=True))
    runner.on_grant("simhost", grant(10))
    runner.on_grant("supervisor", grant(0, promises=[("agent/1", 2)]))
    runner.execute(control.Go(0, ()))  # promises 30 to the world: it does not say a plan can bring it forward
    _plan_from_supervisor(runner, 2, promise=40)  # delivered at 4
    for tick in range(1, 5):
        runner.execute(control.Go(tick, ()))
    assert runner.failed and runner.aborted_at == 4  # it answered the plan at 4: the role's failure, not a silent race


def test_a_profiles_least_delay_bounds_every_delivery_on_the_link() -> None:
    from coloco.bus.links import ProfileLinks, parse_profile

    profile = parse_profile({"name": "mixed", "seed": 3, "links": [
        {"from": "agent/*", "to": "supervisor", "key": "com/**", "delay": {"base_ms": 20, "jitter_ms": 5,
                                                                          "distribution": "uniform"}},
        {"from": "agent/*", "to": "supervisor", "delay": {"base_ms": 30, "distribution": "constant"}},
        {"from": "supervisor", "to": "agent/2", "key": "plan/**", "reorder": 0.1,
         "delay": {"base_ms": 50, "distribution": "constant"}},
        {"from": "supervisor", "to": "agent/*", "delay": {"base_ms": 12, "jitter_ms": 4,
                                                          "distribution": "exponential"}, "duplicate": 0.3},
        {"from": "simhost", "to": "agent/*", "key": "state/**", "delay": {"base_ms": 9, "distribution": "constant"}},
    ]}, "inline")
    links = ProfileLinks(profile)
    expected = {("agent/1", "supervisor"): 15, ("supervisor", "agent/1"): 12, ("supervisor", "agent/2"): 1,
                ("simhost", "agent/1"): 1, ("agent/1", "simhost"): 1}
    keys = ["com/agent/1", "plan/supervisor", "state/agent/1", "cmd/agent/1", "other"]
    for (sender, receiver), least in expected.items():
        assert links.min_delay(sender, receiver) == least, (sender, receiver)
        sent = ((key, seq) for key in keys for seq in range(300))
        assert min(t - 100 for key, seq in sent for t in links.deliveries(sender, receiver, key, seq, 100)) >= least
    assert min(t - 100 for seq in range(2000) for t in links.deliveries("agent/1", "supervisor", "com/agent/1", seq,
                                                                         100)) == 15  # the bound is reached


def test_a_grant_for_one_receiver_reaches_it_on_its_own_key(session) -> None:
    runner = agent_runner(session, finishers=())
    key = runner.prefix + control.TO + control.chunk_of("agent/1") + "/supervisor"
    runner._dispatch(zenoh_bus._GRANT_TO, key, grant(7, promises=[("agent/1", 40)]))
    assert runner.known["supervisor"] == 7 and runner.promised["supervisor"] == 40
    runner._dispatch(zenoh_bus._GRANT, runner.prefix + control.GRANT + "simhost", grant(3))
    assert runner.known["simhost"] == 3 and runner.grant_rejections == 0


def _to_key(runner: ZenohRoleRunner, sender: str) -> str:
    return runner.prefix + control.TO + control.chunk_of(runner.name) + "/" + sender


def test_a_grant_carries_the_messages_only_its_receiver_subscribes_to_in_a_mesh(session) -> None:
    sender, _sent = _world_runner(session, _Promiser(at=[0, 1]))
    sender.mesh_peers = 2
    put: list[str] = []
    sender.put = lambda key, raw: put.append(key)  # type: ignore[method-assign]
    for tick in range(2):
        sender.execute(control.Go(tick, ()))
    grants = sender._to_pubs["agent/1"].sent  # state/world: agent/1 alone subscribes to it
    assert put == [] and [len(g.payloads) for g in grants] == [1, 1] and grants[1].payloads[0][0] == "state/world"
    # The receiver (of the same run) takes the grant, then the messages it announces.
    receivers = []
    for mesh_peers in (2, 0):
        runner = ZenohRoleRunner(session, sender.run_id, toy.Agent("agent/1"), toy.ToyLinks(), TIMEOUTS)
        runner.mesh_peers = mesh_peers
        runner.start(control.Go(0, (), ROSTER, finishers=()))
        runner._dispatch(zenoh_bus._GRANT_TO, _to_key(runner, "simhost"), control.encode(grants[0]))
        receivers.append(runner)
    mesh, star = receivers
    assert mesh.known["simhost"] == 0 and mesh.grant_rejections == 0 and mesh.inbox.inbound.missing() == []
    assert [d.envelope.seq for d in mesh.inbox.take(0) + mesh.inbox.take(1) + mesh.inbox.take(2)] == [0]
    # In a star (an access-control list may rule who publishes on which key) such a grant is refused, counted.
    assert star.known["simhost"] == -1 and star.grant_rejections == 1


class _EndingWorld(_Promiser):
    """A world that may end the run (it never does here) and sends agent/1 news every tick."""

    @property
    def finished(self) -> bool:
        return False


def test_a_role_that_may_end_the_run_grants_a_silent_receiver_from_the_tick_it_needs_on(session) -> None:
    runner, sent = _world_runner(session, _EndingWorld(at=list(range(100))))
    assert runner.may_finish and runner._targeted
    runner.on_grant("supervisor", control.encode(control.Done(0, (), promises=(("simhost", NEVER),), need=20)))
    for tick in range(31):
        runner.execute(control.Go(tick, ()))
    assert ticks(sent["agent/1"]) == list(range(31))  # news every tick
    assert ticks(sent["supervisor"]) == [0, *range(20, 31)]  # its first promise, then from tick 20 on
    runner.on_grant("supervisor", control.encode(control.Done(21, (), need=60)))  # its next event
    for tick in range(31, 75):
        runner.execute(control.Go(tick, ()))
    assert [t for t in ticks(sent["supervisor"]) if t > 30] == [*range(60, 75)]


def test_a_role_that_may_end_the_run_batches_a_receivers_news_until_ten_ticks_or_it_cannot_go_on(session) -> None:
    runner, sent = _world_runner(session, _EndingWorld(at=list(range(100))))
    put: list[tuple[int, str]] = []
    runner.put = lambda key, raw: put.append((runner.ticks, key))  # type: ignore[method-assign]
    runner.on_grant("agent/1", control.encode(control.Done(0, ())))  # it needs every tick (need 0)
    for tick in range(25):
        runner.execute(control.Go(tick, ()))
    assert ticks(sent["agent/1"]) == [0, 10, 20]  # its first promise, then every 10 ticks
    assert [(a.first_seq, len(a.crcs)) for g in sent["agent/1"] for a in g.announcements] == [(0, 1), (1, 10), (11, 10)]
    assert [t for t, key in put if key == "state/world"] == [1] + [11] * 10 + [21] * 10  # held, then sent together
    assert not runner._advance() and ticks(sent["agent/1"])[-1] == 24  # it cannot go on: the rest goes out
    assert len(put) == 25 and runner.known["agent/1"] == 0


def test_a_role_tells_one_that_may_end_the_run_the_tick_it_needs_whenever_that_moves(session) -> None:
    runner = ZenohRoleRunner(session, f"la{os.getpid()}-{next(_ids)}", toy.Supervisor(period=10), toy.ToyLinks(),
                             TIMEOUTS)
    runner.start(control.Go(0, (), ROSTER, finishers=("simhost",)))
    grants: Sent = {}
    for name in ("agent/1", "simhost"):
        key = runner.prefix + control.TO + control.chunk_of(name) + "/" + runner.name
        runner._to_pubs[name] = _Capture(session.declare_publisher(key), grants.setdefault(name, []))
    for tick in range(25):
        runner.known.update({"agent/1": tick, "simhost": tick})  # (the inputs are not what this is about)
        runner.execute(control.Go(tick, ()))
    # Its plans go out at multiples of 10: it may publish at 10 and 20, so the world must grant it 9 and 19.
    needs = [(g.tick, g.need) for g in grants["simhost"]]
    assert needs[0] == (0, 9) and (10, 19) in needs and (20, 29) in needs
    assert all(g.need == 9 for g in grants["simhost"] if g.tick < 10)  # told again only when it moves


class _CountingSupervisor(toy.Supervisor):
    """The toy supervisor (plans at multiples of 10), noting the ticks at which its promises are asked."""

    def __init__(self) -> None:
        super().__init__(period=10)
        self.asked: set[int] = set()

    def next_send_tick(self, key: str, tick: int) -> int:
        self.asked.add(tick)
        return super().next_send_tick(key, tick)


def test_a_role_is_not_asked_its_promises_while_every_one_it_gave_still_holds(session) -> None:
    role = _CountingSupervisor()
    runner = ZenohRoleRunner(session, f"la{os.getpid()}-{next(_ids)}", role, toy.ToyLinks(), TIMEOUTS)
    runner.start(control.Go(0, (), ROSTER))
    for tick in range(25):
        runner.known.update({"agent/1": tick, "simhost": tick})
        runner.execute(control.Go(tick, ()))
    # It promises plans at 10 (then 20): asked at tick 0, then as each promise runs out (9: still 10; 10: now 20;
    # 19, 20); nothing to decide in between.
    assert sorted(role.asked) == [0, 9, 10, 19, 20]


def test_a_role_name_is_one_key_chunk_and_no_two_names_share_one() -> None:
    names = ["agent/1", "agent%2F1", "a/b/c", "a%b", "a%25b", "simhost"]
    chunks = [control.chunk_of(n) for n in names]
    assert len(set(chunks)) == len(names) and all("/" not in c for c in chunks)
