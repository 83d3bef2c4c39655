# SPDX-License-Identifier: Apache-2.0
# Full order where the coupling matters (issue 15): the manoeuvres that load the bars — out of phase
# (N = 2), a turning chain with unequal steps (N = 3), a zig-zag with alternating phases (N = 4), a chain
# turning in place about its centre (N = 3), the paper's heavy bars (4.5 kg per bar; N = 2, 3, 4) — ×
# the planners (the paper's network MPC, the network MPC with link hold 5 rad/s, the individual baseline)
# × arm stiffness (wbc.arm: compliant, stiff, locked; the same gains for every planner of a point).
# A seed matters through the ground: every run walks unknown random ±1 cm steps (0.25 m cells, from
# x = 0.6 m), one profile per seed, 10 seeds per point, so each point is a rate with a Wilson interval.
# 7 scenarios × 3 planners × 3 arms × 10 seeds = 630 runs of 20 domains: about 2 core-days on this
# machine (full order at RTF ≈ 0.1-0.3 on a loaded 2-core box); a larger machine with --jobs N.
# Run:  coloco sweep deploy/studies/coupling-full.yaml --jobs 2 --out studies/coupling-full     (docs/SWEEPS.md)

name: coupling-full
description: >-
  Full-order coupled manoeuvres (out of phase, turning chain, zig-zag, turn in place, heavy bars) on 10
  unknown ±1 cm step profiles each: network MPC vs link hold vs the individual baseline, compliant vs stiff vs
  locked arms; success (Wilson 95 %), final error, peak / RMS bar force, link drift, peak leg torque.
scenario: ../scenarios/coupled-full-phase-n2.yaml
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
keep_logs: false
keep_trajectories: false
overrides:
  terrain: {kind: steps, heights_cm: [-1.0, 1.0], cell_m: 0.25, start_x: 0.6}
grid:
  - scenario: &manoeuvres
      phase-n2: ../scenarios/coupled-full-phase-n2.yaml
      steps-n3: ../scenarios/coupled-full-steps-n3.yaml
      zigzag-n4: ../scenarios/coupled-full-n4.yaml
      turn-n3: ../scenarios/turn-full-n3.yaml
      heavy-n2: ../scenarios/heavy-full-n2.yaml
      heavy-n3: ../scenarios/heavy-full-n3.yaml
      heavy-n4: ../scenarios/heavy-full-n4.yaml
    controller: [supervisory, individual]
    wbc.arm: [compliant, stiff, locked]
  - scenario: *manoeuvres
    controller: [supervisory]
    mpc: {link-hold: {link_hold: 5.0}}
    wbc.arm: [compliant, stiff, locked]
figures:
  - {kind: outcomes}
