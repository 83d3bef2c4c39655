# SPDX-License-Identifier: Apache-2.0
"""``coloco study``: bisect spec validation, the bisection against fake trials with a known threshold,
the study loop (parallel cases, shared trials, resume), the study outputs, the docs/RESULTS.md
generator on fabricated folders, and one real quick full-order study."""

from __future__ import annotations

import io
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from cli_stop import sigterm_after_first_result

from coloco.cli import main as coloco_main
from coloco.deploy.results_doc import results_doc
from coloco.deploy.study_bisect import Bisection, run_study
from coloco.deploy.study_report import write_study
from coloco.deploy.study_spec import load_study, trial_run
from coloco.deploy.sweep_executors import InlineExecutor
from coloco.deploy.sweep_run import SUMMARY
from coloco.deploy.sweep_spec import RunSpec
from coloco.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
FULL_N2 = ROOT / "deploy" / "scenarios" / "full-n2.yaml"
FULL_N3 = ROOT / "deploy" / "scenarios" / "full-n3.yaml"
STUDIES = ROOT / "deploy" / "studies"


def write_spec(folder: Path, **body: Any) -> Path:
    data = {"kind": "bisect", "name": "t", "variable": "payload", "mode": "split", "unit": "kg", "lo": 0, "hi": 70,
            "resolution": 1, "cases": [{"label": "N=2", "scenario": str(FULL_N2)}], **body}  # fmt: skip
    path = folder / "study.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


# -- spec validation -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("body", "field", "reason"),
    [
        ({"kind": "grid"}, "kind", "expected one of"),
        ({"colour": "blue"}, "colour", "unknown key"),
        ({"mode": None}, "mode", "needs mode"),
        ({"variable": "bars.weight", "mode": None}, "variable", "not a scenario field"),
        ({"variable": "bars.mass_kg"}, "mode", "only the payload variable"),
        ({"hi": -1}, "hi", "greater than lo"),
        ({"resolution": 0}, "resolution", "> 0"),
        ({"resolution": 3}, "resolution", "whole number"),
        ({"cases": []}, "cases", "non-empty list"),
        ({"cases": [{"label": "a", "scenario": "missing.yaml"}]}, "cases[0].scenario", "file not found"),
        (
            {"cases": [{"label": "a", "scenario": str(FULL_N2), "overrides": {"controller.x": 1}}]},
            "cases[0].overrides.controller.x",
            "not a mapping",
        ),
        ({"cases": [{"label": "a", "scenario": str(FULL_N2)}] * 2}, "cases", "appears twice"),
        (
            {"cases": [{"label": "a", "scenario": str(FULL_N2), "paper": {"source": "x"}}]},
            "cases[0].paper",
            "value, a text",
        ),
        ({"overrides": {"network": "x.yaml"}}, "overrides.network", "ideal network"),
        ({"overrides": {"seed": 3}}, "overrides.seed", "cannot be overridden"),
        ({"quick": {"cases": ["N=9"]}}, "quick.cases[0]", "no case labelled"),
        ({"quick": {"resolution": 8}}, "quick.resolution", "whole number"),
        ({"quick": {"domains": 4}}, "quick.domains", "unknown key"),
        ({"overrides": {"domains": 2}}, "cases", "case 'N=2' at payload = 0: "),
    ],
)
def test_spec_errors_name_file_and_field(tmp_path: Path, body: dict[str, Any], field: str, reason: str) -> None:
    path = write_spec(tmp_path, **body)
    with pytest.raises(ConfigError) as err:
        load_study(path)
    assert err.value.file == str(path)
    assert err.value.field == field
    assert reason in err.value.reason


