# SPDX-License-Identifier: Apache-2.0
# A CI-sized cut of coupling-full.yaml: N = 2 out of phase, flat ground (so one seed is the whole story),
# 8 domains, network MPC vs the individual baseline, compliant vs locked arms: 4 runs of 2.56 s simulated
# (≈ 95 s each in one process on this 2-core machine at load ≈ 15; well under 2 min for all four with
# --jobs 2 at the load ≈ 4 of the benchmarks, docs/BENCHMARKS.md). Already here the baseline misses with
# locked arms (62 mm, measured before the supervisor-footholds fix of docs/COSIM.md; not rerun) and arrives
# with compliant ones.
# Run:  coloco sweep deploy/studies/coupling-full-quick.yaml --jobs 2      (format: docs/SWEEPS.md)

name: coupling-full-quick
description: >-
  Full-order N = 2 out of phase, 8 domains, flat ground: network MPC vs individual baseline × compliant vs
  locked arms.
scenario: ../scenarios/coupled-full-phase-n2.yaml
seeds: [0]
keep_logs: false
keep_trajectories: false
overrides: {domains: 8}
grid:
  scenario: {phase-n2: ../scenarios/coupled-full-phase-n2.yaml}
  controller: [supervisory, individual]
  wbc.arm: [compliant, locked]
