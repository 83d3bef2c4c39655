# SPDX-License-Identifier: Apache-2.0
# Paper Sec. 6.1.1: the heaviest unknown torso payload a team carries to its targets over 50 domains,
# split equally over the agents' torsos (agents[i].payload_kg), with the supervisory MPC and with the
# individual-MPC baseline. 0.5 kg bars as in the scenario files. Bisection 0-70 kg to 1 kg (≤ 9 trials a case).
# Run:  coloco study deploy/studies/payload.yaml --jobs 2        (≈ 1 h on 2 cores; format: docs/STUDIES.md)
#       coloco study deploy/studies/payload.yaml --quick          (N = 2, 10 domains, 10 kg: < 2 min)

kind: bisect
name: payload
description: >-
  Largest unknown payload (total mass, split equally over the agents' torsos) that the team carries to
  its targets over 50 domains without a fall and within 5 cm: N = 2, 3, 4 with the supervisory MPC and
  with the individual-MPC baseline. The paper's values are 57 / 97 / 137 % of one 35 kg agent.
overrides: {domains: 50}
variable: payload
mode: split
unit: kg
lo: 0
hi: 70
resolution: 1
cases:
  - label: N=2
    scenario: ../scenarios/full-n2.yaml
    paper: {value: 20, text: 57 % of one agent, source: Sec. 6.1.1}
  - label: N=3
    scenario: ../scenarios/full-n3.yaml
    paper: {value: 34, text: 97 % of one agent, source: Sec. 6.1.1}
  - label: N=4
    scenario: ../scenarios/full-n4.yaml
    paper: {value: 48, text: 137 % of one agent, source: Sec. 6.1.1}
  - label: N=2 individual
    scenario: ../scenarios/full-n2.yaml
    overrides: {controller: individual}
    paper: {text: cannot depart from the initial positions, source: Sec. 6.1.1}
  - label: N=3 individual
    scenario: ../scenarios/full-n3.yaml
    overrides: {controller: individual}
    hi: 120  # on the fixed planner it carries the old top of the range (70 kg)
    paper: {text: cannot depart from the initial positions, source: Sec. 6.1.1}
  - label: N=4 individual
    scenario: ../scenarios/full-n4.yaml
    overrides: {controller: individual}
    hi: 120  # on the fixed planner it carries the old top of the range (70 kg)
    paper: {text: cannot depart from the initial positions, source: Sec. 6.1.1}
  - label: N=2 link hold
    scenario: ../scenarios/full-n2.yaml
    overrides: {mpc: {link_hold: 5.0}}
    paper: {value: 20, text: 57 % of one agent, source: Sec. 6.1.1}
  - label: N=3 link hold
    scenario: ../scenarios/full-n3.yaml
    overrides: {mpc: {link_hold: 5.0}}
    hi: 120
    paper: {value: 34, text: 97 % of one agent, source: Sec. 6.1.1}
  - label: N=4 link hold
    scenario: ../scenarios/full-n4.yaml
    overrides: {mpc: {link_hold: 5.0}}
    hi: 120
    paper: {value: 48, text: 137 % of one agent, source: Sec. 6.1.1}
quick:
  cases: [N=2]
  overrides: {domains: 10}
  resolution: 10
