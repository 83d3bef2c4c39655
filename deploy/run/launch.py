# SPDX-License-Identifier: Apache-2.0
"""Run a scenario as a co-simulation and write ``runs/<run_id>/``: the log, the summary, plots.

One function for both transports: ``transport="processes"`` (one OS process per role over
Zenoh, the launcher hosting the hub and the lockstep conductor) or ``"memory"`` (every role in
this process over the in-memory bus, same semantics). Either way every message goes to one
MCAP log, and the summary, trajectory and plots are rebuilt **from that log alone**.

A run stopped before its first tick (Ctrl-C while the processes start, a role that cannot be
built) still leaves a closed log holding the run's metadata, and a summary saying why.
"""

from __future__ import annotations

import datetime as _dt
import secrets
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml

from coloco.bus.links import IDEAL, ProfileLinks, load_profile
from coloco.bus.log_layout import RUN_METADATA
from coloco.bus.log_reader import inspect, repair
from coloco.bus.mcap_log import RunLog, collect_metadata
from coloco.bus.memory import MemoryBus
from coloco.bus.result import INTERRUPTED_AT_STARTUP, RunFailure, RunResult
from coloco.deploy import assemble
from coloco.deploy.assemble import build_roles, full_order, timing, total_ticks
from coloco.deploy.config.scenario import Scenario, load_scenario, network_profile_path
from coloco.deploy.config.schema import load_yaml
from coloco.deploy.records.log_record import fullorder_from_log, record_from_log
from coloco.deploy.records.plots import plot_paths
from coloco.deploy.records.trajectory import summarize, write_summary, write_trajectory_csv
from coloco.deploy.run.cosim import role_specs
from coloco.deploy.run.processes import LinksSpec, RecorderSpec, run_processes
from coloco.models.timing import TICK_S
from coloco.outputs import check_out_dir
from coloco.supervisor.event_planner import summarize_events

Transport = Literal["processes", "memory"]


@dataclass(frozen=True)
class LaunchOptions:
    """How to run: transport, where to write, network profile override, seed override."""

    transport: Transport = "processes"
    out: Path | None = None
    runs_dir: Path = Path("runs")
    net: Path | None = None
    seed: int | None = None
    plots: bool = True
    extra_ticks: int = 10


def new_run_id(name: str) -> str:
    """``<name>-<UTC time>-<random>``: unique per run, safe as a Zenoh key chunk."""
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%S")
    safe = "".join(c if c.isalnum() or c in "-_" else "-" for c in name)
    return f"{safe}-{stamp}-{secrets.token_hex(3)}"


def resolve_profile(scenario: Scenario, options: LaunchOptions) -> tuple[Any, str]:
    """The network profile (``--net`` overrides the scenario's ``network``) and where it came from."""
    path = options.net or network_profile_path(scenario)
    profile = load_profile(path) if path is not None else IDEAL
    if options.seed is not None:
        profile = profile.with_seed(options.seed)
    return profile, str(path) if path is not None else "ideal (built in)"


