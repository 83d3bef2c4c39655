# SPDX-License-Identifier: Apache-2.0
# A CI-sized cut of terrain.yaml: N = 2, two ground profiles, 10 domains (the steps start at x = 0.6 m, so
# the front feet reach the first cell in the last trot domains), both controllers.
# Run:  coloco sweep deploy/studies/terrain-quick.yaml --jobs 2      (format: docs/SWEEPS.md)

name: terrain-quick
description: >-
  N = 2 on random step terrain, 2 profiles, 10 domains: supervisory MPC vs the individual baseline.
scenario: ../scenarios/full-n2.yaml
seeds: [1, 2]
keep_logs: false
keep_trajectories: false
overrides:
  domains: 10
  terrain: {kind: steps, heights_cm: [-2, -1, 1, 2], cell_m: 0.25}
grid:
  controller: [supervisory, individual]
