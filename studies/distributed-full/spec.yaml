# SPDX-License-Identifier: Apache-2.0
# Full-order distributed planning (issue 14): the one-step-delay protocol (each agent's own local QP, its
# neighbours' predictions over the agent <-> agent links) against the leader (the supervisory MPC) on the same
# scenario: N = 2, 3, 4 straight walks and a rigid triangle carrying a frame of three bars (a cycle), 50 domains
# each (16 s simulated), flat ground, ideal links. A flat run on ideal links is deterministic: one seed per point.
# 19 runs in one process each (the memory bus): the leader's took 45-64 s each at load 2-3.5 (rerun after the
# footholds fix; 677-1264 s at load 12-24 before) on this shared 2-core machine, the distributed ones 111-381 s
# at load 6-11. The ADMM blocks (session 12): 32-58 s a run once per domain, 66-111 s every sample, at load 2-4.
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
  # node-edge consensus ADMM (session 12): K = 10 iterations per event inside the 30 ms lead, the nodes planning
  # without bar forces (the full-order default; docs/SUPERVISOR.md "Full order"), an event once per domain (the
  # first full-order default: the triangle fell at 15.75 s, its residuals growing from domain 15) ...
  - scenario: &four
      n2: ../scenarios/distributed-full-n2.yaml
      n3: ../scenarios/distributed-full-n3.yaml
      n4: ../scenarios/distributed-full-n4.yaml
      triangle: ../scenarios/triangle-full-n3.yaml
    deployment: [admm]
    mpc: {once-per-domain: {admm_event_samples: 4, admm_dual_carry: 1}}
  # ... and every sample (the default in both worlds since: all four arrive); both blocks with the duals carried
  # over from event to event (the full-order default until session 14)
  - scenario: *four
    deployment: [admm]
    mpc: {every-sample: {admm_event_samples: 1, admm_dual_carry: 1}}
  # the triangle walked twice as long (100 domains, 32 s; session 13): with every-sample events its ADMM residuals
  # grow too, more slowly than once per domain — does it last? (ADMM with its duals carried: it falls at 19.5 s)
  - scenario: {triangle: ../scenarios/triangle-full-n3.yaml}
    domains: [100]
    deployment: [leader, distributed]
  - scenario: {triangle: ../scenarios/triangle-full-n3.yaml}
    domains: [100]
    deployment: [admm]
    mpc: {every-sample: {admm_event_samples: 1, admm_dual_carry: 1}}
  # the duals reset at every event (session 14: mpc.admm_dual_carry 0, the full-order default since; carried over,
  # the triangle's grew about twofold every four domains until it fell): the four at 50 domains and the triangle
  # at 100, events every sample
  - scenario: *four
    deployment: [admm]
    mpc: &reset {duals-reset: {admm_event_samples: 1, admm_dual_carry: 0}}
  - scenario: {triangle: ../scenarios/triangle-full-n3.yaml}
    domains: [100]
    deployment: [admm]
    mpc: *reset
