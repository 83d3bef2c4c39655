# SPDX-License-Identifier: Apache-2.0
# A CI-sized cut of comms-full.yaml: full-order N = 2, 8 domains, leader deployment, 0 vs 50 ms one-way delay.
# Run:  coloco sweep deploy/studies/comms-full-quick.yaml --jobs 2      (format: docs/SWEEPS.md)

name: comms-full-quick
description: Full-order N = 2, 8 domains, leader deployment, one-way delay 0 vs 50 ms (jitter 20 %).
scenario: ../scenarios/full-n2.yaml
seeds: [0]
keep_logs: false
keep_trajectories: false
network: {jitter_ratio: 0.2, distribution: normal}
overrides: {domains: 8}
grid:
  net.delay_ms: [0, 50]
