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

import dataclasses
import datetime as _dt
import re
import secrets
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import yaml

from coloco.bus.links import IDEAL, ProfileLinks, load_profile
from coloco.bus.log_layout import RUN_METADATA
from coloco.bus.log_reader import inspect, repair
from coloco.bus.mcap_log import RunLog, collect_metadata
from coloco.bus.memory import MemoryBus
from coloco.bus.result import INTERRUPTED_AT_STARTUP, RunFailure, RunResult
from coloco.bus.zenoh_bus import DEFAULT_TIMEOUTS, Timeouts
from coloco.bus.zenoh_config import ZenohEndpoints
from coloco.deploy import assemble
from coloco.deploy.assemble import build_roles, full_order, role_names, timing, total_ticks
from coloco.deploy.config.scenario import Scenario, load_scenario, network_profile_path
from coloco.deploy.config.schema import load_yaml
from coloco.deploy.records.log_record import fullorder_from_log, record_from_log
from coloco.deploy.records.plots import plot_paths
from coloco.deploy.records.trajectory import summarize, write_summary, write_trajectory_csv
from coloco.deploy.run.cosim import role_specs
from coloco.deploy.run.processes import LinksSpec, RecorderSpec, run_processes
from coloco.deploy.run.remote import role_setup
from coloco.errors import ConfigError
from coloco.models.timing import TICK_S
from coloco.outputs import check_out_dir
from coloco.supervisor.event_planner import summarize_events

if TYPE_CHECKING:  # the live view imports the Foxglove SDK only when asked for
    from coloco.deploy.foxglove.live import LiveOptions, LiveServer

Transport = Literal["processes", "memory"]
_RUN_ID = re.compile(r"[A-Za-z0-9_-]+")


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
    #: Serve the scene live over Foxglove's WebSocket protocol (``--live``): a
    #: :class:`~coloco.deploy.foxglove.live.LiveOptions`, or None.
    live: LiveOptions | None = None
    #: Where the hub listens and what it connects to (``--listen``, ``--zenoh-config``); None: a free
    #: loopback port.
    endpoints: ZenohEndpoints | None = None
    #: Roles served from other hosts (``--remote``, ``coloco serve``): the launcher waits for them instead.
    remote: tuple[str, ...] = ()
    #: How long the launcher waits for every participant to join when roles are remote, s.
    remote_timeout_s: float = 120.0
    #: The run id (``--run-id``); None: ``<scenario name>-<UTC time>-<random>``.
    run_id: str | None = None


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
    _check_remote(scenario, options)
    run_id = options.run_id or new_run_id(scenario.name)
    out = options.out or options.runs_dir / run_id
    metadata = collect_metadata(
        run_id,
        scenario_yaml=Path(scenario_path).read_text(),
        network_profile=yaml.safe_dump(profile.to_dict(), sort_keys=False),
        seed=str(profile.seed),
        command_line=" ".join(sys.argv),
        extra={"transport": options.transport, "profile_source": profile_source},
    )
    plan = _Plan(Path(scenario_path), options, scenario, data, profile, run_id, out, metadata,
                 total_ticks(scenario) + options.extra_ticks)
    say = progress or (lambda _msg: None)
    say(f"{run_id}: {scenario.n_agents} agents, {scenario.world} world, {options.transport}, "
        f"network {profile_source}, {plan.max_ticks * TICK_S:.2f} s simulated")  # fmt: skip
    live = _start_live(run_id, data, scenario_path, options.live, say) if options.live is not None else None
    try:
        return _launch(plan, say, progress, live)
    finally:
        if live is not None:
            live.stop()  # idempotent: already stopped after a run that got as far as its summary


def _check_remote(scenario: Scenario, options: LaunchOptions) -> None:
    """``--remote``/``--run-id`` that cannot work are bad input, named before anything starts."""
    if options.run_id is not None and not _RUN_ID.fullmatch(options.run_id):
        raise ConfigError("coloco launch", "--run-id", f"{options.run_id!r}: use letters, digits, '-' and '_' only")
    if not options.remote:
        return
    if options.transport == "memory":
        raise ConfigError("coloco launch", "--remote", "roles on other hosts need processes, not --in-process")
    if options.endpoints is None or not options.endpoints.hub_listen:
        raise ConfigError("coloco launch", "--remote", "needs --listen (or a --zenoh-config with listen/endpoints): "
                          "the address the remote roles connect to")  # fmt: skip
    names = role_names(scenario)
    unknown = [r for r in options.remote if r not in names]
    if unknown:
        raise ConfigError("coloco launch", "--remote", f"{', '.join(unknown)}: not a role of this scenario (roles: "
                          f"{', '.join(names)})")  # fmt: skip


def _start_live(run_id: str, data: dict[str, Any], scenario_path: Path, options: LiveOptions,
                say: Callable[[str], None]) -> LiveServer:  # fmt: skip
    """The live view's process, listening (its URL said); a port it cannot take is bad input."""
    from coloco.deploy.foxglove.live import LiveServer

    live = LiveServer(run_id, data, str(scenario_path), options)
    try:
        live.start()
    except RuntimeError as exc:
        raise ConfigError("coloco launch", "--live", f"cannot serve the live view on {options.host}:{options.port}: "
                          f"{exc}") from None
    say(f"live view on {live.url}: in Foxglove, Open connection → Foxglove WebSocket → {live.url}")
    return live


