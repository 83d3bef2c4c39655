# SPDX-License-Identifier: Apache-2.0
"""Which prediction model should the supervisory MPC use? Accuracy, cost and closed-loop outcome.

For each affine model of :meth:`LIPNetwork.linearize` (``euler`` = paper Eq. 7, ``rk4``,
``zoh``) this prints (1) the one-sample prediction error against the accurate flow (RK4 at
1 ms) at states visited by a closed-loop walk, (2) the CPU time of one linearisation, and
(3) the closed-loop outcome of the shipped reduced-order scenarios, plus the one-domain horizon
(the paper's N_h = n_g) for comparison.

    python benchmarks/bench_discretization.py
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from coloco.deploy import assemble
from coloco.deploy.config.scenario import MPCSpec, load_scenario
from coloco.deploy.records.trajectory import summarize
from coloco.deploy.run.reduced import run_reduced

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("euler", "rk4", "zoh")


def prediction_errors(name: str) -> dict[str, tuple[float, float]]:
    scenario = load_scenario(ROOT / "deploy/scenarios" / f"{name}.yaml")
    record = run_reduced(scenario)
    X, U, _ = record.arrays()
    lip = assemble.network_model(scenario)
    Ts = scenario.gait.sample_time
    ticks = round(Ts / record.dt)
    out = {}
    for m in METHODS:
        errs, cpu = [], []
        for k in range(0, len(U) - ticks, ticks * 3):
            x, u = X[k], U[k]
            u_lin = U[k - 1] if k else u
            c0 = time.process_time()
            A, B, d = lip.linearize(x, u_lin, Ts, m)
            cpu.append(time.process_time() - c0)
            errs.append(np.abs(A @ x + B @ u + d - X[k + ticks]).max())
        out[m] = (float(np.max(errs)), 1e6 * float(np.median(cpu)))
    return out


def main() -> None:
    names = ["paper-n2", "paper-n3", "coupled-phase-n2", "coupled-steps-n3", "coupled-n4"]
    print("one-sample prediction error of x⁺ = A x + B u + d vs. the plant (max over a walk),")
    print("and CPU time per linearisation")
    print(f"{'scenario':<18}" + "".join(f"{m + ' err (m)':>16}{m + ' µs':>10}" for m in METHODS))
    for name in names[:3]:
        errs = prediction_errors(name)
        print(f"{name:<18}" + "".join(f"{errs[m][0]:>16.2e}{errs[m][1]:>10.0f}" for m in METHODS))
    print("\nclosed loop against the continuous plant: max final error (mm) / outcome")
    variants = [(m, 2) for m in METHODS] + [("zoh", 1)]
    print(f"{'scenario':<18}" + "".join(f"{f'{m}, n_h={h}':>22}" for m, h in variants))
    for name in names:
        base = load_scenario(ROOT / "deploy/scenarios" / f"{name}.yaml")
        cells = []
        for m, h in variants:
            variant = dataclasses.replace(base, mpc=MPCSpec(discretization=m, horizon_domains=h))
            s = summarize(variant, run_reduced(variant))
            err = max(s["final_error_m"]) * 1e3
            tag = "ok" if s["converged"] else f"FAIL({s['qp_failures']} qp)"
            cells.append(f"{err:>12.1f} {tag:>9}" if err < 1e5 else f"{'diverged':>12} {tag:>9}")
        print(f"{name:<18}" + "".join(f"{c:>22}" for c in cells))


if __name__ == "__main__":
    main()
