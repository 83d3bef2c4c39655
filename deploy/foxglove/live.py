# SPDX-License-Identifier: Apache-2.0
"""``coloco launch SCENARIO --live [PORT]``: the run's scene served over Foxglove's WebSocket protocol while
it runs, from a process of its own that is not a participant of the run.

The recorder (:class:`~coloco.deploy.foxglove.feed.LiveFeed`) hands it what it records through a pipe,
never waiting for it; this process decodes the messages, feeds them to the same
:class:`~coloco.deploy.foxglove.scene.SceneBuilder` as ``coloco view`` and publishes the emissions on a
``foxglove`` WebSocket server (127.0.0.1 unless told otherwise), which queues per client and drops
for a slow one. Nothing in the lockstep waits for this process, for the server or for a viewer: a
slow or absent viewer, or a slow live process, costs dropped scene messages (counted), never a tick.

The launcher (:class:`LiveServer`) starts it before the run, learns the port it got, and stops it
after the run (its failure, if any, shown as an event first); it dies with the launcher.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import multiprocessing.connection
import os
import signal
import sys
import time
from dataclasses import dataclass
from types import FrameType
from typing import Any

from coloco.deploy.foxglove.feed import LiveFeed
from coloco.deploy.run.processes import RecorderSpec, die_with_parent, spawning
from coloco.proctitle import set_title

_SPAWN = multiprocessing.get_context("spawn")
#: The live process's niceness increment: the run's processes go first when the cores are busy (the feed's
#: queue absorbs the lag, and drops beyond).
LIVE_NICE = 10
#: Topics whose newest message a viewer gets when it subscribes (each SceneUpdate replaces its entities).
LATCHED_PREFIX = "/scene/"
#: A channel first advertised while a viewer is connected and not subscribed to by any viewer this long after
#: is advertised once more, s (see :meth:`_LivePlayer._readvertise_unheard`).
READVERTISE_S = 1.0
#: At the stop, after channels were first advertised while draining the pipe: how long the live process goes on
#: answering subscriptions once none came, and at most, s (a viewer needs a round trip to subscribe).
LINGER_QUIET_S = 0.3
LINGER_MAX_S = 2.0


@dataclass(frozen=True)
class LiveOptions:
    """Where the live view listens and how densely it samples the run (simulated Hz)."""

    host: str = "127.0.0.1"
    port: int = 8765
    scene_hz: float = 50.0
    series_hz: float = 50.0
    #: Most entries the recorder keeps waiting for this process (the oldest are dropped beyond).
    queue: int = 20_000

    @property
    def period(self) -> int:
        """Ticks between the per-tick messages forwarded whole (the finer of the two rates)."""
        return max(1, round(1000 / max(self.scene_hz, self.series_hz)))


@dataclass(frozen=True)
class _LiveArgs:
    run_id: str
    scenario: dict[str, Any]
    source: str
    options: LiveOptions
    parent_pid: int


def _terminate(signum: int, frame: FrameType | None) -> None:
    raise SystemExit(128 + signum)


def _live_main(args: _LiveArgs, feed: multiprocessing.connection.Connection,
               control: multiprocessing.connection.Connection) -> None:  # fmt: skip
    """Entry point of the live process: serve until the launcher says stop (or the launcher dies)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the launcher handles Ctrl-C and stops this process
    signal.signal(signal.SIGTERM, _terminate)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    die_with_parent(args.parent_pid)
    set_title("live", args.run_id)
    with contextlib.suppress(OSError):  # below the run's processes: on a busy machine the view yields the CPU
        os.nice(LIVE_NICE)
    try:
        player = _LivePlayer(args)
    except Exception as exc:  # the port is taken, the scenario cannot be drawn, …
        control.send(("error", f"{type(exc).__name__}: {exc}"))
        sys.exit(3)
    control.send(("ready", player.port))
    try:
        player.serve(feed, control)
    finally:
        player.close()