@dataclass(frozen=True)
class _Plan:
    """One launch's validated inputs."""

    scenario_path: Path
    options: LaunchOptions
    scenario: Scenario
    data: dict[str, Any]
    profile: Any
    run_id: str
    out: Path
    metadata: dict[str, str]
    max_ticks: int


def _launch(plan: _Plan, say: Callable[[str], None], progress: Callable[[str], None] | None,
            live: LiveServer | None) -> tuple[dict[str, Any], Path]:  # fmt: skip
    options, scenario, run_id, out, metadata, max_ticks = (plan.options, plan.scenario, plan.run_id, plan.out,
                                                           plan.metadata, plan.max_ticks)  # fmt: skip
    profile, log_path = plan.profile, out / "log.mcap"
    out.mkdir(parents=True, exist_ok=True)
    wall0 = time.perf_counter()
    ticker = _Ticker(scenario, max_ticks, say) if progress is not None else None
    if options.transport == "memory":
        result = _run_memory(run_id, scenario, profile, log_path, metadata, max_ticks, ticker, live)
    else:
        recorder = RecorderSpec("coloco.bus.mcap_log:RunLog", {"path": str(log_path), "metadata": metadata})
        specs = role_specs(plan.data, str(plan.scenario_path))
        remote, setups, timeouts = _remote_roles(plan, specs, say)
        try:
            result = run_processes(
                run_id,
                specs,
                links=LinksSpec("coloco.bus.links:ProfileLinks", {"profile": profile}),
                recorder=live.recorder(recorder) if live is not None else recorder,
                max_ticks=max_ticks,
                timeouts=timeouts,
                endpoints=options.endpoints,
                progress=ticker,
                remote=remote,
                remote_setups=setups,
            )
        except KeyboardInterrupt:  # before run_processes could hold Ctrl-C back: nothing was started
            result = RunResult(run_id, failure=RunFailure("", 0, f"{INTERRUPTED_AT_STARTUP} (no process started)"))
    wall = time.perf_counter() - wall0
    if ticker is not None and result.ticks:
        ticker.done()
    if result.ticks == 0:
        keep_metadata_log(log_path, metadata)
    summary = _summary(scenario, result, log_path, wall)
    failure = summary.get("failure")
    if failure is not None and failure["role"] in options.remote and result.ticks == 0:
        failure["reason"] += f"; start it on its host: {serve_command(failure['role'], plan)}"
    if live is not None:
        summary["live"] = {"url": live.url, **live.stop(failure)}
    write_summary(out / "summary.json", summary)
    if summary.get("log_readable") and result.ticks:
        _write_figures(scenario, log_path, out, options.plots)
    return summary, out


def serve_command(role: str, plan: _Plan) -> str:
    """The command a role host runs to serve ``role`` in this run."""
    endpoints = plan.options.endpoints or ZenohEndpoints()
    connect = endpoints.role_connect(endpoints.hub_listen)
    return f"coloco serve {role} --connect {connect[0] if connect else '?'} --run {plan.run_id}"


def _remote_roles(plan: _Plan, specs: list[Any], say: Callable[[str], None]
                  ) -> tuple[set[int], dict[str, dict[str, Any]], Timeouts]:  # fmt: skip
    """The launch indices of the remote roles, their setups, and the run's timeouts (a longer start-up when
    roles come from elsewhere); says what to run on each role host."""
    remote = plan.options.remote
    if not remote:
        return set(), {}, DEFAULT_TIMEOUTS
    wait = plan.options.remote_timeout_s  # once the local participants are in; everyone waits for both
    timeouts = dataclasses.replace(DEFAULT_TIMEOUTS, startup_s=DEFAULT_TIMEOUTS.startup_s + wait, remote_s=wait)
    index = {spec.kwargs["name"]: i for i, spec in enumerate(specs)}
    profile = plan.profile.to_dict()
    setups = {name: role_setup(index[name], plan.data, str(plan.scenario_path), profile, timeouts) for name in remote}
    for name in remote:
        say(f"waiting up to {wait:g} s for {name} from another host; there run: "
            f"{serve_command(name, plan)}")
    return {index[name] for name in remote}, setups, timeouts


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
                max_ticks: int, progress: Callable[[int], None] | None,
                live: LiveServer | None = None) -> RunResult:  # fmt: skip
    log = RunLog(log_path, metadata)
    if live is not None:
        log = live.recorder(log)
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
    if result.usage and result.ticks > 0:  # processes: where the CPU and the wake-ups go, per process
        summary["process_usage"] = {name: {"cpu_ms_per_tick": 1e3 * cpu / result.ticks,
                                           "switches_per_tick": switches / result.ticks}
                                    for name, (cpu, switches) in sorted(result.usage.items())}  # fmt: skip
    if result.tick_cpu and result.ticks > 0:  # the roles' own work per tick, on either transport
        summary["role_tick_cpu_ms"] = {name: 1e3 * cpu / result.ticks for name, cpu in sorted(result.tick_cpu.items())}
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
