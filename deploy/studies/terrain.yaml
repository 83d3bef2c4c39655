# SPDX-License-Identifier: Apache-2.0
# Unknown terrain (paper Sec. 6.1.2): random step profiles along x, heights drawn from {-2, -1, +1, +2} cm
# on 0.25 m cells from x = 0.6 m, unknown to every controller; N = 2 and N = 3 with 0.5 kg bars, 100
# domains; the supervisory MPC and the individual-MPC baseline. Each seed is one ground profile (the
# terrain's seed follows the run's seed). Paper: 100 profiles, 100 % success with the supervisory MPC,
# the baseline always fails. This file lists the paper's 100 profiles (seeds 1-100). Runs start seed by
# seed, so a sweep cut off part-way holds whole profiles, and the same command resumes it (finished runs
# are reused); 100 profiles x 2 teams x 2 controllers take about 8 core-hours here.
# Run:  coloco sweep deploy/studies/terrain.yaml --jobs 2 --out studies/terrain      (format: docs/SWEEPS.md)

name: terrain
description: >-
  Success rate on random step terrain ({-2, -1, +1, +2} cm steps, 0.25 m cells, unknown to the
  controllers), 100 domains, N = 2 and N = 3 with 0.5 kg bars: supervisory MPC vs the individual-MPC
  baseline. One ground profile per seed.
scenario: ../scenarios/full-n2.yaml
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63, 64, 65, 66, 67, 68, 69, 70, 71, 72, 73, 74, 75, 76, 77, 78, 79, 80, 81, 82, 83, 84, 85, 86, 87, 88, 89, 90, 91, 92, 93, 94, 95, 96, 97, 98, 99, 100]
keep_logs: false
keep_trajectories: false
overrides:
  domains: 100
  terrain: {kind: steps, heights_cm: [-2, -1, 1, 2], cell_m: 0.25}
grid:
  scenario: {n2: ../scenarios/full-n2.yaml, n3: ../scenarios/full-n3.yaml}
  controller: [supervisory, individual]
figures:
  - {kind: outcomes, name: fig-outcomes, title: "terrain: every run's outcome (one ground profile per seed)"}
