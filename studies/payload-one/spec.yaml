# SPDX-License-Identifier: Apache-2.0
# The payload study with the whole mass on ONE agent's torso (agents[0].payload_kg; full-n2-payload20 is a
# point of it): an unequally loaded team, where the loaded agent lags and the bar carries the difference —
# the case in which the interaction forces the supervisory MPC plans for matter (with the load split
# equally, a symmetric team's links stay at rest and both controllers plan alike; payload.yaml).
# Supervisory MPC (the paper's network and with the link hold) vs the individual-MPC baseline, N = 2, 3 and 4,
# 0.5 kg bars, 50 domains, 0-50 kg to 1 kg.
# Run:  coloco study deploy/studies/payload-one.yaml --jobs 2      (≈ 45 min on 2 cores; format: docs/STUDIES.md)

kind: bisect
name: payload-one
description: >-
  Largest unknown payload on agent 1's torso alone (the others unloaded) that the team carries to its
  targets over 50 domains without a fall and within 5 cm: N = 2, 3 and 4, supervisory MPC vs the
  individual-MPC baseline. The paper does not say how its payloads were placed on the torsos.
overrides: {domains: 50}
variable: payload
mode: one
unit: kg
lo: 0
hi: 50
resolution: 1
cases:
  - label: N=2
    scenario: ../scenarios/full-n2.yaml
    paper: {value: 20, text: 57 % of one agent (placement not stated), source: Sec. 6.1.1}
  - label: N=3
    scenario: ../scenarios/full-n3.yaml
    paper: {value: 34, text: 97 % of one agent (placement not stated), source: Sec. 6.1.1}
  - label: N=4
    scenario: ../scenarios/full-n4.yaml
    paper: {value: 48, text: 137 % of one agent (placement not stated), source: Sec. 6.1.1}
  - label: N=2 individual
    scenario: ../scenarios/full-n2.yaml
    overrides: {controller: individual}
    paper: {text: cannot depart from the initial positions, source: Sec. 6.1.1}
  - label: N=3 individual
    scenario: ../scenarios/full-n3.yaml
    overrides: {controller: individual}
    paper: {text: cannot depart from the initial positions, source: Sec. 6.1.1}
  - label: N=4 individual
    scenario: ../scenarios/full-n4.yaml
    overrides: {controller: individual}
    paper: {text: cannot depart from the initial positions, source: Sec. 6.1.1}
  - label: N=2 link hold
    scenario: ../scenarios/full-n2.yaml
    overrides: {mpc: {link_hold: 5.0}}
    paper: {value: 20, text: 57 % of one agent (placement not stated), source: Sec. 6.1.1}
  - label: N=3 link hold
    scenario: ../scenarios/full-n3.yaml
    overrides: {mpc: {link_hold: 5.0}}
    paper: {value: 34, text: 97 % of one agent (placement not stated), source: Sec. 6.1.1}
  - label: N=4 link hold
    scenario: ../scenarios/full-n4.yaml
    overrides: {mpc: {link_hold: 5.0}}
    paper: {value: 48, text: 137 % of one agent (placement not stated), source: Sec. 6.1.1}
quick:
  cases: [N=2, N=2 individual]
  overrides: {domains: 10}
  resolution: 10
