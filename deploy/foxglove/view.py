# SPDX-License-Identifier: Apache-2.0
"""``coloco view LOG``: a finished run's scene served over Foxglove's WebSocket protocol.

The scene (:func:`~coloco.deploy.foxglove.log_source.log_emissions`) is built while the first pass
plays (a channel is advertised when its first message comes; the static scene comes first) and kept
for the next passes. The run is played in simulated time — ``speed`` simulated seconds per wall
second, or as fast as it is built with ``speed = 0`` — then again from the start after a short
pause, until interrupted. The server announces the
simulated time (the ``time`` capability), so Foxglove's clock is the run's. The static scene
(terrain, footholds, targets, robot bodies) is sent again whenever a viewer subscribes, so a
viewer that joins mid-run sees it at once.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import foxglove
from foxglove.websocket import Capability, ChannelView, Client

from coloco.deploy.foxglove.log_source import log_emissions, log_setup
from coloco.deploy.foxglove.scene import STATIC_TOPICS, Emission
from coloco.deploy.foxglove.sink import ContextSink


@dataclass(frozen=True)
class ViewOptions:
    host: str = "127.0.0.1"
    port: int = 8765
    #: Simulated seconds per wall second; 0 = as fast as possible.
    speed: float = 1.0
    #: Wall seconds between the end of a pass and the next.
    pause_s: float = 2.0
    #: Passes to play (0 = until interrupted).
    passes: int = 0
    scene_hz: float = 50.0
    series_hz: float = 1000.0


class SubscriptionWatch:
    """Server listener: notes that a viewer subscribed to a static topic (the player re-sends them)."""

    def __init__(self) -> None:
        self.static_wanted = threading.Event()
        self.subscribed: set[str] = set()
        self._new: list[str] = []
        self._lock = threading.Lock()

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        with self._lock:
            self.subscribed.add(channel.topic)
            self._new.append(channel.topic)
        if channel.topic in STATIC_TOPICS:
            self.static_wanted.set()

    def take_new(self) -> list[str]:
        """The topics subscribed to since the last call (a subscriber per entry, in order)."""
        with self._lock:
            new, self._new = self._new, []
        return new

    def on_unsubscribe(self, client: Client, channel: ChannelView) -> None:
        return None


class LogViewer:
    """A WebSocket server playing ``emissions`` (one run's scene) in simulated time."""

    def __init__(self, emissions: Iterable[Emission], options: ViewOptions, name: str = "coloco view"):
        if options.speed < 0:
            raise ValueError(f"speed must be ≥ 0, got {options.speed}")
        self._source: Iterator[Emission] | None = iter(emissions)
        self.emissions: list[Emission] = []  # what the source gave so far (all of it after the first pass)
        self.static: list[Emission] = []
        self.options = options
        self.context = foxglove.Context()
        self.sink = ContextSink(self.context)
        self.listener = SubscriptionWatch()
        self.server = foxglove.start_server(name=name, host=options.host, port=options.port,
                                            capabilities=[Capability.Time], server_listener=self.listener,
                                            context=self.context)
        self.passes = 0

    @property
    def port(self) -> int:
        return self.server.port

    def play(self, stop: Callable[[], bool] = lambda: False) -> None:
        """Play passes until ``options.passes`` are done or ``stop()`` is true (Ctrl-C also ends it)."""
        o = self.options
        while not stop() and (o.passes == 0 or self.passes < o.passes):
            self._pass(stop)
            self.passes += 1
            if self.passes == o.passes:
                return
            end = time.monotonic() + o.pause_s
            while not stop() and time.monotonic() < end:
                self._static_if_wanted()
                time.sleep(0.05)

    def close(self) -> None:
        self.server.stop()
        self.sink.close()

    def _replay(self) -> Iterator[Emission]:
        """The emissions kept so far, then the rest of the source (kept as they come)."""
        yield from self.emissions
        while self._source is not None:
            e = next(self._source, None)
            if e is None:
                self._source = None
                return
            self.emissions.append(e)
            if e.topic in STATIC_TOPICS:
                self.static.append(e)
            yield e

    def _pass(self, stop: Callable[[], bool]) -> None:
        speed, t0_sim, t0_wall = self.options.speed, None, time.monotonic()
        last_time = None
        for e in self._replay():
            if stop():
                return
            if t0_sim is None:
                t0_sim = e.log_time
            if speed > 0:
                due = t0_wall + (e.log_time - t0_sim) * 1e-9 / speed
                while (wait := due - time.monotonic()) > 0:
                    self._static_if_wanted()
                    time.sleep(min(wait, 0.05))
            if e.log_time != last_time:
                self.server.broadcast_time(e.log_time)
                last_time = e.log_time
            self._static_if_wanted()
            self.sink.emit(e)

    def _static_if_wanted(self) -> None:
        self.listener.take_new()  # (the live view re-sends more; here the static scene is enough)
        if self.listener.static_wanted.is_set():
            self.listener.static_wanted.clear()
            for e in self.static:
                self.sink.emit(e)


def open_viewer(log: str | Path, options: ViewOptions) -> LogViewer:
    """A :class:`LogViewer` of the run log ``log``, its server listening (the scene is built as it plays)."""
    setup = log_setup(log, options.scene_hz, options.series_hz)
    return LogViewer(log_emissions(log, setup), options, name=f"coloco view {Path(log).name}")
