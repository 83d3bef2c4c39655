# SPDX-License-Identifier: Apache-2.0
"""Ctrl-C on ``coloco launch`` as a terminal sends it: SIGINT to the whole process group, children
included, at moments from the imports to the ticking run.

Whenever it lands: exit status 130, one line on stderr and no traceback (from the launcher or a
child), every process of the group gone, and — once the launch got as far as its run folder — a
closed log that ``coloco inspect`` reads, with the run's metadata, and a summary saying when the
run was interrupted.

The moments count from the launcher's import of its sub-commands (numpy mapped into it): before
that, in Python's own start-up (``site``) and the import of ``coloco.cli``, a Ctrl-C is Python's
and can still print a traceback — the first few hundred ms, out of coloco's reach.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import procfs
import pytest

from coloco.bus.log_reader import inspect
from coloco.bus.mcap_log import RunLog
from coloco.bus.result import INTERRUPTED, INTERRUPTED_AT_STARTUP, RunFailure
from coloco.deploy.run.launch import keep_metadata_log

SHORT = Path(__file__).resolve().parent / "fixtures" / "short-n2.yaml"
LOG = Path(__file__).resolve().parent / "fixtures" / "short-n2-lossy.mcap"
TRACES = ("Traceback", "KeyboardInterrupt", "Fatal Python error")


@dataclass
class Interrupted:
    returncode: int
    stdout: str
    stderr: str
    out: Path
    group: list[int]  # every process of the launch's group seen before the signal
    left: list[int]  # processes of the group still alive 30 s after the launcher exited


def spawned(pid: int) -> int:
    """How many multiprocessing children (role or recorder processes) ``pid`` has."""
    return sum(1 for c in procfs.children(pid) if procfs.spawned_child(c))


def _as_in_a_terminal() -> None:
    """SIGINT at its default, as a terminal's foreground job has it (a shell that starts the tests in the
    background, ``cmd &``, leaves it ignored, and an ignored SIGINT is inherited)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def interrupt_launch(tmp_path: Path, ready: Callable[[subprocess.Popen, Path, float], bool]) -> Interrupted:
    """Start ``coloco launch`` in a process group of its own, send SIGINT to that group once
    ``ready(proc, out, seconds since start)``, and collect what happened."""
    out = tmp_path / "run"
    command = [sys.executable, "-m", "coloco", "launch", str(SHORT), "--out", str(out), "--quiet", "--no-plots"]
    t0 = time.monotonic()
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=_as_in_a_terminal)  # fmt: skip
    seen: set[int] = set()
    try:
        while not ready(proc, out, time.monotonic() - t0):
            seen.update(procfs.group(proc.pid))
            if proc.poll() is not None:
                pytest.skip("the launch ended before the moment to interrupt it came")
            assert time.monotonic() - t0 < 120.0, "the moment to interrupt never came"
            time.sleep(0.02)
        seen.update(procfs.group(proc.pid))
        os.killpg(proc.pid, signal.SIGINT)  # the group this test created, and only it
        stdout, stderr = proc.communicate(timeout=120)
        left = procfs.wait_gone(sorted(seen | set(procfs.group(proc.pid))), 30.0)
        return Interrupted(proc.returncode, stdout, stderr, out, sorted(seen), left + procfs.group(proc.pid))
    finally:
        with contextlib.suppress(ProcessLookupError):
            if proc.poll() is None or procfs.group(proc.pid):
                os.killpg(proc.pid, signal.SIGKILL)  # last resort, so a failing test leaves nothing behind
        proc.wait()


def assert_stopped_cleanly(r: Interrupted) -> dict | None:
    """The checks every moment shares; the summary, if the launch wrote one."""
    assert r.returncode == 130, (r.stdout, r.stderr)
    assert r.stderr.count("\n") == 1 and r.stderr.endswith("\n"), r.stderr
    for trace in TRACES:
        assert trace not in r.stderr and trace not in r.stdout, r.stderr
    assert r.left == [], f"still alive: {[(p, procfs.cmdline(p)) for p in r.left]}"
    summary_path = r.out / "summary.json"
    if not summary_path.exists():  # stopped before launch() got to its run: nothing was started
        assert r.stderr in ("coloco: interrupted\n", "coloco launch: interrupted\n"), r.stderr
        assert not (r.out / "log.mcap").exists()
        return None
    summary = json.loads(summary_path.read_text())
    inspected = subprocess.run([sys.executable, "-m", "coloco", "inspect", "--json", str(r.out / "log.mcap")],
                               capture_output=True, text=True, timeout=120)  # fmt: skip
    assert inspected.returncode == 0, inspected.stderr
    log = json.loads(inspected.stdout)
    assert log["complete"] is True and log["bad_chunks"] == 0
    assert log["metadata"]["coloco.run"]["run_id"] == summary["run_id"]
    assert summary["log_readable"] is True and summary["log_complete"] is True
    if summary["interrupted"] == "start-up":
        assert summary["ticks"] == 0 and summary["outcome"] == "interrupted during start-up"
        assert summary["failure"]["reason"].startswith(INTERRUPTED_AT_STARTUP)
        assert r.stdout == ""
        assert r.stderr.startswith(f"coloco launch: {INTERRUPTED_AT_STARTUP}") and "every process stopped" in r.stderr
        assert f"wrote {r.out}/: log.mcap, summary.json" in r.stderr
    else:
        assert summary["interrupted"] == "run" and summary["failure"]["reason"] == INTERRUPTED
        assert summary["ticks"] == log["ticks"]["last"] + 1 > 0
        assert r.stderr == f"coloco launch: interrupted by the user at tick {summary['ticks']}; every process stopped\n"
        assert "NOT CONVERGED" in r.stdout
    return summary


