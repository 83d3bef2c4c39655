# SPDX-License-Identifier: Apache-2.0
"""One run of a sweep, as executed by a worker: write its inputs, launch it, add the sweep's metrics.

The run folder ``runs/<key>/`` holds ``scenario.yaml`` and ``net.yaml`` (the resolved inputs, so
``coloco launch runs/<key>/scenario.yaml --net runs/<key>/net.yaml`` repeats it), what
:func:`~coloco.deploy.launch.launch` writes (``log.mcap``, ``summary.json``, ``trajectory.csv``)
and, on failure, ``error.txt``. The summary gets a ``sweep`` section (key, label, seed, axes,
commit, arrival time, COM tracking RMS) written last: a run is finished iff its ``summary.json``
has a ``sweep`` section with its key.
"""

from __future__ import annotations

import contextlib
import functools
import json
import time
import traceback
from pathlib import Path
from typing import Any

import yaml

from coloco.bus.mcap_log import collect_metadata
from coloco.deploy.launch import LaunchOptions, launch
from coloco.deploy.scenario import load_scenario
from coloco.deploy.sweep_metrics import run_metrics
from coloco.deploy.sweep_spec import RunSpec
from coloco.deploy.trajectory import write_summary

SUMMARY = "summary.json"
ERROR = "error.txt"


@functools.cache
def code_commit() -> str:
    """The git commit of the coloco checkout (``+dirty`` if modified) when this process first asks:
    in a worker, right after it imported the code it runs (a checkout that moves on during a sweep
    shows up as different commits in the results, not as a wrong one)."""
    meta = collect_metadata("commit")
    return meta["git_commit"] + ("+dirty" if meta["git_dirty"] == "true" else "")


def finished_summary(spec: RunSpec) -> dict[str, Any] | None:
    """The summary of a finished run of ``spec`` in its folder, or None (absent, unreadable, other key)."""
    try:
        summary = json.loads((Path(spec.run_dir) / SUMMARY).read_text())
    except (OSError, ValueError):
        return None
    sweep = summary.get("sweep") if isinstance(summary, dict) else None
    return summary if isinstance(sweep, dict) and sweep.get("key") == spec.key else None


def execute_run(spec: RunSpec) -> dict[str, Any]:
    """Run ``spec``; never raises. Returns ``{key, status: ok|error, summary | error, wall_s}``."""
    wall0 = time.perf_counter()
    code_commit()  # before anything else: the commit of the code this process imported
    if spec.error is not None:
        return {"key": spec.key, "status": "error", "error": spec.error, "wall_s": 0.0}
    run_dir = Path(spec.run_dir)
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        for stale in (SUMMARY, ERROR):
            (run_dir / stale).unlink(missing_ok=True)
        scenario_path, net_path = run_dir / "scenario.yaml", run_dir / "net.yaml"
        scenario_path.write_text(yaml.safe_dump(spec.scenario, sort_keys=False))
        net_path.write_text(yaml.safe_dump(spec.profile, sort_keys=False))
        options = LaunchOptions(transport=spec.transport, out=run_dir, net=net_path, plots=spec.plots)
        summary, _ = launch(scenario_path, options)
        if summary.get("interrupted"):  # a terminal's Ctrl-C reached this worker too: not a result to keep
            return {"key": spec.key, "status": "error", "error": summary["failure"]["reason"],
                    "wall_s": time.perf_counter() - wall0}  # fmt: skip
        scenario = load_scenario(scenario_path)
        summary["sweep"] = {
            "key": spec.key,
            "label": spec.label,
            "point": spec.point.label,
            "axes": spec.point.labels(),
            "seed": spec.seed,
            "scenario_file": spec.scenario_file,
            "commit": code_commit(),
            **run_metrics(scenario, run_dir / "trajectory.csv", summary),
            "wall_s": time.perf_counter() - wall0,
        }
        if not spec.keep_logs:
            (run_dir / "log.mcap").unlink(missing_ok=True)
        if not spec.keep_trajectories:
            (run_dir / "trajectory.csv").unlink(missing_ok=True)
        write_summary(run_dir / SUMMARY, summary)
        return {"key": spec.key, "status": "ok", "summary": summary, "wall_s": time.perf_counter() - wall0}
    except Exception as exc:  # a failing run is a result of the sweep, not the end of it
        error = f"{type(exc).__name__}: {exc}".splitlines()[0]
        with contextlib.suppress(OSError):
            (run_dir / ERROR).write_text(traceback.format_exc())
        return {"key": spec.key, "status": "error", "error": error, "wall_s": time.perf_counter() - wall0}
