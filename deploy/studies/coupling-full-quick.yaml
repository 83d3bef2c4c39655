# SPDX-License-Identifier: Apache-2.0
# A CI-sized cut of coupling-full.yaml: N = 2 out of phase and N = 2 with the paper's 4.5 kg bar, flat
# ground (so one seed is the whole story), 8 domains, network MPC vs the individual baseline, compliant vs
# locked arms: 8 runs, about 1-2 min on 2 cores.
# Run:  coloco sweep deploy/studies/coupling-full-quick.yaml --jobs 2      (format: docs/SWEEPS.md)

name: coupling-full-quick
description: >-
  Full-order N = 2, 8 domains, flat ground: out of phase and 4.5 kg bar × network MPC vs individual baseline ×
  compliant vs locked arms.
scenario: ../scenarios/coupled-full-phase-n2.yaml
seeds: [0]
keep_logs: false
keep_trajectories: false
overrides: {domains: 8}
grid:
  scenario:
    phase-n2: ../scenarios/coupled-full-phase-n2.yaml
    heavy-n2: ../scenarios/heavy-full-n2.yaml
  controller: [supervisory, individual]
  wbc.arm: [compliant, locked]
