# SPDX-License-Identifier: Apache-2.0
"""Serve one launch index of a run from a separate process, as a role on another host would
(tests/test_isolation.py): ``python remote_role.py '<json>'`` with run_id, index, factory, kwargs,
links (a ``module:callable``) and roles (the role-side Zenoh file)."""

from __future__ import annotations

import json
import sys

from coloco.bus.zenoh_bus import Timeouts
from coloco.bus.zenoh_files import endpoints_from_files
from coloco.deploy.run.processes import LinksSpec, RoleSpec, serve_remote

if __name__ == "__main__":
    args = json.loads(sys.argv[1])
    endpoints = endpoints_from_files(roles=args["roles"])
    timeouts = Timeouts(startup_s=60.0, tick_s=30.0, shutdown_s=10.0, kill_grace_s=1.0)
    spec = RoleSpec(args["factory"], args.get("kwargs", {}))
    sys.exit(serve_remote(args["run_id"], args["index"], spec, LinksSpec(args["links"]), endpoints, timeouts))
