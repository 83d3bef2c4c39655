# SPDX-License-Identifier: Apache-2.0
"""Full-order robustness studies (paper Sec. 6.1): unknown step terrain and unknown torso payloads.

Terrain: for each team (``full-n2``, ``full-n3``) and each seed, a random step profile along x
(0.25 m cells, heights drawn from ±1/±2 cm, :mod:`coloco.simhost.terrain`) replaces flat
ground; success = no fall and every final COM within 5 cm of its target (``run_fullorder``).

Payload: bisection (``--payload-resolution`` kg) of the largest unknown torso payload a team
carries to its targets, between a mass known to succeed (``--payload-lo``) and one assumed to
fail (``--payload-hi``; checked first). ``--payload-mode one`` puts the whole mass on agent 0's
torso (as ``full-n2-payload20``), ``split`` divides it equally among the agents.

Prints Markdown tables. At most ``--jobs`` simulations at once (one process each)::

    python benchmarks/study_robustness.py terrain --teams full-n2 full-n3 --seeds 1-8 --domains 30
    python benchmarks/study_robustness.py payload --teams full-n2 --domains 20 --payload-lo 20 --payload-hi 40
"""

from __future__ import annotations

import argparse
import copy
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import yaml

SCENARIOS = Path(__file__).resolve().parents[1] / "deploy" / "scenarios"


def scenario_data(team: str, domains: int) -> dict[str, Any]:
    """The YAML data of ``deploy/scenarios/<team>.yaml`` with ``domains`` domains."""
    data = yaml.safe_load((SCENARIOS / f"{team}.yaml").read_text())
    data["domains"] = domains
    return data


def run(data: dict[str, Any]) -> dict[str, Any]:
    """Run one full-order scenario (in a worker process); the summary keys this study reports."""
    from coloco.deploy.fullorder import run_fullorder
    from coloco.deploy.scenario import parse_scenario

    s = run_fullorder(parse_scenario(data, f"<{data['name']}>")).summary
    payload = [a.get("payload_kg", 0.0) for a in data["agents"]]
    print(f"{data['name']} terrain={data.get('terrain')} payload={payload}: success={s['success']} "
          f"{[r for r in s['fall_reasons'] if r]}", file=sys.stderr, flush=True)
    return {"success": s["success"], "fell": any(s["fell"]), "reasons": [r for r in s["fall_reasons"] if r],
            "error_mm": 1e3 * max(s["final_error_m"]), "sim_s": s["sim_s"],
            "knee": s["peak_torque_nm"]["knee"], "hip_pitch": s["peak_torque_nm"]["hip_pitch"]}  # fmt: skip


def terrain_case(team: str, domains: int, seed: int, heights_cm: list[float], controller: str) -> dict[str, Any]:
    data = scenario_data(team, domains)
    data["terrain"] = {"kind": "steps", "heights_cm": heights_cm, "seed": seed, "cell_m": 0.25}
    if controller != "supervisory":
        data["controller"] = controller
    return data


def payload_case(team: str, domains: int, mass: float, mode: str, gear_ratio: float | None) -> dict[str, Any]:
    data = copy.deepcopy(scenario_data(team, domains))
    if gear_ratio is not None:  # leg torque limit = gear_ratio × 5 N·m (models/robot.py)
        data["robot"] = {**data.get("robot", {}), "gear_ratio": gear_ratio}
    agents = data["agents"]
    for k, agent in enumerate(agents):
        agent.pop("payload_kg", None)
        share = mass / len(agents) if mode == "split" else (mass if k == 0 else 0.0)
        if share > 0.0:
            agent["payload_kg"] = share
    return data


def outcome(r: dict[str, Any]) -> str:
    """One result as a table cell."""
    if r["success"]:
        return "success"
    return f"fell at {r['sim_s']:.1f} s" if r["fell"] else "off target"


