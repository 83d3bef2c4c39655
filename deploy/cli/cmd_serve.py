# SPDX-License-Identifier: Apache-2.0
"""``coloco serve ROLE --connect tcp/ADDR:PORT --run RUN_ID [--zenoh-config ROLES.yaml]``: serve one role of a
run that a launcher on another host started with ``--listen tcp/ADDR:PORT --remote ROLE``.

The role host needs no scenario or profile file: it asks the launcher for them over the run's keys
(:mod:`~coloco.deploy.run.remote`), builds the role, joins the run and serves it until the run ends.
Its Zenoh session is a client of the hub (bus/zenoh_config.py: multicast and gossip scouting off,
listening on nothing, connecting only to ``--connect``); ``--zenoh-config`` adds a roles file in Zenoh's
layout (deploy/multihost/roles-tls.yaml: TLS certificates), whose ``connect/endpoints`` ``--connect``
overrides.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "serve",
        help="serve one role of a run launched elsewhere (coloco launch --listen … --remote ROLE)",
        description="Join run RUN_ID as ROLE: connect to the launcher's hub, get the scenario and network profile "
        "from it, build the role and serve it in lockstep until the run ends. Exit status 0 if the run ended "
        "cleanly for this role, 1 if it failed or gave up, 2 on bad input or when no launcher answered.",
    )
    p.add_argument("role", help="role name, e.g. agent/2, supervisor, simhost")
    p.add_argument("--connect", default=None, metavar="ENDPOINT",
                   help="the hub's endpoint as this host reaches it, e.g. tcp/127.0.0.1:7447 (required unless "
                   "--zenoh-config names connect/endpoints)")
    p.add_argument("--run", required=True, metavar="RUN_ID", help="the run id the launcher printed")
    p.add_argument("--zenoh-config", type=Path, default=None, metavar="ROLES.yaml",
                   help="role-side Zenoh settings file (deploy/multihost/roles-*.yaml: TLS, …)")
    p.add_argument("--timeout", type=float, default=120.0, metavar="S",
                   help="how long to wait for the launcher to answer, s (default 120)")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from coloco.bus.profile_loader import parse_profile
    from coloco.bus.zenoh_bus import Timeouts
    from coloco.bus.zenoh_config import ZenohEndpoints, client_config, open_session
    from coloco.bus.zenoh_files import endpoints_from_files
    from coloco.deploy.run.processes import LinksSpec, RoleSpec, serve_remote
    from coloco.deploy.run.remote import SetupError
    from coloco.errors import ConfigError

    endpoints = endpoints_from_files(roles=args.zenoh_config) if args.zenoh_config else ZenohEndpoints()
    if args.connect:
        endpoints = dataclasses.replace(endpoints, client_connect=(args.connect,))
    if not endpoints.client_connect:
        raise ConfigError("coloco serve", "--connect", "where is the hub? give --connect tcp/ADDR:PORT")
    if args.timeout <= 0:
        raise ConfigError("coloco serve", "--timeout", "must be > 0")
    def connect() -> Any:
        return open_session(client_config(endpoints.client_connect, endpoints.client_session_overrides()))

    try:
        setup = _ask(connect, args.run, args.role, args.timeout)
    except SetupError as exc:
        print(f"coloco serve: {args.role}: {exc} at {', '.join(endpoints.client_connect)}", file=sys.stderr)
        return 2
    spec = RoleSpec("coloco.deploy.run.cosim:make_role", {"scenario": setup["scenario"], "source": setup["source"],
                                                           "name": args.role})  # fmt: skip
    links = LinksSpec("coloco.bus.links:ProfileLinks", {"profile": parse_profile(setup["profile"], "the launcher's")})
    timeouts = Timeouts(**setup["timeouts"])
    print(f"serving {args.role} of run {args.run} (launch index {setup['index']}) via "
          f"{', '.join(endpoints.client_connect)}", file=sys.stderr, flush=True)  # fmt: skip
    code = serve_remote(args.run, int(setup["index"]), spec, links, endpoints, timeouts)
    print(f"coloco serve: {args.role}: {'the run ended' if code == 0 else 'failed or gave up'}", file=sys.stderr)
    return code


def _ask(connect: Callable[[], Any], run_id: str, role: str, timeout_s: float) -> dict[str, Any]:
    """The role's setup from the launcher; the hub may not listen yet, so opening the session is retried."""
    from coloco.deploy.run.remote import SetupError, request_setup

    deadline = time.monotonic() + timeout_s
    while True:
        try:
            session = connect()
            break
        except Exception as exc:  # zenoh.ZError: nothing listens there (yet)
            if time.monotonic() >= deadline:
                raise SetupError(f"could not connect ({exc})".split("  at ")[0]) from None
            time.sleep(0.5)
    try:
        return request_setup(session, run_id, role, max(0.5, deadline - time.monotonic()))
    finally:
        session.close()