def launch(scenario_path: Path, options: LaunchOptions,
           progress: Callable[[str], None] | None = None) -> tuple[dict[str, Any], Path]:  # fmt: skip
    """Run the scenario; returns the summary and the run folder. Bad inputs raise ConfigError
    before anything starts, and so does an output folder that cannot be written."""
    if options.out is not None:
        check_out_dir(options.out)
    else:
        check_out_dir(options.runs_dir, "--runs-dir")
    scenario = load_scenario(scenario_path)
    data = load_yaml(scenario_path)
    profile, profile_source = resolve_profile(scenario, options)
    run_id = new_run_id(scenario.name)
    out = options.out or options.runs_dir / run_id
    log_path = out / "log.mcap"
    metadata = collect_metadata(
        run_id,
        scenario_yaml=Path(scenario_path).read_text(),
        network_profile=yaml.safe_dump(profile.to_dict(), sort_keys=False),
        seed=str(profile.seed),
        command_line=" ".join(sys.argv),
        extra={"transport": options.transport, "profile_source": profile_source},
    )
    max_ticks = total_ticks(scenario) + options.extra_ticks
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda _msg: None)
    say(f"{run_id}: {scenario.n_agents} agents, {scenario.world} world, {options.transport}, "
        f"network {profile_source}, {max_ticks * TICK_S:.2f} s simulated")  # fmt: skip
    wall0 = time.perf_counter()
    ticker = _Ticker(scenario, max_ticks, say) if progress is not None else None
    if options.transport == "memory":
        result = _run_memory(run_id, scenario, profile, log_path, metadata, max_ticks, ticker)
    else:
        try:
            result = run_processes(
                run_id,
                role_specs(data, str(scenario_path)),
                links=LinksSpec("coloco.bus.links:ProfileLinks", {"profile": profile}),
                recorder=RecorderSpec("coloco.bus.mcap_log:RunLog", {"path": str(log_path), "metadata": metadata}),
                max_ticks=max_ticks,
                progress=ticker,
            )
        except KeyboardInterrupt:  # before run_processes could hold Ctrl-C back: nothing was started
            result = RunResult(run_id, failure=RunFailure("", 0, f"{INTERRUPTED_AT_STARTUP} (no process started)"))
    wall = time.perf_counter() - wall0
    if ticker is not None and result.ticks:
        ticker.done()
    if result.ticks == 0:
        keep_metadata_log(log_path, metadata)
    summary = _summary(scenario, result, log_path, wall)
    write_summary(out / "summary.json", summary)
    if summary.get("log_readable") and result.ticks:
        _write_figures(scenario, log_path, out, options.plots)
    return summary, out


def keep_metadata_log(log_path: Path, metadata: dict[str, str]) -> None:
    """Leave a closed, readable log at ``log_path`` after a run that never ticked: the recorder's if it
    closed it, a closed copy of what it wrote if it was stopped first, else a new log holding only
    ``metadata`` (the recorder had not got as far as writing it)."""
    try:
        found = inspect(log_path)
    except Exception:  # missing, or not an MCAP at all
        found = None
    if found is not None and found["complete"]:
        return
    if found is not None and RUN_METADATA in found["metadata"]:
        closed = log_path.with_name(log_path.name + ".closing")
        try:
            repair(log_path, closed)
            closed.replace(log_path)
            return
        except Exception:
            closed.unlink(missing_ok=True)
    RunLog(log_path, metadata).close()


def _write_figures(scenario: Scenario, log_path: Path, out: Path, plots: bool) -> None:
    """The trajectory (reduced order) and the figures, from the log."""
    if scenario.world == "pybullet":
        if plots:
            from coloco.deploy.records.plots_full import plot_fullorder

            full, _desc = full_order(scenario)
            record, *_ = fullorder_from_log(log_path, full)
            if record.ticks > 1:
                plot_fullorder(full, record, out)
        return
    record = record_from_log(log_path, scenario)
    write_trajectory_csv(out / "trajectory.csv", scenario, record)
    if plots and len(record.cops) > 1:
        plot_paths(scenario, record, out)


