# SPDX-License-Identifier: Apache-2.0
# Paper Sec. 6.1.1: the heaviest bar between adjacent agents' end effectors (bars.mass_kg, each bar, unknown
# to the controllers) that the team carries to its targets over 50 domains; supervisory MPC and the
# individual-MPC baseline. The paper's 4.5 / 9 / 13.5 kg for N = 2 / 3 / 4 are 4.5 kg per bar (1 / 2 / 3 bars).
# Bisection 0-30 kg to 0.5 kg (≤ 8 trials a case).
# Run:  coloco study deploy/studies/bar.yaml --jobs 2            (format: docs/STUDIES.md)
#       coloco study deploy/studies/bar.yaml --quick              (N = 2, 10 domains, 7.5 kg: < 2 min)

kind: bisect
name: bar
description: >-
  Largest mass of each bar between adjacent end effectors (unknown to the controllers) that the team
  carries to its targets over 50 domains without a fall and within 5 cm: N = 2, 3, 4 (1, 2, 3 bars),
  supervisory MPC and individual-MPC baseline. The paper's totals 4.5 / 9 / 13.5 kg are 4.5 kg per bar.
overrides: {domains: 50}
variable: bars.mass_kg
unit: kg
lo: 0
hi: 30
resolution: 0.5
cases:
  - label: N=2
    scenario: ../scenarios/full-n2.yaml
    paper: {value: 4.5, text: 4.5 kg in all (1 bar), source: Sec. 6.1.1}
  - label: N=3
    scenario: ../scenarios/full-n3.yaml
    paper: {value: 4.5, text: 9 kg in all (2 bars), source: Sec. 6.1.1}
  - label: N=4
    scenario: ../scenarios/full-n4.yaml
    paper: {value: 4.5, text: 13.5 kg in all (3 bars), source: Sec. 6.1.1}
  - label: N=2 individual
    scenario: ../scenarios/full-n2.yaml
    overrides: {controller: individual}
    paper: {text: no robustly stable cooperative locomotion without the supervisory MPC, source: "Sec. 5, Figs. 12-14"}
  - label: N=3 individual
    scenario: ../scenarios/full-n3.yaml
    overrides: {controller: individual}
    paper: {text: no robustly stable cooperative locomotion without the supervisory MPC, source: "Sec. 5, Figs. 12-14"}
  - label: N=4 individual
    scenario: ../scenarios/full-n4.yaml
    overrides: {controller: individual}
    paper: {text: no robustly stable cooperative locomotion without the supervisory MPC, source: "Sec. 5, Figs. 12-14"}
  - label: N=3 link hold
    scenario: ../scenarios/full-n3.yaml
    overrides: {mpc: {link_hold: 5.0}}
    paper: {value: 4.5, text: 9 kg in all (2 bars), source: Sec. 6.1.1}
  - label: N=4 link hold
    scenario: ../scenarios/full-n4.yaml
    overrides: {mpc: {link_hold: 5.0}}
    paper: {value: 4.5, text: 13.5 kg in all (3 bars), source: Sec. 6.1.1}
quick:
  cases: [N=2]
  overrides: {domains: 10}
  resolution: 7.5
