# SPDX-License-Identifier: Apache-2.0
"""The one place that builds Zenoh configurations and opens sessions: closed by default.

A run has one *hub* session in router mode (in the launcher process, which also runs the lockstep
conductor) listening on ``tcp/127.0.0.1:<port>``. When every role runs on this host (the default),
the role processes form a *mesh*: each opens a *peer* session listening on its own
``tcp/127.0.0.1:<port>`` (picked by the launcher) and connecting to the hub and to every other role,
so a message takes one hop to its receivers instead of two through the hub (a third fewer context
switches per tick, docs/BENCHMARKS.md). Otherwise (roles on other hosts, ``mesh=False``) the run is
a star: every role opens a *client* session connected to the hub and listens on nothing.

Multicast and gossip scouting are off, so no session discovers or is discovered by anything it was
not told about; shared memory is off, so no ``/dev/shm`` files are left behind. Multi-host use is a
change of :class:`ZenohEndpoints` (listen on a routable address, connect to remote routers), not of
code.

Every key set here differs from Zenoh's default or pins one we rely on; each is explained where
it is set (and in docs/PROTOCOL.md).
"""

from __future__ import annotations

import json
import socket
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import zenoh

#: Loopback host every default endpoint binds to.
LOOPBACK = "127.0.0.1"


@dataclass(frozen=True)
class ZenohEndpoints:
    """Where the hub listens and what sessions connect to.

    Attributes:
        hub_listen: endpoints the hub (router) listens on, e.g. ``("tcp/127.0.0.1:7447",)``;
            empty = pick a free loopback port when the hub opens.
        hub_connect: endpoints the hub itself connects to (other routers, multi-host); default none.
        overrides: extra config keys set last on every session, key path → JSON-serialisable
            value, e.g. ``{"transport/link/tx/lease": 5000}``.
        low_latency: use Zenoh's low-latency unicast transport (≈ 25 % less lockstep time per
            tick measured here) at the price of QoS and fragmentation: every payload must then fit
            one batch (< 64 KiB), or it never arrives and the barrier reports it missing.
        hub_overrides: keys set after ``overrides`` on the hub only (e.g. its TLS certificate, ACL).
        client_overrides: keys set after ``overrides`` on every role session only (e.g. the CA to trust).
        client_connect: endpoints role sessions connect to; empty = the hub's listen endpoints
            (:func:`client_endpoints`). Set it when roles reach the hub by another address (other hosts).
        mesh: local role processes connect to each other directly (peer sessions on loopback ports the
            launcher picks) besides the hub; see :meth:`meshed` for when it applies.
    """

    hub_listen: tuple[str, ...] = ()
    hub_connect: tuple[str, ...] = ()
    overrides: Mapping[str, Any] = field(default_factory=dict)
    low_latency: bool = False
    hub_overrides: Mapping[str, Any] = field(default_factory=dict)
    client_overrides: Mapping[str, Any] = field(default_factory=dict)
    client_connect: tuple[str, ...] = ()
    mesh: bool = True

    def session_overrides(self) -> dict[str, Any]:
        """The keys every session of the run (hub and clients) gets on top of the closed defaults."""
        out: dict[str, Any] = {}
        if self.low_latency:
            # Both default false/true: the low-latency transport skips batching and priority queues;
            # Zenoh requires QoS off for it, on both ends of every link.
            out["transport/unicast/lowlatency"] = True
            out["transport/unicast/qos/enabled"] = False
        out.update(self.overrides)
        return out

    def meshed(self, remote_roles: bool) -> bool:
        """Whether a run's role processes form a mesh: ``mesh`` is on, every role runs on this host, and no
        multi-host setting is given (other routers, another address for the hub, the hub's or the roles' own
        keys: TLS, access control). Otherwise the run is a star, so that the hub sees every message."""
        return (self.mesh and not remote_roles and not self.hub_connect and not self.client_connect
                and not self.hub_overrides and not self.client_overrides)  # fmt: skip

    def hub_session_overrides(self) -> dict[str, Any]:
        """The keys the hub gets on top of the closed defaults: the shared ones, then its own."""
        return {**self.session_overrides(), **self.hub_overrides}

    def client_session_overrides(self) -> dict[str, Any]:
        """The keys every role session gets on top of the closed defaults: the shared ones, then its own."""
        return {**self.session_overrides(), **self.client_overrides}

    def role_connect(self, hub_listen: tuple[str, ...]) -> tuple[str, ...]:
        """Where role sessions connect, given the endpoints the hub listens on."""
        return self.client_connect or client_endpoints(hub_listen)


