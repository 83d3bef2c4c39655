# SPDX-License-Identifier: Apache-2.0
"""Roles served from other hosts: how ``coloco serve ROLE --connect EP --run RUN_ID`` learns what to run.

The launcher (``coloco launch … --listen EP --remote ROLE``) knows the scenario, the network profile and
the timeouts; the role host knows only the hub's address, the run id and the role's name. Over the run's
own Zenoh keys, with puts and subscriptions only (what deploy/multihost/hub-tls-acl.yaml allows):

- the role host puts ``coloco/<run_id>/_setup/request/<role>`` (empty) every half second;
- the launcher's :class:`SetupResponder` (on the hub session) answers on
  ``coloco/<run_id>/_setup/role/<role>`` with one msgpack map: the role's launch index, the parsed
  scenario mapping and its source name, the network profile (its ``to_dict()``), the seed included, and
  the run's timeouts; or ``{"error": …}`` for a role the run does not expect from elsewhere.

Every participant builds the same link model from the same profile (the model is pure), so the
remote role's fates, messages and delivery ticks are those of an all-local run.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Mapping
from typing import Any

import msgpack
import zenoh

from coloco.bus.zenoh_bus import Timeouts

SETUP = "_setup/"
REQUEST = f"{SETUP}request/"
REPLY = f"{SETUP}role/"
_ASK_EVERY_S = 0.5


def role_setup(index: int, scenario: Mapping[str, Any], source: str, profile: Mapping[str, Any],
               timeouts: Timeouts) -> dict[str, Any]:  # fmt: skip
    """What a role host needs to serve launch index ``index`` (all msgpack-native values)."""
    return {"index": index, "scenario": dict(scenario), "source": source, "profile": dict(profile),
            "timeouts": dataclasses.asdict(timeouts)}


class SetupResponder:
    """Answers the role hosts' setup requests of run ``run_id`` on the hub ``session`` until :meth:`close`.
    ``setups``: role name → :func:`role_setup`."""

    def __init__(self, session: zenoh.Session, run_id: str, setups: Mapping[str, Mapping[str, Any]]):
        self.session = session
        self.prefix = f"coloco/{run_id}/"
        self.setups = {name: msgpack.packb(dict(s), use_bin_type=True) for name, s in setups.items()}
        self.asked: dict[str, int] = {}  # role name → requests seen
        self._lock = threading.Lock()
        self._sub = session.declare_subscriber(self.prefix + REQUEST + "**", self._on_request,
                                               allowed_origin=zenoh.Locality.REMOTE)  # fmt: skip

    def _on_request(self, sample: zenoh.Sample) -> None:
        name = str(sample.key_expr)[len(self.prefix + REQUEST):]
        with self._lock:
            self.asked[name] = self.asked.get(name, 0) + 1
        reply = self.setups.get(name)
        if reply is None:
            expected = ", ".join(sorted(self.setups)) or "none"
            reply = msgpack.packb({"error": f"this run expects no role {name!r} from another host "
                                            f"(remote roles: {expected})"})  # fmt: skip
        self.session.put(self.prefix + REPLY + name, reply, congestion_control=zenoh.CongestionControl.BLOCK)

    def close(self) -> None:
        self._sub.undeclare()


class SetupError(Exception):
    """No setup could be had (no launcher answered, or it refused the role); the message says why."""


def request_setup(session: zenoh.Session, run_id: str, role: str, timeout_s: float) -> dict[str, Any]:
    """Ask the launcher of ``run_id`` (through ``session``, connected to its hub) for ``role``'s setup."""
    prefix = f"coloco/{run_id}/"
    got: list[bytes] = []
    arrived = threading.Event()

    def on_reply(sample: zenoh.Sample) -> None:
        got.append(sample.payload.to_bytes())
        arrived.set()

    sub = session.declare_subscriber(prefix + REPLY + role, on_reply)
    try:
        deadline = time.monotonic() + timeout_s
        while not arrived.is_set():
            left = deadline - time.monotonic()
            if left <= 0:
                raise SetupError(f"no launcher of run {run_id!r} answered within {timeout_s:g} s")
            session.put(prefix + REQUEST + role, b"", congestion_control=zenoh.CongestionControl.BLOCK)
            arrived.wait(min(_ASK_EVERY_S, left))
    finally:
        sub.undeclare()
    try:
        setup = msgpack.unpackb(got[0], raw=False)
    except Exception as exc:  # msgpack raises several unrelated types
        raise SetupError(f"the launcher's answer is not msgpack ({type(exc).__name__})") from None
    if not isinstance(setup, dict):
        raise SetupError("the launcher's answer is not a mapping")
    if "error" in setup:
        raise SetupError(str(setup["error"]))
    return setup