class _LivePlayer:
    """The scene builder and the WebSocket server of one run (in the live process)."""

    def __init__(self, args: _LiveArgs):
        import foxglove
        from foxglove.websocket import Capability

        from coloco.deploy.config.scenario import parse_scenario
        from coloco.deploy.foxglove.scene import STATIC_TOPICS, SceneBuilder
        from coloco.deploy.foxglove.setup import setup_from_scenario
        from coloco.deploy.foxglove.sink import ContextSink
        from coloco.deploy.foxglove.view import SubscriptionWatch

        o = args.options
        self.static_topics = STATIC_TOPICS
        self.builder = SceneBuilder(setup_from_scenario(parse_scenario(args.scenario, args.source), o.scene_hz,
                                                        o.series_hz))  # fmt: skip
        self.context = foxglove.Context()
        self.sink = ContextSink(self.context)
        self.watch = SubscriptionWatch()
        self.server = foxglove.start_server(name=f"coloco live {args.run_id}", host=o.host, port=o.port,
                                            capabilities=[Capability.Time], server_listener=self.watch,
                                            context=self.context)  # fmt: skip
        self.static = self.builder.static()
        self.received = 0  # messages and fates from the feed
        self.undecodable = 0
        self.upstream: dict[str, int] = {}
        self._time = -1
        self.latest: dict[str, Any] = {}  # scene topic -> its newest emission (re-sent to a new subscriber)
        for e in self.static:
            self.sink.emit(e)
        self._fresh: dict[str, float] = {}  # topic -> when its channel was first advertised while serving
        self.readvertised = 0
        self._cpu0 = time.process_time()  # CPU while serving the run (start-up excluded), s

    @property
    def port(self) -> int:
        return int(self.server.port)

    def serve(self, feed: multiprocessing.connection.Connection,
              control: multiprocessing.connection.Connection) -> None:  # fmt: skip
        waiting: list[Any] = [feed, control]
        while True:
            for ready in multiprocessing.connection.wait(waiting, 0.05):
                if ready is control:
                    try:
                        request = control.recv()
                    except EOFError:  # the launcher is gone
                        return
                    known = set(self.sink.channels)
                    self._drain(feed if feed in waiting else None)
                    self._stop(request)
                    if set(self.sink.channels) - known:
                        self._linger()
                    control.send(("stats", self.stats()))
                    return
                try:
                    batch = feed.recv()
                except EOFError:  # the recorder closed its end (or died)
                    waiting.remove(feed)
                    continue
                for item in batch:
                    self._take(item)
            self._static_if_wanted()
            self._readvertise_unheard()

    def _drain(self, feed: multiprocessing.connection.Connection | None) -> None:
        """Before stopping: take every batch the recorder forwarded and not yet read, and answer the newest
        subscriptions, so that a viewer gets the run up to its end (a lagging live process — it runs at a
        lower priority — would otherwise stop with the end of the run still in its pipe)."""
        while feed is not None and feed.poll(0):
            try:
                batch = feed.recv()
            except EOFError:
                break
            for item in batch:
                self._take(item)
        self._static_if_wanted()

    def _linger(self) -> None:
        """Channels first advertised while draining (this process lagged behind the run, e.g. on a busy machine,
        where it runs at a lower priority): a connected viewer has not had the time to subscribe to them (or has
        not even connected: its handshake waited for this process too). Answer its subscriptions (with the
        newest message of each scene topic) until none came for :data:`LINGER_QUIET_S`, at most
        :data:`LINGER_MAX_S`."""
        start = last = time.monotonic()
        while (now := time.monotonic()) - last < LINGER_QUIET_S and now - start < LINGER_MAX_S:
            if self._static_if_wanted():
                last = time.monotonic()
            self._readvertise_unheard()
            time.sleep(0.02)

    def _take(self, item: tuple[Any, ...]) -> None:
        from coloco.bus.envelope import DecodeError, Envelope

        kind = item[0]
        self.received += kind != "end"
        if kind == "m":
            try:
                env = Envelope.decode(item[1])
            except DecodeError:
                self.undecodable += 1
                return
            self._emit(env.tick, self.builder.on_envelope(env, item[2]))
        elif kind == "f":
            _, sender, key, tick, deliveries = item
            self._emit(tick, self.builder.on_fates(key, tick, sender, deliveries))
        elif kind == "end":
            self.upstream = dict(item[1])
            self._emit(self._time, self.builder.finish())

    def _emit(self, tick: int, emissions: list[Any]) -> None:
        if tick > self._time:
            self._time = tick
            self.server.broadcast_time(tick * 1_000_000)
        for e in emissions:
            if e.topic not in self.sink.channels:
                self._fresh[e.topic] = time.monotonic()
            self.sink.emit(e)
            if e.topic.startswith(LATCHED_PREFIX):
                self.latest[e.topic] = e

    def _stop(self, request: tuple[Any, ...]) -> None:
        """The launcher's stop: ``("stop", failure)`` with the run's failure (role, tick, reason) or None."""
        failure = request[1] if len(request) > 1 else None
        if failure:
            tick = max(int(failure.get("tick", 0)), 0)
            self._emit(tick, self.builder.on_event(tick, "failure", {"role": failure.get("role", ""),
                                                                      "reason": failure.get("reason", "")}))
        self._emit(self._time, self.builder.finish())

    def _static_if_wanted(self) -> bool:
        """A viewer that subscribes gets the static scene and the newest message of each scene topic at once
        (a channel is advertised with its first message, which a viewer can only miss; a plan or a support
        polygon may not come again for a domain). Whether a viewer subscribed since the last call."""
        if self.watch.static_wanted.is_set():
            self.watch.static_wanted.clear()
            for e in self.static:
                self.sink.emit(e)
        new = dict.fromkeys(self.watch.take_new())
        for topic in new:
            e = self.latest.get(topic)
            if e is not None and topic not in self.static_topics:
                self.sink.emit(e)
        return bool(new)

    def _readvertise_unheard(self) -> None:
        """Advertise once more each channel that appeared while a viewer was connected and that no viewer
        subscribed to within :data:`READVERTISE_S`. The SDK (foxglove-sdk 0.30) sends a new channel's
        advertisement before it registers the channel for the client, so a fast viewer's subscription can be
        refused as "unknown channel" — the viewer then believes it is subscribed and gets nothing. Seen under
        load (this process runs niced, and can be preempted in between), for about one channel in a few runs;
        a second advertisement makes that a second, independent chance. A viewer that wants none of the
        topic sees it unadvertised and advertised again."""
        if not self._fresh:
            return
        now = time.monotonic()
        for topic, since in list(self._fresh.items()):
            if now - since < READVERTISE_S:
                continue
            del self._fresh[topic]
            if self.watch.subscribed and topic not in self.watch.subscribed:
                self.sink.reopen(topic)
                self.readvertised += 1

    def stats(self) -> dict[str, Any]:
        return {"received": self.received, "undecodable": self.undecodable, "emitted": self.sink.count,
                "readvertised": self.readvertised,
                "subscribed_topics": sorted(self.watch.subscribed), "cpu_s": round(time.process_time() - self._cpu0, 3),
                **self.upstream}

    def close(self) -> None:
        self.server.stop()
        self.sink.close()


