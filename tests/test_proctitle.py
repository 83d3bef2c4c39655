# SPDX-License-Identifier: Apache-2.0
"""Every process of a run names its role and run in ``ps`` and ``top`` (coloco/proctitle.py), so that a
user — or this fault test, from outside the launcher — can find ``agent/2`` and send it a signal."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import procfs
import pytest

ROOT = Path(__file__).resolve().parents[1]
SHORT = ROOT / "tests/fixtures/short-n2.yaml"
ROLES = {"simhost", "supervisor", "agent/1", "agent/2", "recorder"}


def test_a_title_shows_in_cmdline_and_comm() -> None:
    code = "from coloco.proctitle import set_title; set_title('supervisor', 'r-1'); import time; time.sleep(60)"
    proc = subprocess.Popen([sys.executable, "-c", code])
    try:
        deadline = time.monotonic() + 20
        while procfs.titled("r-1") != {"supervisor": proc.pid}:
            assert time.monotonic() < deadline and proc.poll() is None, procfs.cmdline(proc.pid)
            time.sleep(0.02)
        assert procfs.cmdline(proc.pid).strip() == "coloco supervisor run=r-1"
        assert procfs.comm(proc.pid) == "supervisor"  # top's COMMAND column: the role, not "python"
        ps = subprocess.run(["ps", "-o", "args=", "-p", str(proc.pid)], capture_output=True, text=True, check=True)
        assert ps.stdout.strip() == "coloco supervisor run=r-1"
    finally:
        proc.kill()
        proc.wait()


@pytest.mark.slow  # a process run (≈ 10 s)
def test_a_role_found_by_its_title_and_killed_from_outside_is_reported_by_name(tmp_path: Path) -> None:
    out = tmp_path / "run"
    launcher = subprocess.Popen([sys.executable, "-m", "coloco", "launch", str(SHORT), "--out", str(out),
                                 "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                start_new_session=True)  # fmt: skip
    seen: dict[str, int] = {}
    try:
        run_id = launcher.stderr.readline().split(":", 1)[0]  # "<run_id>: 2 agents, lip world, …"
        assert run_id.startswith("short-n2-"), run_id
        log = out / "log.mcap"
        deadline = time.monotonic() + 90
        while True:  # every role titled, and the run ticking (the recorder has flushed messages)
            seen = procfs.titled(run_id)
            if set(seen) == ROLES and log.exists() and log.stat().st_size > 20_000:
                break
            assert launcher.poll() is None, "the launcher ended early"
            assert time.monotonic() < deadline, f"titles seen: {seen}"
            time.sleep(0.05)
        assert all(procfs.parent(pid) == launcher.pid for pid in seen.values())
        assert procfs.comm(seen["agent/2"]) == "agent/2"
        os.kill(seen["agent/2"], signal.SIGKILL)
        stdout, _ = launcher.communicate(timeout=60)
        assert launcher.returncode == 1
        failed = next(line for line in stdout.splitlines() if "FAILED:" in line)
        assert "FAILED: role agent/2 at tick" in failed, stdout
        assert "SIGKILL" in failed or "liveliness" in failed, failed  # whichever the conductor saw first
        summary = json.loads((out / "summary.json").read_text())
        assert summary["failure"]["role"] == "agent/2" and summary["run_id"] == run_id
        assert procfs.wait_gone(seen.values(), 30.0) == [] and procfs.titled(run_id) == {}
    finally:
        if launcher.poll() is None:
            launcher.kill()
            launcher.wait()
        for stream in (launcher.stdout, launcher.stderr):
            stream.close()
        for pid in procfs.wait_gone(seen.values(), 0.0):  # last resort: a failing test leaves nothing behind
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