def free_tcp_port(host: str = LOOPBACK) -> int:
    """A TCP port free on ``host`` right now (bound then released; the caller retries on a race)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def loopback_endpoint(port: int) -> str:
    return f"tcp/{LOOPBACK}:{port}"


def _insert(config: zenoh.Config, key: str, value: Any) -> None:
    config.insert_json5(key, json.dumps(value))


def _closed_base(mode: str) -> zenoh.Config:
    config = zenoh.Config()
    # Star topology: the hub routes, roles are clients (peers that do not listen get no routed traffic).
    _insert(config, "mode", mode)
    # Default true: UDP multicast discovery on 224.0.0.224:7446 would announce and find sessions
    # on the LAN. Closed: a session talks only to the endpoints it is given.
    _insert(config, "scouting/multicast/enabled", False)
    # Default true: peers/routers forward each other's locators; off so nothing is discovered
    # beyond the explicit endpoints (and it measurably lowers latency on loopback).
    _insert(config, "scouting/gossip/enabled", False)
    # Default true: shared-memory transport leaves a /dev/shm/*.zenoh file per process; our
    # payloads are small (≤ a few kB), so it buys nothing.
    _insert(config, "transport/shared_memory/enabled", False)
    # Default 10 s: a session whose peer stops answering (not a clean TCP close, e.g. a frozen
    # host) is declared dead after this lease, which also undeclares its liveliness tokens.
    _insert(config, "transport/link/tx/lease", 3000)
    return config


def hub_config(
    listen: tuple[str, ...], connect: tuple[str, ...] = (), overrides: Mapping[str, Any] | None = None
) -> zenoh.Config:
    """Router-mode config listening on ``listen`` (loopback by default), connecting to ``connect``."""
    config = _closed_base("router")
    # Default tcp/[::]:7447 (every interface): listen only where told.
    _insert(config, "listen/endpoints", list(listen))
    # Fail at open if the port is taken instead of retrying in the background.
    _insert(config, "listen/exit_on_failure", True)
    _insert(config, "connect/endpoints", list(connect))
    for key, value in (overrides or {}).items():
        _insert(config, key, value)
    return config


def client_config(connect: tuple[str, ...], overrides: Mapping[str, Any] | None = None) -> zenoh.Config:
    """Client-mode config: connects to the hub endpoint(s), listens on nothing."""
    if not connect:
        raise ValueError("a client session needs at least one connect endpoint")
    config = _closed_base("client")
    _insert(config, "connect/endpoints", list(connect))
    # A client listens on nothing (pinned: no port opened by a role process).
    _insert(config, "listen/endpoints", [])
    for key, value in (overrides or {}).items():
        _insert(config, key, value)
    return config


def peer_config(listen: str, connect: tuple[str, ...], overrides: Mapping[str, Any] | None = None) -> zenoh.Config:
    """Peer-mode config of a role in a mesh: listens on its own loopback endpoint ``listen``, connects to
    the hub and the other roles (``connect``)."""
    config = _closed_base("peer")
    _insert(config, "listen/endpoints", [listen])
    # Fail at open if the port was taken since the launcher picked it (the launcher names the role).
    _insert(config, "listen/exit_on_failure", True)
    _insert(config, "connect/endpoints", list(connect))
    # Pinned (a peer's default): a role started before another keeps retrying the connection to it in the
    # background; the launcher's start waits until every role reports all its peers connected.
    _insert(config, "connect/exit_on_failure", False)
    for key, value in (overrides or {}).items():
        _insert(config, key, value)
    return config


def mesh_endpoints(count: int) -> tuple[str, ...]:
    """``count`` distinct free loopback endpoints for the role sessions of a mesh."""
    ports: list[int] = []
    while len(ports) < count:
        port = free_tcp_port()
        if port not in ports:
            ports.append(port)
    return tuple(loopback_endpoint(p) for p in ports)


def wait_for_peers(session: zenoh.Session, count: int, timeout_s: float) -> None:
    """Return once ``session`` holds a connection to ``count`` peers; raise TimeoutError after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while True:
        connected = sum(1 for _ in session.info.peers_zid())
        if connected >= count:
            return
        if time.monotonic() > deadline:
            raise TimeoutError(f"connected to {connected} of the {count} other role processes after {timeout_s:g} s")
        time.sleep(0.005)


def open_session(config: zenoh.Config) -> zenoh.Session:
    """Open a session; the caller closes it (``session.close()``) before exiting."""
    return zenoh.open(config)


def open_hub(endpoints: ZenohEndpoints | None = None, attempts: int = 5) -> tuple[zenoh.Session, tuple[str, ...]]:
    """Open the hub session; returns it and the endpoints it listens on (for the clients).

    With no listen endpoint given, a free loopback port is picked (retried if another process
    takes it between the pick and the bind).
    """
    endpoints = endpoints or ZenohEndpoints()
    last: Exception | None = None
    for _ in range(attempts if not endpoints.hub_listen else 1):
        listen = endpoints.hub_listen or (loopback_endpoint(free_tcp_port()),)
        try:
            session = open_session(hub_config(listen, endpoints.hub_connect, endpoints.hub_session_overrides()))
        except zenoh.ZError as exc:
            last = exc
            continue
        return session, listen
    raise OSError(f"could not open the Zenoh hub on {endpoints.hub_listen or 'a free loopback port'}: {last}")


def client_endpoints(listen: tuple[str, ...]) -> tuple[str, ...]:
    """Endpoints a client uses to reach a hub listening on ``listen`` (wildcard hosts → loopback)."""
    out = []
    for ep in listen:
        proto, _, addr = ep.partition("/")
        host, _, port = addr.rpartition(":")
        if host in ("0.0.0.0", "[::]"):
            host = LOOPBACK
        out.append(f"{proto}/{host}:{port}")
    return tuple(out)
