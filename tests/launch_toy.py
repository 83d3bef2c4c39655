# SPDX-License-Identifier: Apache-2.0
"""A launcher for the tests that signal it: a long toy run; prints child PIDs, then the outcome."""

from __future__ import annotations

import json
import signal
import sys

from coloco.bus.zenoh_bus import Timeouts
from coloco.deploy.run.processes import LinksSpec, ProcessRun, RoleSpec

if __name__ == "__main__":
    # A shell that starts the test run in the background (`cmd &`) ignores SIGINT for it, and an ignored
    # SIGINT is inherited: restore Python's handler so that the test's Ctrl-C reaches this launcher.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    specs = [RoleSpec("toy_roles:make_world", {"finish_at": 10**9}), RoleSpec("toy_roles:make_agent", {"index": 1}),
             RoleSpec("toy_roles:make_sleeper", {"sleep_s": 0.002})]
    ticking: list[bool] = []

    def first_tick(ticks: int) -> None:
        """Say once, on stdout, that the run is ticking (the Ctrl-C test waits for it)."""
        if not ticking:
            ticking.append(True)
            print("ticking", flush=True)

    run = ProcessRun(sys.argv[1], specs, LinksSpec("toy_roles:ToyLinks"), max_ticks=10**9,
                     timeouts=Timeouts(startup_s=60, tick_s=30, shutdown_s=10, kill_grace_s=1), progress=first_tick)
    with run:
        run.start()
        print(json.dumps(sorted(run.pids.values())), flush=True)
        result = run.wait()
    print(json.dumps({"ok": result.ok, "failure": str(result.failure), "ticks": result.ticks}), flush=True)
