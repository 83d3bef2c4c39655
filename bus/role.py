# SPDX-License-Identifier: Apache-2.0
"""What a role is, as every transport sees it (in-memory and Zenoh alike).

Lockstep semantics, identical on every transport:

- Simulated time advances in ticks of 1 ms, ``tick = 0, 1, 2, …``. At every tick each role's
  :meth:`Role.on_tick` is called exactly once, with the messages delivered to it at that tick.
- A message published while processing tick ``t`` is delivered to each receiver at the tick
  the link model gives (``t + max(1, delay)``), or not at all (dropped); a message can also be
  delivered more than once (duplication). Nothing published at tick ``t`` is visible at tick
  ``t``, so roles of one tick may run in parallel in separate processes.
- The receivers of a key are the roles, other than the sender, whose subscriptions match it
  (Zenoh key-expression rules: ``*`` one chunk, ``**`` any number of chunks).
- The inbox of a tick is ordered by ``(sent tick, sender, key, seq, copy)``: deterministic,
  independent of wall-clock arrival order.
- The run ends after the first tick at which any role reports :attr:`Role.finished`, or at the
  tick limit.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from coloco.bus.envelope import Envelope
from coloco.bus.messages import Message


@dataclass(frozen=True)
class Publish:
    """A message a role wants sent on relative ``key``."""

    key: str
    message: Message


@dataclass(frozen=True)
class Delivery:
    """A message delivered to a role: its envelope, the decoded message, the delivery tick."""

    envelope: Envelope
    message: Message
    tick: int
    copy: int = 0  # 0 for the original, 1, 2, … for emulated duplicates


class Role(ABC):
    """A participant of the co-simulation: plain logic, no transport code."""

    #: Role name, e.g. ``simhost``, ``supervisor``, ``agent/1``; unique in a run.
    name: str

    @abstractmethod
    def subscriptions(self) -> Sequence[str]:
        """Relative key expressions this role receives (e.g. ``state/agent/1``, ``plan/**``)."""

    @abstractmethod
    def on_tick(self, tick: int, inbox: Sequence[Delivery]) -> Sequence[Publish]:
        """Process one tick with its deliveries; return what to publish at this tick."""

    @property
    def finished(self) -> bool:
        """True once this role wants the run to end (normally only the world does).

        A role whose class does not override this property never ends the run; the Zenoh transport
        then does not make every other role wait for each of its ticks.
        """
        return False

    def next_send_tick(self, key: str, tick: int) -> int:
        """A promise, asked right after :meth:`on_tick` ``(tick)``: the first tick ``> tick`` at which this
        role may publish on a key matching expression ``key`` (a receiver's subscription), or
        :data:`NEVER`.

        Optional. The default promises nothing beyond the next tick (``tick + 1``), so correctness never
        depends on it; a role that knows its schedule (a planner's next event, a report every 10 ms)
        lets the roles it sends to run ahead to that tick without waiting for it. A promise must hold:
        publishing on such a key before the promised tick is the role's failure (``PublishError``).
        It must be a pure function of the role's state (the same on every transport).
        """
        return tick + 1

    def send_triggers(self, key: str) -> Sequence[str]:
        """Which of this role's own subscriptions can make it publish on a key matching ``key`` earlier than
        :meth:`next_send_tick` says: that answer then assumes no message on them is delivered before it.

        Optional (default: none, the answer of :meth:`next_send_tick` is unconditional). A role whose output
        reacts to an input at once (an agent whose COP changes the tick a new plan arrives) names that input
        here; the transport, which knows the senders' grants, promises and the links' least delays, then
        promises the earlier of :meth:`next_send_tick` and the first tick a message on one of these
        subscriptions could still be delivered (docs/COSIM.md, "Promises"). Must be entries of
        :meth:`subscriptions` and a pure function of the role's configuration.
        """
        return ()

    def summary(self) -> dict[str, Any]:
        """Figures for the run summary (JSON-serialisable)."""
        return {}

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release resources; called once when the run ends, also on failure."""


#: ``next_send_tick``'s answer for "not before the end of the run".
NEVER = 2**62


class LinkModel(Protocol):
    """Decides each message's fate on each link: a pure, seeded function."""

    def deliveries(self, sender: str, receiver: str, key: str, seq: int, sent_tick: int) -> list[int]:
        """Delivery ticks of one message on one link: ``[]`` = dropped, two entries = duplicated.

        Must be a pure function of its arguments and the model's profile and seed, and every
        tick must be ``>= sent_tick + 1``.

        A model may also offer ``min_delay(sender, receiver) -> int``: a lower bound (≥ 1) of
        ``tick - sent_tick`` over every message of that link on any key; the Zenoh transport then lets
        the receiver run that many ticks ahead of the sender (without it: 1).
        """
        ...


class IdealLinks:
    """Every message delivered once, one tick after it was sent."""

    def deliveries(self, sender: str, receiver: str, key: str, seq: int, sent_tick: int) -> list[int]:
        return [sent_tick + 1]


class Recorder(Protocol):
    """Receives every message a transport sends, with its fate on every link (the run log)."""

    def record_sent(self, envelope: Envelope, raw: bytes, deliveries: dict[str, list[int]]) -> None:
        """One published message: its envelope, its exact wire bytes, and per receiver role the
        delivery ticks (``[]`` = dropped on that link)."""
        ...

    def record_rejected(self, receiver: str, tick: int, full_key: str, raw: bytes, reason: str, detail: str) -> None:
        """A payload a role's transport rejected (malformed, foreign run, wrong version, …)."""
        ...

    def close(self) -> None:
        """Flush and finish the log."""
        ...
