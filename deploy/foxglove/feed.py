# SPDX-License-Identifier: Apache-2.0
"""The recorder's side of ``coloco launch --live``: a :class:`~coloco.bus.role.Recorder` that logs as the
wrapped recorder does and also hands what it records to the live view's process, never waiting for it.

``record_sent`` (in the recorder's loop) only appends to a bounded queue: when the queue is full the
oldest entry is dropped and counted. A daemon thread sends the queue in batches through a pipe to the
live process (:mod:`~coloco.deploy.foxglove.live`); if that process is slow, the thread blocks in the
pipe's write (the GIL released) and the queue drops, the run goes on. Nothing here imports the
Foxglove SDK, so the recorder process stays as light as without ``--live``.

Messages sent every tick (``state/``, ``cmd/``, ``diag/``, ``truth/``: 1 kHz) are forwarded whole only
at every ``period``-th tick — the scene and its series are sampled at that rate anyway — and otherwise
as their fates alone (sender, key, tick, deliveries) so that the live link counters stay exact (or not
at all when they have no receiver: ``diag/`` and ``truth/`` go to the log only).
Everything else (plans, COM reports, planner events, the world's status) is forwarded whole.
"""

from __future__ import annotations

import collections
import threading
import time
from collections.abc import Mapping
from typing import Any

from coloco.bus.envelope import Envelope

#: Keys published every tick, forwarded whole only at sampled ticks.
EVERY_TICK_PREFIXES = ("state/", "cmd/", "diag/", "truth/")
#: Most entries waiting for the live process (≈ 40 s of a full-order N = 2 run's forwarded traffic).
DEFAULT_QUEUE = 20_000
#: Longest wait between two batches, s.
BATCH_S = 0.02

#: Pipe items: ``("m", raw, deliveries)`` a whole message (its wire bytes); ``("f", sender, key, tick,
#: deliveries)`` a message's fates only; ``("end", stats)`` the run is over (the last item).
Item = tuple[Any, ...]


class LiveFeed:
    """Records through ``inner`` (a :class:`~coloco.deploy.run.processes.RecorderSpec`, built here, or a
    recorder) and forwards to ``feed`` (the write end of a ``multiprocessing`` pipe)."""

    def __init__(self, inner: Any, feed: Any, period: int = 20, queue: int = DEFAULT_QUEUE):
        if period < 1 or queue < 1:
            raise ValueError(f"period and queue must be ≥ 1, got {period}, {queue}")
        self.inner = inner.build() if hasattr(inner, "build") else inner
        self.feed = feed
        self.period = period
        self._queue: collections.deque[Item] = collections.deque()
        self._limit = queue
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._closing = False
        self._closed = False
        self._gone = False  # the pipe broke: the live process is gone
        #: Entries handed to the pipe, dropped from the full queue (oldest first), and messages forwarded as
        #: their fates only.
        self.forwarded = 0
        self.dropped = 0
        self.fates_only = 0
        self.skipped = 0
        self.cpu_s = 0.0  # the forwarding thread's CPU time, s
        self._thread = threading.Thread(target=self._forward, daemon=True, name="coloco-live-feed")
        self._thread.start()

    # -- Recorder protocol ---------------------------------------------------------------------
    def record_sent(self, envelope: Envelope, raw: bytes, deliveries: dict[str, list[int]]) -> None:
        self.inner.record_sent(envelope, raw, deliveries)
        if envelope.key.startswith(EVERY_TICK_PREFIXES) and envelope.tick % self.period:
            if not deliveries:  # a log-only message (diag/, truth/) between samples: nothing to show
                self.skipped += 1
                return
            self.fates_only += 1
            self._put(("f", envelope.sender, envelope.key, envelope.tick, deliveries))
        else:
            self._put(("m", raw, deliveries))

    def record_rejected(self, receiver: str, tick: int, full_key: str, raw: bytes, reason: str, detail: str) -> None:
        self.inner.record_rejected(receiver, tick, full_key, raw, reason, detail)

    def record_event(self, tick: int, kind: str, detail: Mapping[str, Any]) -> None:
        recorder_event = getattr(self.inner, "record_event", None)
        if recorder_event is not None:
            recorder_event(tick, kind, detail)

    def close(self, wait_s: float = 2.0) -> None:
        """Close the log, then send what is queued and the end mark (waiting at most ``wait_s`` for the
        live process to take it). Idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            self.inner.close()
        finally:
            with self._lock:
                self._closing = True
            self._wake.set()
            self._thread.join(wait_s)  # a stalled live process leaves the daemon thread behind: the run is over

    # -- the queue -----------------------------------------------------------------------------
    def _put(self, item: Item) -> None:
        with self._lock:
            if self._gone:
                self.dropped += 1
                return
            if len(self._queue) >= self._limit:
                self._queue.popleft()
                self.dropped += 1
            self._queue.append(item)

    def stats(self) -> dict[str, int]:
        return {"forwarded": self.forwarded, "dropped": self.dropped, "fates_only": self.fates_only,
                "skipped": self.skipped, "feed_cpu_s": round(self.cpu_s, 3)}

    def _forward(self) -> None:
        cpu0 = time.thread_time()
        while True:
            self.cpu_s = time.thread_time() - cpu0
            self._wake.wait(BATCH_S)
            self._wake.clear()
            with self._lock:
                batch = list(self._queue)
                self._queue.clear()
                closing = self._closing
            if batch:
                if not self._send(batch):
                    return
                self.forwarded += len(batch)
            if closing:
                with self._lock:
                    if self._queue:  # appended meanwhile (late records): once more
                        continue
                self._send([("end", self.stats())])
                return

    def _send(self, batch: list[Item]) -> bool:
        try:
            self.feed.send(batch)
        except (OSError, EOFError, ValueError):  # the live process is gone: stop forwarding, keep recording
            with self._lock:
                self._gone = True
                self.dropped += len(self._queue)
                self._queue.clear()
            return False
        return True
