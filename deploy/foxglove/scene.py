# SPDX-License-Identifier: Apache-2.0
"""The scene builder: one decoded message of a run in, the Foxglove messages it shows out.

:class:`SceneBuilder` keeps the little state a scene needs (each robot's last configuration, the
COM paths, the current domain, fall and fallback flags, link counters) and turns each logged
message — given as ``(key, tick, message, sender, deliveries)``, or as the envelope a recorder gets
(:meth:`SceneBuilder.on_envelope`) — into :class:`Emission` s, in non-decreasing time. It reads no
file and opens no socket, so the same class serves a finished log
(:mod:`~coloco.deploy.foxglove.log_source`) and, later, a live run fed message by message.

Topics (docs/LOGS.md has the full table): ``/tf`` (``foxglove.FrameTransforms``); ``/scene/*``
(``foxglove.SceneUpdate``: terrain, footholds, targets, robots, bars, com, plan, support, cop);
``/events`` (``foxglove.Log``); numeric JSON series ``/agent/<i>/outputs``, ``/agent/<i>/torques``,
``/bars/forces``, ``/planner/<role>``, ``/links/<from>_to_<to>/<key>``.
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
from foxglove import messages as fm

from coloco.bus.envelope import DecodeError, Envelope
from coloco.bus.messages import Message, decode_message
from coloco.bus.protocol import (
    AgentDiagnostics,
    FullState,
    FullTruth,
    PlanMessage,
    PlannerEvent,
    TorqueCommand,
    WorldStatus,
    WorldTruth,
)
from coloco.deploy.foxglove import series
from coloco.deploy.foxglove import world_scene as ws
from coloco.deploy.foxglove.primitives import NS_PER_TICK, Array, timestamp
from coloco.deploy.foxglove.robot_scene import RobotBody
from coloco.deploy.foxglove.setup import SceneSetup

TF_TOPIC = "/tf"
EVENTS_TOPIC = "/events"
#: Scene topics published once (and again on request, for viewers that join late).
STATIC_TOPICS = ("/scene/terrain", "/scene/footholds", "/scene/targets", "/scene/robots")
#: The COM paths are re-sent every this many scene frames (each message holds the whole path).
PATH_EVERY = 10
_LEVEL = fm.LogLevel


class Emission(NamedTuple):
    """One Foxglove message: ``topic``, ``log_time`` (simulated ns), and either a ``foxglove.messages``
    value or a JSON dict described by ``schema``."""

    topic: str
    log_time: int
    message: Any
    schema: series.SeriesSchema | None = None


def _tag(role: str) -> str:
    return role.replace("/", "")


def link_topic(sender: str, receiver: str, key: str) -> str:
    """Topic of the fates on one link, e.g. ``/links/agent1_to_supervisor/com/agent/1``."""
    return f"/links/{_tag(sender)}_to_{_tag(receiver)}/{key}"


class SceneBuilder:
    """Foxglove messages of one run (see the module docstring); ``setup`` from
    :func:`~coloco.deploy.foxglove.setup.setup_from_scenario`."""

    def __init__(self, setup: SceneSetup):
        self.setup = setup
        n = setup.n_agents
        self._q: dict[int, Array] = {}
        self._paths: list[list[Array]] = [[] for _ in range(n)]
        self._domain = [0] * n
        self._fallen = [False] * n
        self._fallback: list[int | None] = [None] * n  # first tick of the current fallback streak
        self._cops: dict[int, Array] = {}  # full order: each agent's last COP of its QP contact forces (world, m)
        self._links: dict[tuple[str, str, str], list[int]] = {}  # (src, dst, key) -> [sent, dropped]
        self._pending: list[tuple[int, int, Emission]] = []
        self._order = itertools.count()
        self._joints = setup.robot.description.joint_names if setup.robot else ()
        self._frames = 0
        self._last_sample: dict[str, int] = {}  # series topic -> tick of its last sample
        self._fk: dict[int, dict[str, Array]] = {}  # agent -> link frame positions of its last q (one FK per q)
        self._sample_seen = -1  # the gait sample index _domains last looked at

    # -- what is always there -------------------------------------------------------------------
    def static(self, tick: int = 0) -> list[Emission]:
        """Terrain, footholds, targets and robot bodies (frame-locked), stamped ``tick``."""
        s, t = self.setup, tick * NS_PER_TICK
        out = []
        if s.levels:
            out.append(self._scene("/scene/terrain", t, [ws.terrain_entity(s.levels, s.terrain_y)]))
        gaits = s.team.agents
        out.append(self._scene("/scene/footholds", t, [ws.footholds_entity(i + 1, g, s.ground)
                                                       for i, g in enumerate(gaits)]))
        out.append(self._scene("/scene/targets", t, [ws.target_entity(i + 1, g.target, s.ground)
                                                     for i, g in enumerate(gaits)]))
        if s.robot is not None:
            out.append(self._scene("/scene/robots", t, [e for i in range(s.n_agents)
                                                        for e in s.robot.entities(i + 1)]))
        return out

    # -- one message ----------------------------------------------------------------------------
    def on_message(self, key: str, tick: int, message: Message, sender: str = "",
                   deliveries: Mapping[str, list[int]] | None = None) -> list[Emission]:
        """The Foxglove messages ``message`` (sent on ``key`` at ``tick`` by ``sender``) shows, preceded by
        any held back until now (plan arrivals); ``deliveries`` = receiver → delivery ticks ([] = dropped)."""
        out = self.release(tick)
        out += self._domains(tick)
        handler = _HANDLERS.get(type(message))
        if handler is not None:
            out += handler(self, key, tick, message)
        if deliveries is not None:
            out += self._fates(key, tick, sender, deliveries, message)
        return out

    def on_envelope(self, envelope: Envelope, deliveries: Mapping[str, list[int]] | None = None) -> list[Emission]:
        """:meth:`on_message` for a message as a recorder sees it (the envelope and its fates); a body that
        does not decode shows nothing (but still releases what is due)."""
        try:
            message = decode_message(envelope)
        except DecodeError:
            return self.release(envelope.tick)
        return self.on_message(envelope.key, envelope.tick, message, envelope.sender, deliveries)

    def on_fates(self, key: str, tick: int, sender: str, deliveries: Mapping[str, list[int]]) -> list[Emission]:
        """A message known only by its fates (the live view's feed forwards most per-tick messages so):
        the link counters and series, and anything due by ``tick``; never a plan (plans come whole)."""
        return [*self.release(tick), *self._domains(tick), *self._fates(key, tick, sender, deliveries, None)]

    def on_event(self, tick: int, kind: str, detail: Mapping[str, Any]) -> list[Emission]:
        """A run event of the log (``_coloco/events``: start, end, role failure, …) as a log message."""
        level = _LEVEL.Error if kind in ("failure", "error", "kill") else _LEVEL.Info
        text = " ".join(f"{k}={v}" for k, v in sorted(detail.items()))
        return [*self.release(tick), self._log(tick, level, "run", f"{kind}: {text}".rstrip(": "))]

    def release(self, tick: int) -> list[Emission]:
        """Emissions held for a later time (a plan's arrival), up to and including ``tick``."""
        out = []
        while self._pending and self._pending[0][0] <= tick * NS_PER_TICK:
            out.append(heapq.heappop(self._pending)[2])
        return out

    def finish(self) -> list[Emission]:
        """Everything still held back (the end of the run)."""
        out = [e for _, _, e in sorted(self._pending)]
        self._pending.clear()
        return out

    # -- handlers -------------------------------------------------------------------------------
    def _full_state(self, key: str, tick: int, m: FullState) -> list[Emission]:
        self._q[m.agent] = np.asarray(m.q, float)
        self._fk.pop(m.agent, None)
        robot = self.setup.robot
        if robot is None or tick % self.setup.scene_period:
            return []
        tfs = fm.FrameTransforms(transforms=robot.transforms(m.agent, tick, m.q))
        return [self._emit(TF_TOPIC, tick * NS_PER_TICK, tfs)]

    def _full_truth(self, key: str, tick: int, m: FullTruth) -> list[Emission]:
        s, n, out = self.setup, self.setup.n_agents, []
        coms = np.asarray(m.com, float).reshape(n, 3)
        for i, fallen in enumerate(np.asarray(m.fallen) > 0.5):
            if fallen and not self._fallen[i]:
                out.append(self._log(tick, _LEVEL.Error, "world", f"agent {i + 1} fell at t = {m.t:.3f} s"))
            self._fallen[i] = bool(fallen)
        forces = np.asarray(m.bar_forces, float).reshape(-1, 2, 3)
        magnitudes = np.linalg.norm(forces, axis=2).mean(axis=1) if len(forces) else np.zeros(0)
        if len(magnitudes) and self._due("/bars/forces", tick):
            out.append(self._series("/bars/forces", tick, series.bars(len(magnitudes)),
                                    series.numbers((f"bar_{k + 1}", f) for k, f in enumerate(magnitudes))))
        if tick % s.scene_period:
            return out
        out += self._coms(tick, coms)
        robot = s.robot
        if robot is not None and s.bars and len(self._q) == n:
            ees = [self._link_frames(i + 1)[robot.description.ee_frame] for i in range(n)]
            bars = [ws.bar_entity(k, tick, np.array([ees[a], ees[b]]), float(magnitudes[k]) if k < len(magnitudes)
                                  else 0.0, s.bar_full_scale) for k, (a, b) in enumerate(s.edges)]
            out.append(self._scene("/scene/bars", tick * NS_PER_TICK, bars))
        if self._cops:
            out.append(self._scene("/scene/cop", tick * NS_PER_TICK, [ws.cop_entity(a, tick, c)
                                                                     for a, c in sorted(self._cops.items())]))
        return out

    def _world_truth(self, key: str, tick: int, m: WorldTruth) -> list[Emission]:
        s, n, out = self.setup, self.setup.n_agents, []
        r = np.asarray(m.x, float)[: 2 * n].reshape(n, 2)
        lam = np.asarray(m.multipliers, float)
        heads, tails = [a for a, _ in s.edges], [b for _, b in s.edges]
        forces = np.abs(lam) * np.linalg.norm(r[heads] - r[tails], axis=1) if len(lam) else np.zeros(0)
        if len(forces) and self._due("/bars/forces", tick):
            out.append(self._series("/bars/forces", tick, series.bars(len(forces)),
                                    series.numbers((f"bar_{k + 1}", f) for k, f in enumerate(forces))))
        if tick % s.scene_period:
            return out
        coms = np.column_stack([r, [s.ground(x) + s.com_height for x in r[:, 0]]])
        out += self._coms(tick, coms)
        cops = np.asarray(m.cops, float).reshape(n, 2)
        out.append(self._scene("/scene/cop", tick * NS_PER_TICK, [
            ws.cop_entity(i + 1, tick, np.array([x, y, s.ground(x) + 0.005])) for i, (x, y) in enumerate(cops)]))
        if s.bars and len(forces):
            bars = [ws.bar_entity(k, tick, coms[[a, b]], float(forces[k]), s.bar_full_scale)
                    for k, (a, b) in enumerate(s.edges)]
            out.append(self._scene("/scene/bars", tick * NS_PER_TICK, bars))
        return out

    def _diagnostics(self, key: str, tick: int, m: AgentDiagnostics) -> list[Emission]:
        out, i = [], m.agent - 1
        if m.fallback and self._fallback[i] is None:
            self._fallback[i] = tick
            out.append(self._log(tick, _LEVEL.Warning, f"agent/{m.agent}",
                                 f"QP fallback from tick {tick} (PIQP status {m.status})"))
        elif not m.fallback and self._fallback[i] is not None:
            out.append(self._log(tick, _LEVEL.Info, f"agent/{m.agent}",
                                 f"QP solved again after {tick - self._fallback[i]} fallback ticks"))
            self._fallback[i] = None
        robot = self.setup.robot
        if robot is not None and tick % self.setup.scene_period == 0 and m.agent in self._q:
            cop = _contact_cop(robot, self._link_frames(m.agent), m.forces)
            if cop is None:
                self._cops.pop(m.agent, None)
            else:
                self._cops[m.agent] = cop
        if self._due(f"/agent/{m.agent}/outputs", tick):
            y = np.zeros(3)
            y[: min(3, len(m.y))] = np.asarray(m.y, float)[:3]
            out.append(self._series(f"/agent/{m.agent}/outputs", tick, series.OUTPUTS, {
                "y_x": float(y[0]), "y_y": float(y[1]), "y_z": float(y[2]), "delta_norm": m.delta_norm,
                "fallback": float(m.fallback), "domain": float(m.domain), "iterations": float(m.iterations),
                "status": m.status}))
        return out

    def _torques(self, key: str, tick: int, m: TorqueCommand) -> list[Emission]:
        if len(m.tau) != len(self._joints) or not self._due(f"/agent/{m.agent}/torques", tick):
            return []
        schema = series.torques(self._joints)
        return [self._series(f"/agent/{m.agent}/torques", tick, schema, series.numbers(zip(self._joints, m.tau,
                                                                                             strict=True)))]

    def _plan(self, key: str, tick: int, m: PlanMessage) -> list[Emission]:
        s, n = self.setup, m.n_agents
        states, cops = np.asarray(m.states, float), np.asarray(m.cops, float)
        if n != s.n_agents or states.shape[1:] != (4 * n,) or cops.shape[1:] != (2 * n,):
            return [self._log(tick, _LEVEL.Warning, m.planner, f"plan of sample {m.sample} does not fit the team")]
        entities = [ws.plan_entity(i + 1, tick, states[:, 2 * i: 2 * i + 2], cops[:, 2 * i: 2 * i + 2], s.com_height,
                                   s.ground) for i in range(n)]
        text = (f"{m.planner} planned sample {m.sample} ({len(cops)} COPs per agent; oldest state "
                f"{m.state_age_ms:.0f} ms old)")
        return [self._scene(f"/scene/plan/{_tag(m.planner)}", tick * NS_PER_TICK, entities),
                self._log(tick, _LEVEL.Info, m.planner, text)]

    def _planner_event(self, key: str, tick: int, m: PlannerEvent) -> list[Emission]:
        out = [self._series(f"/planner/{_tag(m.planner)}", tick, series.PLANNER, {
            "sample": float(m.sample), "solved": float(m.status == "solved"), "event_ms": m.event_ms,
            "solve_ms": m.solve_ms, "state_age_ms": m.state_age_ms, "status": m.status})]
        if m.status != "solved":
            out.append(self._log(tick, _LEVEL.Error, m.planner, f"MPC event at sample {m.sample} failed: {m.status}"))
        return out

    def _status(self, key: str, tick: int, m: WorldStatus) -> list[Emission]:
        level = _LEVEL.Info if m.outcome == "completed" else _LEVEL.Error
        return [self._log(tick, level, "world", f"run ended at tick {m.tick}: {m.outcome}")]

    # -- shared pieces --------------------------------------------------------------------------
    def _coms(self, tick: int, coms: Array) -> list[Emission]:
        """COM spheres every scene frame; the paths (growing lines) every ``PATH_EVERY`` frames."""
        for i, c in enumerate(coms):
            self._paths[i].append(np.asarray(c, float))
        spheres = [ws.com_entity(i + 1, tick, c) for i, c in enumerate(coms)]
        out = [self._scene("/scene/com", tick * NS_PER_TICK, spheres)]
        self._frames += 1
        if self._frames % PATH_EVERY == 1 or PATH_EVERY == 1:
            out.append(self._scene("/scene/com_path", tick * NS_PER_TICK, [
                ws.path_entity(i + 1, tick, path) for i, path in enumerate(self._paths)]))
        return out

    def _link_frames(self, agent: int) -> dict[str, Array]:
        """World positions of agent ``agent``'s link frames in its last configuration (m), computed once per state."""
        frames = self._fk.get(agent)
        if frames is None:
            assert self.setup.robot is not None
            frames = self._fk[agent] = self.setup.robot.frame_positions(self._q[agent])
        return frames

    def _domains(self, tick: int) -> list[Emission]:
        """Support polygons when a domain starts (the gait's schedule, per agent)."""
        s = self.setup
        k = tick // s.sample_ticks
        if k == self._sample_seen:  # domains start on sample boundaries: nothing new within a sample
            return []
        self._sample_seen = k
        out = []
        entities = []
        for i, gait in enumerate(s.team.agents):
            d = gait.schedule.domain(k)
            if d == self._domain[i]:
                continue
            self._domain[i] = d
            vertices, active = gait.support(d)
            entities.append(ws.support_entity(i + 1, tick, vertices, active, s.ground))
        if entities:
            out.append(self._scene("/scene/support", tick * NS_PER_TICK, entities))
            d = self._domain[0]
            out.append(self._log(tick, _LEVEL.Info, "gait", f"domain {d} ({s.team.agents[0].schedule.kind(d)}) "
                                                            f"starts at t = {tick / 1000:.3f} s"))
        return out

    def _fates(self, key: str, tick: int, sender: str, deliveries: Mapping[str, list[int]],
               message: Message | None) -> list[Emission]:
        out = []
        for receiver, ticks in sorted(deliveries.items()):
            counts = self._links.setdefault((sender, receiver, key), [0, 0])
            counts[0] += 1
            counts[1] += not ticks
            if isinstance(message, PlanMessage):  # plan arrivals: held until they happen
                if ticks:
                    arrival = min(ticks)
                    self._hold(self._log(arrival, _LEVEL.Info, receiver, f"plan of sample {message.sample} from "
                                         f"{sender} arrived after {arrival - tick} ms"))
                else:
                    out.append(self._log(tick, _LEVEL.Warning, receiver,
                                         f"plan of sample {message.sample} from {sender} was lost"))
            topic = link_topic(sender, receiver, key)
            if not self._due(topic, tick):
                continue
            body: dict[str, Any] = {"key": key, "sent_tick": float(tick), "dropped": float(not ticks),
                                    "copies": float(len(ticks)), "sent_total": float(counts[0]),
                                    "dropped_total": float(counts[1])}
            if ticks:
                body["delay_ms"] = float(min(ticks) - tick)
            out.append(self._series(topic, tick, series.LINK, body))
        return out

    def _due(self, topic: str, tick: int) -> bool:
        """True if series ``topic`` takes a sample at ``tick``: at most one per ``series_period`` ticks
        (sparse series, such as a plan link's, keep every sample)."""
        last = self._last_sample.get(topic)
        if last is not None and tick - last < self.setup.series_period:
            return False
        self._last_sample[topic] = tick
        return True

    def _hold(self, e: Emission) -> None:
        heapq.heappush(self._pending, (e.log_time, next(self._order), e))

    def _emit(self, topic: str, log_time: int, message: Any, schema: series.SeriesSchema | None = None) -> Emission:
        return Emission(topic, log_time, message, schema)

    def _scene(self, topic: str, log_time: int, entities: list[fm.SceneEntity]) -> Emission:
        return self._emit(topic, log_time, fm.SceneUpdate(entities=entities))

    def _series(self, topic: str, tick: int, schema: series.SeriesSchema, body: dict[str, Any]) -> Emission:
        return self._emit(topic, tick * NS_PER_TICK, {"t": tick / 1000, **body}, schema)

    def _log(self, tick: int, level: fm.LogLevel, name: str, text: str) -> Emission:
        return self._emit(EVENTS_TOPIC, tick * NS_PER_TICK, fm.Log(timestamp=timestamp(tick), level=level,
                                                                    message=text, name=name))


def _contact_cop(robot: RobotBody, frames: Mapping[str, Array], forces: Array) -> Array | None:
    """The centre of pressure (3,) of the QP's foot forces (4 × xyz, N) at the contact points of the link
    frames ``frames`` (world, m): the normal-force-weighted mean; None when the feet carry less than 1 N."""
    fz = np.asarray(forces, float).reshape(4, 3)[:, 2]
    if fz.sum() < 1.0:
        return None
    points = np.array([robot.description.contact_point(frames[f]) for f in robot.description.foot_frames])
    return (fz[:, None] * points).sum(axis=0) / fz.sum()


_HANDLERS = {
    FullState: SceneBuilder._full_state,
    FullTruth: SceneBuilder._full_truth,
    WorldTruth: SceneBuilder._world_truth,
    AgentDiagnostics: SceneBuilder._diagnostics,
    TorqueCommand: SceneBuilder._torques,
    PlanMessage: SceneBuilder._plan,
    PlannerEvent: SceneBuilder._planner_event,
    WorldStatus: SceneBuilder._status,
}
