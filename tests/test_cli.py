# SPDX-License-Identifier: Apache-2.0
"""The ``coloco`` command as a user runs it (subprocesses, exit statuses, files written)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def coloco(*args: str, cwd: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "coloco", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout, check=False)  # fmt: skip


@pytest.mark.slow
def test_help_lists_subcommands_and_each_has_help() -> None:
    out = coloco("--help")
    assert out.returncode == 0
    assert "reduced" in out.stdout
    sub = coloco("reduced", "--help")
    assert sub.returncode == 0 and "--out" in sub.stdout


@pytest.mark.slow
def test_reduced_writes_summary_trajectory_and_plots(tmp_path: Path) -> None:
    out = coloco("reduced", str(ROOT / "deploy/scenarios/paper-n2.yaml"), "--out", str(tmp_path / "run"))
    assert out.returncode == 0, out.stderr
    summary = json.loads((tmp_path / "run/summary.json").read_text())
    for key in ("converged", "final_error_m", "max_constraint_drift", "max_cop_violation_m", "event_ms",
                "solve_ms", "qp_failures"):  # fmt: skip
        assert key in summary
    assert summary["converged"] is True
    assert set(summary["event_ms"]) >= {"median", "p99"}
    rows = (tmp_path / "run/trajectory.csv").read_text().splitlines()
    assert rows[0].startswith("t_s,r1_x,r1_y,r2_x") and len(rows) == 20 * 320 + 1
    for png in ("paths.png", "com_cop.png"):
        assert (tmp_path / "run" / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_a_scenario_that_cannot_converge_says_so_with_status_1(tmp_path: Path) -> None:
    text = (ROOT / "deploy/scenarios/coupled-phase-n2.yaml").read_text() + "controller: individual\n"
    (tmp_path / "s.yaml").write_text(text)
    out = coloco("reduced", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "run"), "--no-plots")
    assert out.returncode == 1
    assert "Traceback" not in out.stderr
    assert "NOT CONVERGED" in out.stdout
    assert json.loads((tmp_path / "run/summary.json").read_text())["converged"] is False


@pytest.mark.parametrize(("text", "field"), [
    ("name: x\nagents: [{start: [0, 0]}]\nstep: [0.05, 0]\ndomains: 10\n", "agents"),
    ("name: x\nagents: [{start: [0, 0]}, {start: [0, 1]}]\nstep: [0.05, 0]\ndomains: 10\nlip: {mass: -1}\n",
     "lip.mass"),
])  # fmt: skip
@pytest.mark.slow
def test_bad_scenario_is_one_line_with_status_2(tmp_path: Path, text: str, field: str) -> None:
    (tmp_path / "bad.yaml").write_text(text)
    out = coloco("reduced", str(tmp_path / "bad.yaml"), "--out", str(tmp_path / "run"))
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and str(tmp_path / "bad.yaml") in lines[0] and field in lines[0]
    assert not (tmp_path / "run").exists()


def test_generic_top_level_names_are_not_installed(tmp_path: Path) -> None:
    """coloco's folders are importable only as coloco.<name>: nothing called `models` or
    `supervisor` lands in site-packages (a `supervisor` package already exists on PyPI)."""
    code = ("import importlib.util, coloco.models, coloco.supervisor, coloco.agents, coloco.simhost, "
            "coloco.bus, coloco.deploy\n"
            "print([n for n in ('models','supervisor','agents','simhost','bus','deploy') "
            "if importlib.util.find_spec(n) is not None])")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, check=True)
    assert out.stdout.strip() == "[]"