def seeds_arg(text: str) -> list[int]:
    """``"1-8"`` or ``"1,3,5"`` → seeds."""
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def study_terrain(args: argparse.Namespace) -> None:
    cases = [(team, seed) for team in args.teams for seed in args.seeds]
    with ProcessPoolExecutor(args.jobs) as pool:
        futures = [pool.submit(run, terrain_case(team, args.domains, seed, args.heights_cm, args.controller))
                   for team, seed in cases]  # fmt: skip
        results = [f.result() for f in futures]
    print(f"\nTerrain (steps {args.heights_cm} cm, 0.25 m cells), {args.domains} domains, {args.controller}\n")
    print("| team | seed | outcome | max final error (mm) | peak knee / hip pitch (N·m) | fall reason |")
    print("|---|---|---|---|---|---|")
    for (team, seed), r in zip(cases, results, strict=True):
        print(f"| {team} | {seed} | {outcome(r)} | {r['error_mm']:.1f} | {r['knee']:.1f} / {r['hip_pitch']:.1f} "
              f"| {'; '.join(r['reasons'])} |")
    print()
    print("| team | successes |")
    print("|---|---|")
    for team in args.teams:
        ok = [r["success"] for (t, _), r in zip(cases, results, strict=True) if t == team]
        print(f"| {team} | {sum(ok)} / {len(ok)} |")


def bisect_payload(team: str, domains: int, lo: float, hi: float, resolution: float, mode: str,
                   gear_ratio: float | None) -> list[tuple]:  # fmt: skip
    """Largest successful payload in [lo, hi] to ``resolution`` kg: the trials (mass, result) in order."""
    trials = []
    for mass in (hi, lo):
        r = run(payload_case(team, domains, mass, mode, gear_ratio))
        trials.append((mass, r))
        if mass == hi and r["success"]:
            return trials  # capacity ≥ hi: widen the bracket
    if not trials[-1][1]["success"]:
        return trials  # capacity < lo
    while hi - lo > resolution:
        mid = round(0.5 * (lo + hi) / resolution) * resolution
        mid = min(max(mid, lo + resolution), hi - resolution)
        r = run(payload_case(team, domains, mid, mode, gear_ratio))
        trials.append((mid, r))
        lo, hi = (mid, hi) if r["success"] else (lo, mid)
    return trials


def study_payload(args: argparse.Namespace) -> None:
    with ProcessPoolExecutor(args.jobs) as pool:
        bracket = (args.payload_lo, args.payload_hi, args.payload_resolution)
        futures = [pool.submit(bisect_payload, team, args.domains, *bracket, args.payload_mode, args.gear_ratio)
                   for team in args.teams]  # fmt: skip
        all_trials = [f.result() for f in futures]
    print(f"\nPayload bisection ("
          f"{'all on agent 0' if args.payload_mode == 'one' else 'split equally'}), {args.domains} domains, "
          f"leg torque limit {(args.gear_ratio or 17.5) * 5.0:g} N·m\n")
    print("| team | payload (kg) | outcome | max final error (mm) | peak knee / hip pitch (N·m) | fall reason |")
    print("|---|---|---|---|---|---|")
    for team, trials in zip(args.teams, all_trials, strict=True):
        for mass, r in trials:
            print(f"| {team} | {mass:g} | {outcome(r)} | {r['error_mm']:.1f} | {r['knee']:.1f} / {r['hip_pitch']:.1f} "
                  f"| {'; '.join(r['reasons'])} |")
    print()
    print("| team | largest payload carried (kg) |")
    print("|---|---|")
    for team, trials in zip(args.teams, all_trials, strict=True):
        ok = [m for m, r in trials if r["success"]]
        bad = [m for m, r in trials if not r["success"]]
        best = max(ok) if ok else None
        above = min((m for m in bad if best is None or m > best), default=None)
        carried = f"< {min(bad):g}" if best is None else f"{best:g}"
        print(f"| {team} | {carried}{'' if above is None else f' (fails at {above:g})'} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("study", choices=("terrain", "payload"))
    parser.add_argument("--teams", nargs="+", default=["full-n2", "full-n3"])
    parser.add_argument("--domains", type=int, default=30)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seeds", type=seeds_arg, default=seeds_arg("1-8"))
    parser.add_argument("--heights-cm", type=float, nargs="+", default=[-2.0, -1.0, 1.0, 2.0])
    parser.add_argument("--controller", default="supervisory", choices=("supervisory", "individual"))
    parser.add_argument("--payload-lo", type=float, default=20.0)
    parser.add_argument("--payload-hi", type=float, default=40.0)
    parser.add_argument("--payload-resolution", type=float, default=1.0)
    parser.add_argument("--payload-mode", choices=("one", "split"), default="one")
    parser.add_argument("--gear-ratio", type=float, default=None, help="leg gear ratio (default: the scenario's, 17.5)")
    args = parser.parse_args()
    (study_terrain if args.study == "terrain" else study_payload)(args)


if __name__ == "__main__":
    main()
