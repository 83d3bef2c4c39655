# SPDX-License-Identifier: Apache-2.0
# Full order, N = 8 (issue 15): a straight chain of eight 22-DOF agents 1 m apart carrying seven 0.5 kg bars,
# 0.03 m per step over 50 domains (16 000 ticks, 16 s simulated), flat ground, ideal links; the supervisory MPC
# (leader) and the one-step-delay distributed planners (issue 14) on the same chain. Deterministic on ideal links:
# one seed per point. Each run is one process (the memory bus); docs/BENCHMARKS.md has the chain as processes.
# Run:  coloco sweep deploy/studies/full-n8.yaml --jobs 2 --out studies/full-n8
#       (resumable: the same command skips the finished runs; docs/SWEEPS.md)

name: full-n8
description: >-
  Full-order chain of N = 8 agents carrying seven 0.5 kg bars over 50 domains: deployment leader (supervisory
  MPC) vs distributed (one-step-delay local QPs); success, final error, peak / RMS bar force, link drift.
scenario: ../scenarios/full-n8.yaml
seeds: [0]
keep_logs: false
keep_trajectories: false
grid:
  deployment: [leader, distributed]