class LiveServer:
    """The launcher's handle on the live process: :meth:`start` (returns the port), :meth:`recorder`,
    :meth:`stop` (returns its figures). ``scenario`` is the parsed scenario mapping (picklable)."""

    def __init__(self, run_id: str, scenario: dict[str, Any], source: str, options: LiveOptions):
        self.run_id = run_id
        self.options = options
        self._args = _LiveArgs(run_id, scenario, source, options, os.getpid())
        self._feed_reader, self.feed = _SPAWN.Pipe(duplex=False)
        self._control, self._child_control = _SPAWN.Pipe(duplex=True)
        self.process: multiprocessing.process.BaseProcess | None = None
        self.port: int | None = None

    @property
    def url(self) -> str:
        return f"ws://{self.options.host}:{self.port}"

    def start(self, timeout: float = 120.0) -> int:
        """Spawn the live process and wait until its server listens; its port. Raises RuntimeError with the
        process's reason if it could not serve (e.g. the port is taken)."""
        with spawning():
            self.process = _SPAWN.Process(target=_live_main, args=(self._args, self._feed_reader, self._child_control),
                                          name="coloco-live", daemon=True)  # fmt: skip
            self.process.start()
        self._feed_reader.close()
        self._child_control.close()
        if not self._control.poll(timeout):
            self.stop()
            raise RuntimeError(f"the live view did not start within {timeout:g} s")
        try:
            kind, value = self._control.recv()
        except EOFError:
            self.stop()
            raise RuntimeError(f"the live view process exited ({self.process.exitcode})") from None
        if kind != "ready":
            self.stop()
            raise RuntimeError(str(value))
        self.port = int(value)
        return self.port

    def recorder(self, inner: Any) -> Any:
        """A recorder spec (or, given a recorder, a recorder) that logs through ``inner`` and feeds this view."""
        kwargs = {"inner": inner, "feed": self.feed, "period": self.options.period, "queue": self.options.queue}
        if isinstance(inner, RecorderSpec):
            return RecorderSpec("coloco.deploy.foxglove.feed:LiveFeed", kwargs)
        return LiveFeed(**kwargs)

    def stop(self, failure: dict[str, Any] | None = None, timeout: float = 5.0) -> dict[str, Any]:
        """Show ``failure`` (the run's, if any), stop the process and reap it; the figures it reported
        (empty if it could not)."""
        stats: dict[str, Any] = {}
        proc = self.process
        if proc is not None and proc.is_alive():
            with contextlib.suppress(OSError, EOFError, BrokenPipeError):
                self._control.send(("stop", failure))
                if self._control.poll(timeout):
                    kind, value = self._control.recv()
                    if kind == "stats":
                        stats = dict(value)
        if proc is not None:
            proc.join(timeout)
            if proc.is_alive():
                proc.terminate()
                proc.join(2.0)
            if proc.is_alive():
                proc.kill()
                proc.join()
        for conn in (self._control, self.feed):
            conn.close()
        return stats
