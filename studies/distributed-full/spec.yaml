# SPDX-License-Identifier: Apache-2.0
# Full-order distributed planning (issue 14): the one-step-delay protocol (each agent's own local QP, its
# neighbours' predictions over the agent <-> agent links) against the leader (the supervisory MPC) on the same
# scenario: N = 2, 3, 4 straight walks and a rigid triangle carrying a frame of three bars (a cycle), 50 domains
# each (16 s simulated), flat ground, ideal links. A flat run on ideal links is deterministic: one seed per point.
# 8 runs in one process each (the memory bus): the leader's took 45-64 s each at load 2-3.5 (rerun after the
# footholds fix; 677-1264 s at load 12-24 before) on this shared 2-core machine, the distributed ones 111-381 s
# at load 6-11. The ADMM block (session 12) took 263-311 s a run at load 9-20.
# Run:  coloco sweep deploy/studies/distributed-full.yaml --jobs 2 --out studies/distributed-full
#       (resumable: the same command skips the finished runs; docs/SWEEPS.md)

name: distributed-full
description: >-
  Full-order N = 2, 3, 4 straight walks and the triangle (N = 3 cycle) carrying 0.5 kg bars over 50 domains:
  deployment leader (supervisory MPC) vs distributed (one-step-delay local QPs) vs node-edge consensus ADMM
  (K = 10 iterations per event over the agent links); success, final error, peak / RMS bar force,
  link drift, per-agent planning time.
scenario: ../scenarios/distributed-full-n2.yaml
seeds: [0]
keep_logs: false
keep_trajectories: false
grid:
  - scenario:
      n2: ../scenarios/distributed-full-n2.yaml
      n3: ../scenarios/distributed-full-n3.yaml
      n4: ../scenarios/distributed-full-n4.yaml
      triangle: ../scenarios/triangle-full-n3.yaml
    deployment: [leader, distributed]
  # node-edge consensus ADMM (session 12): K = 10 iterations per event inside the 30 ms lead, an event once per
  # domain, the nodes planning without bar forces (the full-order defaults; docs/SUPERVISOR.md "Full order")
  - scenario: &four
      n2: ../scenarios/distributed-full-n2.yaml
      n3: ../scenarios/distributed-full-n3.yaml
      n4: ../scenarios/distributed-full-n4.yaml
      triangle: ../scenarios/triangle-full-n3.yaml
    deployment: [admm]
  # ADMM with an event every sample (the reduced-order cadence) instead of once per domain (session 12): once per
  # domain the triangle fell at 15.75 s, its residuals growing from domain 15; every sample held it in a trial
  - scenario: *four
    deployment: [admm]
    mpc: {every-sample: {admm_event_samples: 1}}