class _Ticker:
    """Progress in simulated time, at most twice a wall second: ``t = 1.28 / 6.40 s, domain 5/20``."""

    def __init__(self, scenario: Scenario, max_ticks: int, say: Callable[[str], None]):
        tm = timing(scenario)
        self.ticks_per_domain = tm.ticks_per_domain
        self.domains = tm.domains
        self.max_ticks = max_ticks
        self.say = say
        self.last = 0.0
        self.ticks = 0

    def __call__(self, ticks: int) -> None:
        self.ticks = ticks
        now = time.monotonic()
        if now - self.last >= 0.5:
            self.last = now
            self._show("\r")

    def _show(self, end: str) -> None:
        domain = min(self.ticks // self.ticks_per_domain + 1, self.domains)
        self.say(f"{end}  t = {self.ticks * TICK_S:.2f} / {self.max_ticks * TICK_S:.2f} s simulated, "
                 f"domain {domain}/{self.domains}")  # fmt: skip

    def done(self) -> None:
        self._show("\r")
        self.say("\n")


def _run_memory(run_id: str, scenario: Scenario, profile: Any, log_path: Path, metadata: dict[str, str],
                max_ticks: int, progress: Callable[[int], None] | None) -> RunResult:  # fmt: skip
    log = RunLog(log_path, metadata)
    try:
        bus = MemoryBus(run_id, build_roles(scenario), links=ProfileLinks(profile), recorder=log, progress=progress)
        return bus.run(max_ticks)
    finally:
        log.close()


def _fullorder_summary(scenario: Scenario, result: RunResult, log_path: Path, wall: float) -> dict[str, Any]:
    """The full-order figures (:func:`coloco.deploy.run.fullorder.summarize`) from the log and role summaries."""
    from coloco.deploy.run.fullorder import TOLERANCE_M
    from coloco.deploy.run.fullorder import summarize as summarize_full
    from coloco.deploy.sweeps.sweep_metrics import position_metrics

    full, _desc = full_order(scenario)
    record, final, fell, domains = fullorder_from_log(log_path, full)
    roles = result.summaries
    world = roles.get("simhost", {})
    for i, reason in enumerate(world.get("fell", [])):
        fell[i] = reason or fell[i]
    saturation = [np.array([v]) for v in world.get("saturated_joint_ticks", [0] * full.n_agents)]
    qp_failures = [roles.get(f"agent/{i + 1}", {}).get("qp_failures", 0) for i in range(full.n_agents)]
    # The planner's events: the leader's, or agent 1's own planner's (homogeneous deployment).
    planner = roles.get("supervisor") or roles.get("agent/1", {}).get("planner") or summarize_events([])
    out = summarize_full(full, record, assemble.team(full).targets(), final, fell, wall, TOLERANCE_M, domains,
                         saturation, qp_failures, planner)  # fmt: skip
    out["success"] = bool(out["success"] and result.ok)
    out["converged"] = out["success"]
    positions = np.concatenate([record.com[:, :, :2], final[None]]) if record.ticks else final[None]
    out.update(position_metrics(full, positions, TOLERANCE_M))
    return out


def _summary(scenario: Scenario, result: RunResult, log_path: Path, wall: float) -> dict[str, Any]:
    summary: dict[str, Any] = {"run_id": result.run_id, "ok": result.ok}
    if result.failure is not None:
        summary["failure"] = {"role": result.failure.role, "tick": result.failure.tick, "reason": result.failure.reason}
    summary["finished_by"] = list(result.finished_by)
    summary["ticks"] = result.ticks
    ticking = result.wall_s if result.wall_s > 0 else wall
    summary["wall_s"] = wall  # the whole launch: start-up, ticking, shutdown
    summary["ticking_wall_s"] = ticking
    summary["rtf"] = result.ticks * TICK_S / ticking if ticking > 0 else None  # over the ticking phase
    interrupted = result.failure.interrupted if result.failure is not None else ""
    if interrupted:
        summary["interrupted"] = interrupted  # "start-up" or "run"
    try:
        if result.ticks == 0:  # nothing ran: no trajectory to summarise
            summary["outcome"] = "interrupted during start-up" if interrupted else "did not start"
            summary["converged"] = False
        elif scenario.world == "pybullet":
            summary.update(_fullorder_summary(scenario, result, log_path, ticking))
        else:
            summary.update(summarize(scenario, record_from_log(log_path, scenario)))
            summary["converged"] = bool(summary["converged"] and result.ok)
        log = inspect(log_path)
        summary["log_readable"] = True
        summary["log_complete"] = log["complete"]
        summary["messages"] = log["messages"]
        summary["links"] = log["links"]
        summary["rejected"] = log["rejected"]
    except Exception as exc:  # a broken log must not hide the run's outcome
        summary["log_readable"] = False
        summary["log_error"] = f"{type(exc).__name__}: {exc}"
        summary["converged"] = False
    summary["roles"] = result.summaries
    summary["wall_s"] = wall
    summary["rtf"] = result.ticks * TICK_S / ticking if ticking > 0 else None
    return summary
