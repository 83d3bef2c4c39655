# SPDX-License-Identifier: Apache-2.0
"""Toy roles, link model and recorder for the transport tests (importable by spawned children).

Scenario: ``simhost`` publishes a counter state every tick; each ``agent/<i>`` answers every
state it receives with a function of it; ``supervisor`` aggregates the answers and every few
ticks sends each agent a plan offset. The world folds the answers it receives into its counter,
so the outcome depends on every delivery's tick and order.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import msgpack
import numpy as np

from coloco.bus.envelope import Envelope
from coloco.bus.keyexpr import matches
from coloco.bus.messages import Message, array_field, message
from coloco.bus.role import NEVER, Delivery, Publish, Role

MODULUS = 1_000_003


@message
class ToyState(Message):
    TYPE = "toy/State"
    VERSION = 1
    tick: int
    value: int
    pos: np.ndarray = array_field((3,), unit="m")


@message
class ToyAnswer(Message):
    TYPE = "toy/Answer"
    VERSION = 1
    about_tick: int
    value: int
    gain: float


@message
class ToyPlan(Message):
    TYPE = "toy/Plan"
    VERSION = 1
    offset: int
    label: str


def _trace(inbox: Sequence[Delivery]) -> list[list[Any]]:
    return [[d.tick, d.envelope.tick, d.envelope.sender, d.envelope.key, d.envelope.seq, d.copy] for d in inbox]


class World(Role):
    """The clock: publishes ``state/world`` each tick; finishes after ``finish_at``."""

    def __init__(self, name: str = "simhost", finish_at: int = 40, fail_at: int = -1):
        self.name = name
        self.finish_at = finish_at
        self.fail_at = fail_at
        self.value = 1
        self.answers = 0
        self.last_tick = -1
        self.trace: list[list[Any]] = []

    def subscriptions(self) -> Sequence[str]:
        return ["answer/*/*"]

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        if tick == self.fail_at:
            raise RuntimeError(f"toy world fails at tick {tick}")
        self.trace.extend(_trace(inbox))
        for d in inbox:
            self.value = (self.value * 31 + d.message.value + d.copy) % MODULUS
            self.answers += 1
        self.last_tick = tick
        pos = np.array([tick * 0.001, self.value / MODULUS, -0.5])
        out = [Publish("state/world", ToyState(tick=tick, value=self.value, pos=pos))]
        if tick % 3 == 0:  # log only (no role subscribes): the Zenoh bus carries it in the world's digests
            out.append(Publish("status/world", ToyState(tick=tick, value=self.answers, pos=pos)))
        return out

    @property
    def finished(self) -> bool:
        return self.last_tick >= self.finish_at

    def next_send_tick(self, key: str, tick: int) -> int:
        return tick + 1 if matches(key, "state/world") else NEVER  # nothing else that a role hears

    def summary(self) -> dict[str, Any]:
        return {"value": self.value, "answers": self.answers, "trace": self.trace}


class Agent(Role):
    """Answers each world state on ``answer/agent/<i>``; takes plans from ``plan/agent/<i>``."""

    def __init__(self, name: str, gain: int = 3):
        self.name = name
        self.gain = gain
        self.offset = 0
        self.received = 0
        self.trace: list[list[Any]] = []

    def subscriptions(self) -> Sequence[str]:
        return ["state/world", f"plan/{self.name}", "plan/**"]  # overlapping on purpose

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        self.trace.extend(_trace(inbox))
        out = []
        for d in inbox:
            self.received += 1
            if isinstance(d.message, ToyPlan):
                if d.envelope.key == f"plan/{self.name}":
                    self.offset = d.message.offset
            else:
                value = (d.message.value * self.gain + self.offset) % MODULUS
                out.append(Publish(f"answer/{self.name}", ToyAnswer(d.message.tick, value, float(self.gain))))
        return out

    def next_send_tick(self, key: str, tick: int) -> int:
        return tick + 1 if matches(key, f"answer/{self.name}") else NEVER  # answers, whenever a state comes

    def summary(self) -> dict[str, Any]:
        return {"received": self.received, "offset": self.offset, "trace": self.trace}


class Supervisor(Role):
    """Sums the answers; every ``period`` ticks publishes a plan to each agent seen."""

    def __init__(self, name: str = "supervisor", period: int = 5):
        self.name = name
        self.period = period
        self.total = 0
        self.agents: set[str] = set()
        self.trace: list[list[Any]] = []

    def subscriptions(self) -> Sequence[str]:
        return ["answer/**"]

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        self.trace.extend(_trace(inbox))
        for d in inbox:
            self.total = (self.total + d.message.value) % MODULUS
            self.agents.add(d.envelope.sender)
        if tick % self.period:
            return []
        return [Publish(f"plan/{a}", ToyPlan(self.total % 97, f"t{tick}")) for a in sorted(self.agents)]

    def next_send_tick(self, key: str, tick: int) -> int:
        """Plans go out on ``plan/<agent>`` at multiples of ``period`` only."""
        if key == "**" or key.startswith(("plan/", "*/")):
            return (tick // self.period + 1) * self.period
        return NEVER

    def summary(self) -> dict[str, Any]:
        return {"total": self.total, "trace": self.trace}


def make_roles(n_agents: int = 2, finish_at: int = 40) -> list[Role]:
    """The toy scenario in one process (for the memory bus)."""
    roles: list[Role] = [World(finish_at=finish_at), Supervisor()]
    roles += [Agent(f"agent/{i}", gain=2 + i) for i in range(1, n_agents + 1)]
    return roles


def make_world(finish_at: int = 40, fail_at: int = -1) -> Role:
    return World(finish_at=finish_at, fail_at=fail_at)


def make_agent(index: int) -> Role:
    return Agent(f"agent/{index}", gain=2 + index)


def make_supervisor() -> Role:
    return Supervisor()


class SlowRole(Role):
    """A role that subscribes to nothing and sleeps each tick (for failure tests)."""

    def __init__(self, name: str = "sleeper", sleep_s: float = 0.0):
        self.name = name
        self.sleep_s = sleep_s

    def subscriptions(self) -> Sequence[str]:
        return []

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        if self.sleep_s:
            import time

            time.sleep(self.sleep_s)
        return []


def make_sleeper(sleep_s: float = 0.0) -> Role:
    return SlowRole(sleep_s=sleep_s)


class ToyLinks:
    """Deterministic link model: per-link base delay, a seq-dependent jitter, drops, duplicates.

    ``deliveries`` = ``[]`` if ``seq % drop_every == drop_every - 1``; else
    ``[t + d]`` with ``d = base + (seq % 3)``, plus a second copy at ``t + d + 2`` if
    ``seq % dup_every == 0``; ``base`` is 1 on links into the world, 2 otherwise.
    """

    def __init__(self, drop_every: int = 7, dup_every: int = 5):
        self.drop_every = drop_every
        self.dup_every = dup_every

    def delay(self, sender: str, receiver: str, seq: int) -> int:
        return self.min_delay(sender, receiver) + seq % 3

    def min_delay(self, sender: str, receiver: str) -> int:
        """The least delay of any message on a link (the transport may run the receiver that far ahead)."""
        return 1 if receiver == "simhost" else 2

    def deliveries(self, sender: str, receiver: str, key: str, seq: int, sent_tick: int) -> list[int]:
        if self.drop_every and seq % self.drop_every == self.drop_every - 1:
            return []
        t = sent_tick + self.delay(sender, receiver, seq)
        if self.dup_every and seq % self.dup_every == 0:
            return [t, t + 2]
        return [t]


class ListRecorder:
    """Keeps every record in memory: ``sent`` and ``rejected`` lists."""

    def __init__(self) -> None:
        self.sent: list[tuple[Envelope, bytes, dict[str, list[int]]]] = []
        self.rejected: list[tuple[str, int, str, bytes, str, str]] = []
        self.closed = 0

    def record_sent(self, envelope: Envelope, raw: bytes, deliveries: dict[str, list[int]]) -> None:
        self.sent.append((envelope, raw, {k: list(v) for k, v in deliveries.items()}))

    def record_rejected(self, receiver: str, tick: int, full_key: str, raw: bytes, reason: str, detail: str) -> None:
        self.rejected.append((receiver, tick, full_key, raw, reason, detail))

    def close(self) -> None:
        self.closed += 1

    def comparable(self) -> list[list[Any]]:
        return [comparable(env, d) for env, _raw, d in self.sent]


def comparable(env: Envelope, deliveries: dict[str, list[int]]) -> list[Any]:
    """What must match across transports and runs: everything but the wall-clock time."""
    return [env.key, env.sender, env.seq, env.tick, env.type, env.version, env.body, sorted(deliveries.items())]


class FileRecorder:
    """Appends msgpack records to a file (what a recorder process leaves for a test to read)."""

    def __init__(self, path: str):
        self._file = open(path, "wb")  # noqa: SIM115 - closed in close()

    def record_sent(self, envelope: Envelope, raw: bytes, deliveries: dict[str, list[int]]) -> None:
        self._file.write(msgpack.packb(["sent", raw, {k: list(v) for k, v in sorted(deliveries.items())}]))

    def record_rejected(self, receiver: str, tick: int, full_key: str, raw: bytes, reason: str, detail: str) -> None:
        self._file.write(msgpack.packb(["rejected", receiver, tick, full_key, raw, reason, detail]))

    def close(self) -> None:
        self._file.write(msgpack.packb(["closed"]))
        self._file.close()


def read_file_records(path: str) -> tuple[list[list[Any]], list[list[Any]], bool]:
    """(sent as comparable rows, rejected rows, closed?) from a :class:`FileRecorder` file."""
    sent, rejected, closed = [], [], False
    with open(path, "rb") as f:
        for rec in msgpack.Unpacker(f, raw=False):
            if rec[0] == "sent":
                sent.append(comparable(Envelope.decode(rec[1]), rec[2]))
            elif rec[0] == "rejected":
                rejected.append(rec[1:])
            else:
                closed = True
    return sent, rejected, closed


class Gate(Role):
    """Holds the whole run at tick ``at_tick`` until file ``path`` exists (or ``max_wait_s`` passed); creates
    ``<path>.held`` when it starts holding (the conductor's view of the ticks lags by up to a digest)."""

    def __init__(self, path: str, at_tick: int = 5, max_wait_s: float = 20.0, name: str = "gate"):
        self.name = name
        self.path = path
        self.at_tick = at_tick
        self.max_wait_s = max_wait_s

    def subscriptions(self) -> Sequence[str]:
        return []

    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        if tick == self.at_tick:
            import os
            import time

            deadline = time.monotonic() + self.max_wait_s
            open(self.path + ".held", "w").close()
            while not os.path.exists(self.path) and time.monotonic() < deadline:
                time.sleep(0.01)
        return []


def gate_held(path: str | os.PathLike[str]) -> bool:
    """Has the :class:`Gate` of file ``path`` started holding the run?"""
    return os.path.exists(f"{os.fspath(path)}.held")


def make_gate(path: str, at_tick: int = 5, max_wait_s: float = 20.0) -> Role:
    return Gate(path, at_tick, max_wait_s)