def test_bad_spec_exits_2_and_names_the_field(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_spec(tmp_path, resolution=-1)
    assert coloco_main(["study", str(path), "--out", str(tmp_path / "out")]) == 2
    assert f"{path}: resolution: must be > 0" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_shipped_specs_load_with_and_without_quick() -> None:
    for name, n_cases, quick_cases in (("payload", 9, ["N=2"]), ("bar", 8, ["N=2"]),
                                       ("payload-one", 9, ["N=2", "N=2 individual"])):  # fmt: skip
        full, quick = load_study(STUDIES / f"{name}.yaml"), load_study(STUDIES / f"{name}.yaml", quick=True)
        assert len(full.cases) == n_cases and [c.label for c in quick.cases] == quick_cases
        assert dict(full.overrides)["domains"] == 50 and dict(quick.overrides)["domains"] < 50
        assert quick.name == f"{name}-quick" and quick.steps < full.steps


def test_payload_trials_split_or_load_agent_0(tmp_path: Path) -> None:
    split = load_study(write_spec(tmp_path, cases=[{"label": "N=3", "scenario": str(FULL_N3)}]))
    run = trial_run(split, split.cases[0], 34.5, tmp_path)
    assert [a["payload_kg"] for a in run.scenario["agents"]] == pytest.approx([11.5] * 3)
    one = load_study(write_spec(tmp_path, mode="one"))
    run = trial_run(one, one.cases[0], 20, tmp_path)
    assert [a["payload_kg"] for a in run.scenario["agents"]] == [20, 0.0]
    bar = load_study(write_spec(tmp_path, variable="bars.mass_kg", mode=None, hi=30, resolution=0.5,
                                overrides={"domains": 7}))  # fmt: skip
    run = trial_run(bar, bar.cases[0], 4.5, tmp_path)
    assert run.scenario["bars"]["mass_kg"] == 4.5 and run.scenario["domains"] == 7 and run.error is None
    assert Path(run.run_dir) == tmp_path / "runs" / run.key
    assert trial_run(bar, bar.cases[0], 4.5, tmp_path).key == run.key != trial_run(bar, bar.cases[0], 5, tmp_path).key


# -- the bisection -------------------------------------------------------------------------------
def search(b: Bisection, succeeds: Any) -> list[float]:
    values = []
    while (v := b.next_value()) is not None:
        values.append(v)
        b.record(v, succeeds(v))
    return values


@pytest.mark.parametrize(("threshold", "lo", "hi", "res"), [(23.4, 0, 70, 1), (4.6, 0, 30, 0.5), (0.0, 0, 70, 1),
                                                            (69.9, 0, 70, 1), (13.0, 10, 20, 0.25)])  # fmt: skip
def test_bisection_finds_the_threshold(threshold: float, lo: float, hi: float, res: float) -> None:
    b = Bisection(lo, hi, res)
    values = search(b, lambda v: v <= threshold)
    expect = lo + math.floor((threshold - lo) / res + 1e-9) * res  # the largest grid value ≤ threshold
    assert b.verdict == "bracketed"
    assert b.carried == pytest.approx(expect) and b.failing == pytest.approx(expect + res)
    assert values[:2] == [hi, lo]
    assert len(values) <= 2 + math.ceil(math.log2((hi - lo) / res))
    assert len(set(values)) == len(values)


def test_bisection_reports_23_kg_in_9_trials() -> None:
    b = Bisection(0, 70, 1)
    values = search(b, lambda v: v <= 23.4)
    assert (b.carried, b.failing, b.verdict) == (23, 24, "bracketed")
    assert values == [70, 0, 35, 17, 26, 21, 23, 24]  # 2 + ⌈log2 70⌉ = 9 at most


def test_bisection_edges() -> None:
    above = Bisection(0, 70, 1)
    assert search(above, lambda v: True) == [70] and above.verdict == "≥ hi" and above.carried == 70
    below = Bisection(5, 70, 1)
    assert search(below, lambda v: False) == [70, 5] and below.verdict == "< lo" and below.carried is None
    assert below.failing == 5


# -- the study loop with fake trials -------------------------------------------------------------
class FakeTrials:
    """A trial worker: success iff the value ≤ the case's threshold; writes the finished summary as
    execute_run does (so a second study resumes from it); counts its calls."""

    def __init__(self, thresholds: dict[str, float]):
        self.thresholds = thresholds
        self.calls: list[tuple[str, float]] = []

    def __call__(self, run: RunSpec) -> dict[str, Any]:
        case, value = run.extra["case"], run.extra["value"]
        self.calls.append((case, value))
        ok = value <= self.thresholds[case]
        summary = {"success": ok, "fell": [not ok, False], "fall_reasons": ["torso low" if not ok else "", ""],
                   "final_error_m": [0.004, 0.003 if ok else 0.9], "peak_torque_nm": {"knee": 80.0, "hip_pitch": 60.0},
                   "sim_s": 16.0, "sweep": {"key": run.key, "commit": "abc", "wall_s": 1.5}}  # fmt: skip
        Path(run.run_dir).mkdir(parents=True, exist_ok=True)
        (Path(run.run_dir) / SUMMARY).write_text(json.dumps(summary))
        return {"key": run.key, "status": "ok", "summary": summary, "wall_s": 1.5}


def two_case_spec(tmp_path: Path, **body: Any) -> Path:
    cases = [{"label": "N=2", "scenario": str(FULL_N2), "paper": {"value": 20, "source": "Sec. 6.1.1"}},
             {"label": "N=3", "scenario": str(FULL_N3), "paper": {"text": "something"}}]  # fmt: skip
    return write_spec(tmp_path, cases=cases, **body)


def test_study_runs_cases_resumes_and_writes_outputs(tmp_path: Path) -> None:
    spec = load_study(two_case_spec(tmp_path))
    out = tmp_path / "out"
    fake = FakeTrials({"N=2": 23.4, "N=3": 40.0})
    result = run_study(spec, out, InlineExecutor(fake), log=io.StringIO())
    assert result.bisections["N=2"].carried == 23 and result.bisections["N=3"].carried == 40
    assert len(fake.calls) == result.executed == len(result.trials) and result.resumed == 0
    assert {c for c, _ in fake.calls} == {"N=2", "N=3"}
    info = write_study(out, spec, result, "coloco study t")
    data = json.loads((out / "results.json").read_text())
    assert [c["carried"] for c in data["cases"]] == [23, 40] and data["cases"][0]["ratio_to_paper"] == 23 / 20
    assert len(data["trials"]) == info["trials"] == len(fake.calls)
    failing = next(t for t in data["trials"] if not t["success"])
    assert failing["fell"] and failing["fall_reasons"] == ["agent 1: torso low"] and failing["max_final_error_m"] == 0.9
    md = (out / "results.md").read_text()
    assert "| N=2 | full-n2.yaml |  | **23 kg** | 24 kg | 20 kg (Sec. 6.1.1) | 1.15 |" in md
    assert "![fig-t](fig-t.png)" in md and (out / "fig-t.png").stat().st_size > 0
    assert len((out / "results.csv").read_text().splitlines()) == len(fake.calls) + 1

    again = FakeTrials(fake.thresholds)
    second = run_study(spec, out, InlineExecutor(again), log=io.StringIO())
    assert again.calls == [] and second.executed == 0 and second.resumed == len(fake.calls)
    assert second.bisections["N=2"].carried == 23
    forced = FakeTrials(fake.thresholds)
    run_study(spec, out, InlineExecutor(forced), force=True, log=io.StringIO())
    assert len(forced.calls) == len(fake.calls)


def test_cases_that_need_the_same_trial_share_one_run(tmp_path: Path) -> None:
    cases = [{"label": "a", "scenario": str(FULL_N2)}, {"label": "b", "scenario": str(FULL_N2)}]
    spec = load_study(write_spec(tmp_path, cases=cases))
    fake = FakeTrials({"a": 23.4, "b": 23.4})
    result = run_study(spec, tmp_path / "out", InlineExecutor(fake), log=io.StringIO())
    assert result.bisections["a"].carried == result.bisections["b"].carried == 23
    assert len(fake.calls) == 8 and result.shared == 8 and len(result.trials) == 16


def test_a_trial_that_raises_counts_as_a_failure(tmp_path: Path) -> None:
    spec = load_study(write_spec(tmp_path, lo=10))

    def broken(run: RunSpec) -> dict[str, Any]:
        return {"key": run.key, "status": "error", "error": "RuntimeError: boom", "wall_s": 0.0}

    result = run_study(spec, tmp_path / "out", InlineExecutor(broken), log=io.StringIO())
    assert result.bisections["N=2"].verdict == "< lo" and result.failed == 2
    assert [t["status"] for t in result.trials] == ["error", "error"]


# -- the docs/RESULTS.md generator ---------------------------------------------------------------
def test_results_doc_from_fabricated_folders(tmp_path: Path) -> None:
    spec = load_study(two_case_spec(tmp_path))
    result = run_study(spec, tmp_path / "studies" / "t", InlineExecutor(FakeTrials({"N=2": 23.4, "N=3": 40})),
                       log=io.StringIO())  # fmt: skip
    write_study(tmp_path / "studies" / "t", spec, result, "coloco study t.yaml")
    sweep = tmp_path / "sweeps" / "s"
    sweep.mkdir(parents=True)
    (sweep / "sweep.json").write_text(json.dumps({"command": "coloco sweep s.yaml", "commit": "1234567890abcdef",
                                                  "wall_s": 42.0, "rows": 3, "executed": 2}))  # fmt: skip
    (sweep / "results.md").write_text(
        "# Sweep `s`\n\n- stuff\n\n## Per grid point (over seeds)\n\n| a | b |\n"
        "|---|---|\n| 1 | 2 |\n\n## Figures\n\n![fig](fig-x.png)\n\n## Runs\n\n"
        "| secret run table |\n"
    )
    notes = tmp_path / "notes"
    notes.mkdir()
    (notes / "s.md").write_text("Hand-written commentary on s.\n")
    (notes / "intro.md").write_text("The intro.\n")
    registry = tmp_path / "report.yaml"
    registry.write_text(yaml.safe_dump({"root": ".", "notes": "notes", "sections": [
        {"id": "t", "title": "The study", "command": "coloco study t.yaml", "out": "studies/t", "claim": "20 kg"},
        {"id": "missing", "title": "Not yet", "command": "coloco study m.yaml", "out": "studies/m"},
        {"id": "s", "title": "The sweep", "command": "coloco sweep s.yaml", "out": "sweeps/s"},
    ]}, sort_keys=False))  # fmt: skip
    text = results_doc(registry, tmp_path / "docs" / "RESULTS.md")
    assert text.index("## The study") < text.index("## Not yet") < text.index("## The sweep")
    assert "*Not run yet: `studies/m/` holds no results; `coloco study m.yaml` writes them.*" in text
    assert "| N=2 | full-n2.yaml |  | **23 kg** | 24 kg |" in text and "**Paper:** 20 kg" in text
    assert "![fig-t](../studies/t/fig-t.png)" in text and "![fig](../sweeps/s/fig-x.png)" in text
    assert "| 1 | 2 |" in text and "secret run table" not in text
    assert "Hand-written commentary on s." in text and "The intro." in text
    assert "| The sweep | `coloco sweep s.yaml` | `1234567890ab` | 42 s | 3 rows, 2 runs |" in text
    assert "| Not yet | `coloco study m.yaml` |  |  | not run |" in text
    assert f"| {len(result.trials)} trials |" in text


def test_report_registry_errors_name_the_field(tmp_path: Path) -> None:
    registry = tmp_path / "report.yaml"
    registry.write_text(yaml.safe_dump({"sections": [{"id": "Bad Id", "title": "x", "command": "c", "out": "o"}]}))
    with pytest.raises(ConfigError) as err:
        results_doc(registry, tmp_path / "RESULTS.md")
    assert err.value.field == "sections[0].id"


def test_shipped_registry_lists_every_section() -> None:
    text = results_doc(STUDIES / "report.yaml", ROOT / "docs" / "RESULTS.md")
    for section in ("Reduced order", "payload", "bars", "ground height", "Communication effects"):
        assert section in text


# -- one real quick study ------------------------------------------------------------------------
@pytest.mark.slow
def test_quick_full_order_study_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """N = 2, 3 domains, payload 200 kg (100 kg on each torso: falls) then 0 kg: two real co-simulation trials."""
    path = write_spec(tmp_path, overrides={"domains": 3}, lo=0, hi=200, resolution=200)
    out = tmp_path / "out"
    assert coloco_main(["study", str(path), "--jobs", "1", "--out", str(out), "--executor", "inline"]) == 0
    data = json.loads((out / "results.json").read_text())
    assert [t["value"] for t in data["trials"]] == [200, 0]
    for t in data["trials"]:
        assert t["status"] == "ok" and t["sim_s"] > 0 and t["commit"] != "unknown"
        assert t["success"] == (not t["fell"] and max(t["final_error_m"]) <= 0.05)
        assert (Path(t["folder"]) / "summary.json").is_file() and not (Path(t["folder"]) / "log.mcap").exists()
    assert [t["success"] for t in data["trials"]] == [False, True] and data["cases"][0]["carried"] == 0
    assert "N=2:" in capsys.readouterr().out


def test_rerun_time_sums_the_sections_that_ran_and_names_the_others() -> None:
    from coloco.deploy.results_doc import rerun_text

    rows = [{"section": "a", "wall_s": "60.0"}, {"section": "b", "wall_s": "120.0"}, {"section": "c", "wall_s": ""}]
    text = rerun_text(rows)
    assert "2 sections that ran takes about 3 min" in text and text.endswith("Not run yet: c.")


def test_a_case_may_widen_its_own_bracket(tmp_path: Path) -> None:
    spec = load_study(write_spec(tmp_path, cases=[{"label": "a", "scenario": str(FULL_N3)},
                                                  {"label": "b", "scenario": str(FULL_N3), "hi": 120}]))  # fmt: skip
    a, b = spec.cases
    assert (spec.case_hi(a), spec.case_hi(b), spec.top) == (spec.hi, 120, 120)
    bad = write_spec(tmp_path, cases=[{"label": "a", "scenario": str(FULL_N3), "hi": spec.lo}])
    with pytest.raises(ConfigError, match=r"cases\[0\]\.hi"):
        load_study(bad)


@pytest.mark.slow
def test_sigterm_stops_a_study_with_what_finished_and_the_rerun_completes_it(tmp_path: Path) -> None:
    """A bisection cut off by SIGTERM after its first trial: exit 130, the case marked running, and the
    same command finishes it, reusing that trial."""
    path = write_spec(tmp_path, overrides={"domains": 3}, lo=0, hi=200, resolution=50)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "coloco", "study", str(path), "--jobs", "1", "--out", str(out), "--no-figures"]
    stopped = sigterm_after_first_result(command)
    stdout = stopped.stdout
    assert stopped.returncode == 130, stopped.stderr
    assert "INTERRUPTED: the cases marked 'running' are not done" in stdout and "N=2: running" in stdout
    data = json.loads((out / "results.json").read_text())
    assert data["cases"][0]["verdict"] == "running" and 1 <= len(data["trials"]) < 4
    again = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    done = json.loads((out / "results.json").read_text())
    assert done["cases"][0]["verdict"] != "running" and done["study"]["resumed"] >= 1
