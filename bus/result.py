# SPDX-License-Identifier: Apache-2.0
"""What a run returns, on every transport: ticks run, who finished, failures, counts."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass
class LinkCounts:
    """Traffic on one directed link (sender role → receiver role), counted by the receiver.

    Attributes:
        sent: messages the sender published on keys the receiver subscribes to.
        dropped: of those, messages the link model dropped (no delivery at all).
        copies: delivery copies the link model scheduled (a duplicated message counts 2).
        delivered: copies handed to the receiver before the run ended.
        rejected: messages whose body the receiver rejected (schema, non-finite, …).
    """

    sent: int = 0
    dropped: int = 0
    copies: int = 0
    delivered: int = 0
    rejected: int = 0

    def as_list(self) -> list[int]:
        return [self.sent, self.dropped, self.copies, self.delivered, self.rejected]

    @staticmethod
    def from_list(values: list[int]) -> LinkCounts:
        return LinkCounts(*values)


#: The reason of a run the user stopped (Ctrl-C, or the launcher's ``interrupt()``) while it ticked.
INTERRUPTED = "interrupted by the user"
#: The reason's start when the user stopped it before it ticked (processes starting, participants joining).
INTERRUPTED_AT_STARTUP = "interrupted by the user during start-up"


@dataclass(frozen=True)
class RunFailure:
    """Why a run ended early.

    Attributes:
        role: the role (or participant, e.g. ``_recorder``) that failed; ``""`` if none did
            (interrupted by the user, a start-up problem not tied to one role).
        tick: the simulated tick being run when the failure was detected.
        reason: one line naming the cause.
        detail: more text (a traceback), possibly empty.
    """

    role: str
    tick: int
    reason: str
    detail: str = ""

    def __str__(self) -> str:
        who = self.role or "run"
        return f"{who} failed at tick {self.tick}: {self.reason}"

    @property
    def interrupted(self) -> str:
        """``"start-up"`` or ``"run"`` if the user stopped the run then, else ``""``."""
        if self.role:
            return ""
        if self.reason.startswith(INTERRUPTED_AT_STARTUP):
            return "start-up"
        return "run" if self.reason == INTERRUPTED else ""


@dataclass
class RunResult:
    """The outcome of one run.

    Attributes:
        run_id: the run.
        ticks: ticks run (the last tick run is ``ticks - 1``).
        finished_by: roles that reported ``finished`` at the last tick (empty: tick limit or failure).
        failure: why the run ended early, or None.
        summaries: per role, its :meth:`~coloco.bus.role.Role.summary`.
        rejections: per receiving participant, rejected payloads counted by ``(key, reason)``.
        links: per ``(sender, receiver)``, the link's counts.
        wall_s: wall-clock duration of the ticking phase, s.
        usage: per process of a process run (roles, the recorder, and ``_launcher``: the hub and the
            conductor), its CPU seconds (every thread) and voluntary context switches over the ticking phase
            (a participant's from go 0 to its farewell); empty in one process.
        tick_cpu: per role, the thread CPU seconds of its :meth:`~coloco.bus.role.Role.on_tick` calls over the run
            (its own work — physics, controllers, planners — without the bus around it), on every transport: set
            beside the in-process figures it shows what running as processes costs the roles themselves.
    """

    run_id: str
    ticks: int = 0
    finished_by: tuple[str, ...] = ()
    failure: RunFailure | None = None
    summaries: dict[str, dict[str, Any]] = field(default_factory=dict)
    rejections: dict[str, dict[tuple[str, str], int]] = field(default_factory=dict)
    links: dict[tuple[str, str], LinkCounts] = field(default_factory=dict)
    wall_s: float = 0.0
    usage: dict[str, tuple[float, int]] = field(default_factory=dict)
    tick_cpu: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.failure is None

    def rejection_total(self) -> int:
        return sum(n for counts in self.rejections.values() for n in counts.values())

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable form (tuple keys become ``"a -> b"`` / ``"key: reason"`` strings)."""
        return {
            "run_id": self.run_id,
            "ticks": self.ticks,
            "finished_by": list(self.finished_by),
            "failure": asdict(self.failure) if self.failure else None,
            "summaries": self.summaries,
            "rejections": {
                who: {f"{key}: {reason}": n for (key, reason), n in sorted(counts.items())}
                for who, counts in sorted(self.rejections.items())
            },
            "links": {f"{s} -> {r}": asdict(c) for (s, r), c in sorted(self.links.items())},
            "wall_s": self.wall_s,
        }

    def report(self) -> str:
        """A few human-readable lines."""
        if self.failure:
            head = f"run {self.run_id}: FAILED after {self.ticks} ticks: {self.failure}"
        elif self.finished_by:
            head = f"run {self.run_id}: finished by {', '.join(self.finished_by)} after {self.ticks} ticks"
        else:
            head = f"run {self.run_id}: tick limit reached after {self.ticks} ticks"
        lines = [head + f" ({self.wall_s:.2f} s wall)"]
        total = self.rejection_total()
        if total:
            lines.append(f"  {total} payloads rejected")
        return "\n".join(lines)
