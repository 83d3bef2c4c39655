# SPDX-License-Identifier: Apache-2.0
# Unknown terrain (paper Sec. 6.1.2): random step profiles along x, heights drawn from {-2, -1, +1, +2} cm
# on 0.25 m cells from x = 0.6 m, unknown to every controller; N = 2 and N = 3 with 0.5 kg bars, 100
# domains; the supervisory MPC and the individual-MPC baseline. Each seed is one ground profile (the
# terrain's seed follows the run's seed). Paper: 100 profiles, 100 % success with the supervisory MPC,
# the baseline always fails. This file runs 10 profiles per team and controller (40 runs, about 50 min
# on 2 cores); add seeds for the paper's 100.
# Run:  coloco sweep deploy/studies/terrain.yaml --jobs 2 --out studies/terrain      (format: docs/SWEEPS.md)

name: terrain
description: >-
  Success rate on random step terrain ({-2, -1, +1, +2} cm steps, 0.25 m cells, unknown to the
  controllers), 100 domains, N = 2 and N = 3 with 0.5 kg bars: supervisory MPC vs the individual-MPC
  baseline. One ground profile per seed.
scenario: ../scenarios/full-n2.yaml
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
keep_logs: false
keep_trajectories: false
overrides:
  domains: 100
  terrain: {kind: steps, heights_cm: [-2, -1, 1, 2], cell_m: 0.25}
grid:
  scenario: {n2: ../scenarios/full-n2.yaml, n3: ../scenarios/full-n3.yaml}
  controller: [supervisory, individual]