@pytest.mark.slow
@pytest.mark.parametrize("seconds", [0.0, 0.3, 1.0, 2.5])
def test_ctrl_c_at_a_moment_after_the_start(tmp_path: Path, seconds: float) -> None:
    since: list[float] = []

    def moment(proc: subprocess.Popen, _out: Path, t: float) -> bool:
        if not since and procfs.maps(proc.pid, "_multiarray_umath"):  # main() imports the sub-commands
            since.append(t)
        return bool(since) and t - since[0] >= seconds

    assert_stopped_cleanly(interrupt_launch(tmp_path, moment))


@pytest.mark.slow
def test_ctrl_c_once_the_run_folder_exists(tmp_path: Path) -> None:
    r = interrupt_launch(tmp_path, lambda _proc, out, _t: out.exists())
    summary = assert_stopped_cleanly(r)
    assert summary is not None and summary["interrupted"] == "start-up"


@pytest.mark.slow
def test_ctrl_c_while_the_children_start(tmp_path: Path) -> None:
    exposed: list[str] = []

    def starting(proc: subprocess.Popen, _out: Path, _t: float) -> bool:
        """Three children spawned; meanwhile every child seen must be deaf to SIGINT (blocked from its
        first instruction, then ignored): a Python still importing would print a traceback."""
        children = [c for c in procfs.children(proc.pid) if procfs.spawned_child(c)]
        exposed.extend(f"{c}: {procfs.cmdline(c)}" for c in children if procfs.sigint_shielded(c) is False)
        return len(children) >= 3

    r = interrupt_launch(tmp_path, starting)
    summary = assert_stopped_cleanly(r)
    assert summary is not None and summary["interrupted"] == "start-up"
    assert len(r.group) >= 4  # the launcher and the children it had spawned: all gone
    assert exposed == []


@pytest.mark.slow
def test_ctrl_c_once_the_recorder_opened_its_log(tmp_path: Path) -> None:
    r = interrupt_launch(tmp_path, lambda _proc, out, _t: (out / "log.mcap").exists())
    summary = assert_stopped_cleanly(r)
    assert summary is not None and summary["interrupted"] in ("start-up", "run")


@pytest.mark.slow
def test_ctrl_c_while_the_run_ticks_keeps_its_summary(tmp_path: Path) -> None:
    def ticking(_proc: subprocess.Popen, out: Path, _t: float) -> bool:
        log = out / "log.mcap"
        return log.exists() and log.stat().st_size > 20_000  # chunks flushed: the run ticks

    summary = assert_stopped_cleanly(interrupt_launch(tmp_path, ticking))
    assert summary is not None and summary["interrupted"] == "run" and summary["messages"] > 0


def test_a_run_that_never_ticked_keeps_a_closed_log_with_its_metadata(tmp_path: Path) -> None:
    metadata = {"run_id": "never-ticked", "seed": "0"}
    missing = tmp_path / "missing" / "log.mcap"
    keep_metadata_log(missing, metadata)
    assert inspect(missing)["complete"] is True and inspect(missing)["metadata"]["coloco.run"] == metadata

    opened = tmp_path / "opened.mcap"  # a recorder stopped after opening its log: header and metadata only
    log = RunLog(opened, {"run_id": "opened"})
    log._file.close()  # never closed by the recorder
    assert inspect(opened)["complete"] is False
    keep_metadata_log(opened, metadata)
    kept = inspect(opened)
    assert kept["complete"] is True and kept["metadata"]["coloco.run"] == {"run_id": "opened"}

    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(b"\x89MCA")  # cut inside the magic: nothing to keep
    keep_metadata_log(garbage, metadata)
    assert inspect(garbage)["metadata"]["coloco.run"] == metadata

    closed = tmp_path / "closed.mcap"
    closed.write_bytes(LOG.read_bytes())
    keep_metadata_log(closed, metadata)
    assert closed.read_bytes() == LOG.read_bytes()  # a closed log is the recorder's: untouched


def test_interrupted_failures_say_when() -> None:
    assert RunFailure("", 0, f"{INTERRUPTED_AT_STARTUP} (2 of 5 participants had joined)").interrupted == "start-up"
    assert RunFailure("", 120, INTERRUPTED).interrupted == "run"
    assert RunFailure("agent/1", 120, INTERRUPTED).interrupted == ""
    assert RunFailure("", 3, "no role joined the run").interrupted == ""
