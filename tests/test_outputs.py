# SPDX-License-Identifier: Apache-2.0
"""Output paths that cannot be written end every command in one line and exit status 2, before it starts.

The cases work for root too (permission bits do not stop root): a file where a folder is wanted,
a folder where a file is wanted, a folder that cannot be created (under /proc), and the input
file given as the output.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from coloco.cli import main
from coloco.errors import ConfigError
from coloco.outputs import check_out_dir, check_out_file

ROOT = Path(__file__).resolve().parents[1]
LOG = ROOT / "tests/fixtures/short-n2-lossy.mcap"
SCENARIO = ROOT / "tests/fixtures/short-n2.yaml"
FULL = ROOT / "deploy/scenarios/full-n2.yaml"
SWEEP = ROOT / "deploy/studies/comms-reduced-quick.yaml"
BISECT = ROOT / "deploy/studies/bar.yaml"
UNDER_PROC = Path("/proc/coloco-no-such-folder/out")


@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    path = tmp_path / "a-file"
    path.write_text("not a folder\n")
    return path


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def assert_one_line_naming(code: int, err: str, path: Path, command: str, cause: str) -> None:
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"coloco {command}: error: {path}: "), err
    assert cause in err, err


@pytest.mark.parametrize("argv, command, cause", [
    (["launch", str(SCENARIO), "--out", "{file}", "--no-plots"], "launch", "exists and is not a folder"),
    (["launch", str(SCENARIO), "--out", "{file}/run"], "launch", "needs the folder {file}, which is a file"),
    (["reduced", str(SCENARIO), "--out", "{file}"], "reduced", "exists and is not a folder"),
    (["full", str(FULL), "--out", "{file}"], "full", "exists and is not a folder"),
    (["plot", str(LOG), "--out", "{file}"], "plot", "exists and is not a folder"),
    (["render", str(LOG), "--out", "{file}/frames"], "render", "which is a file"),
    (["export", str(LOG), "--format", "json", "--out", "{file}/x.mcap"], "export", "which is a file"),
    (["repair", str(LOG), "--out", "{file}/x.mcap"], "repair", "which is a file"),
    (["sweep", str(SWEEP), "--out", "{file}"], "sweep", "exists and is not a folder"),
    (["study", "reduced", "--out", "{file}"], "study", "exists and is not a folder"),
    (["study", str(BISECT), "--out", "{file}"], "study", "exists and is not a folder"),
    (["study", "report", "--out", "{file}/RESULTS.md"], "study", "which is a file"),
])  # fmt: skip
def test_a_file_in_the_way_is_one_line_and_status_2(capsys, a_file: Path, argv: list[str], command: str,
                                                     cause: str) -> None:  # fmt: skip
    argv = [a.replace("{file}", str(a_file)) for a in argv]
    out_path = Path(argv[argv.index("--out") + 1])
    code, out, err = run_cli(capsys, *argv)
    assert_one_line_naming(code, err, out_path, command, cause.replace("{file}", str(a_file)))
    assert out == ""
    assert a_file.read_text() == "not a folder\n"


@pytest.mark.parametrize("argv, command", [
    (["launch", str(SCENARIO), "--out", str(UNDER_PROC)], "launch"),
    (["launch", str(SCENARIO), "--runs-dir", str(UNDER_PROC)], "launch"),
    (["reduced", str(SCENARIO), "--out", str(UNDER_PROC)], "reduced"),
    (["plot", str(LOG), "--out", str(UNDER_PROC)], "plot"),
    (["export", str(LOG), "--format", "json", "--out", str(UNDER_PROC / "x.mcap")], "export"),
    (["repair", str(LOG), "--out", str(UNDER_PROC / "x.mcap")], "repair"),
    (["sweep", str(SWEEP), "--out", str(UNDER_PROC)], "sweep"),
    (["study", "report", "--out", "/proc/RESULTS.md"], "study"),
])  # fmt: skip
def test_a_folder_that_cannot_be_created_is_one_line_and_status_2(capsys, argv: list[str], command: str) -> None:
    option = "--runs-dir" if "--runs-dir" in argv else "--out"
    out_path = Path(argv[argv.index(option) + 1])
    code, _out, err = run_cli(capsys, *argv)
    cause = (
        "cannot write in the folder /proc"
        if out_path.parent == Path("/proc")
        else "cannot create the folder /proc/coloco-no-such-folder"
    )
    assert_one_line_naming(code, err, out_path, command, f"{option}: {cause}")


def test_an_output_that_is_a_folder_or_the_input_is_refused(capsys, tmp_path: Path) -> None:
    code, _out, err = run_cli(capsys, "export", str(LOG), "--out", str(tmp_path))
    assert_one_line_naming(code, err, tmp_path, "export", "is a folder, not a file")
    copy = tmp_path / "log.mcap"
    copy.write_bytes(LOG.read_bytes())
    code, _out, err = run_cli(capsys, "repair", str(copy), "--out", str(tmp_path / "." / "log.mcap"))
    assert_one_line_naming(code, err, tmp_path / "log.mcap", "repair", "is the input file itself")
    assert copy.read_bytes() == LOG.read_bytes()


@pytest.mark.slow
def test_the_console_command_prints_no_traceback(a_file: Path) -> None:
    """The issue's two examples, as a user types them (a file as the run folder; a log under /proc)."""
    for argv, path in ((["launch", str(SCENARIO), "--out", str(a_file)], a_file),
                       (["export", str(LOG), "--format", "json", "--out", "/proc/forbidden/x.mcap"],
                        "/proc/forbidden/x.mcap")):  # fmt: skip
        proc = subprocess.run([sys.executable, "-m", "coloco", *argv], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
        assert f": error: {path}: --out: " in proc.stderr


def test_the_checks_pass_writable_paths_and_leave_nothing_behind(tmp_path: Path) -> None:
    nested = tmp_path / "a" / "b"
    assert check_out_dir(nested) == nested and not (tmp_path / "a").exists()
    assert check_out_file(nested / "x.mcap") == nested / "x.mcap" and not (tmp_path / "a").exists()
    existing = tmp_path / "old.mcap"
    existing.write_bytes(b"kept")
    assert check_out_file(existing) == existing and existing.read_bytes() == b"kept"
    assert check_out_dir(tmp_path) == tmp_path
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.mcap"]  # no probe file left


def test_a_broken_symbolic_link_is_named(tmp_path: Path) -> None:
    link = tmp_path / "dangling"
    link.symlink_to(tmp_path / "nowhere")
    with pytest.raises(ConfigError, match="broken symbolic link"):
        check_out_file(link)
    with pytest.raises(ConfigError, match="broken symbolic link"):
        check_out_dir(link / "run")
