# SPDX-License-Identifier: Apache-2.0
# A CI-sized cut of comms-reduced.yaml (5 runs of paper-n2, 20-35 s on 2 cores): the plain scheme and
# latency compensation at 0 and 20 ms one-way delay (the plain scheme diverges at 20 ms, compensation
# does not), and compensation under 20 % bursty loss (it fails: lost plans).
# Run:  coloco sweep deploy/studies/comms-reduced-quick.yaml --jobs 2      (format: docs/SWEEPS.md)

name: comms-reduced-quick
description: >-
  paper-n2, leader deployment: plain scheme vs latency compensation at 0 and 20 ms one-way delay
  (jitter std 20 %), and latency compensation under 20 % Gilbert-Elliott loss in bursts of 4.
scenario: ../scenarios/paper-n2.yaml
seeds: [0]
keep_logs: false
keep_trajectories: false
network: {jitter_ratio: 0.2, distribution: normal, burst_length: 4}

grid:
  - comms:
      compensated: {predict_stale: true, plan_lead_ms: 30}
      plain: {predict_stale: false, plan_lead_ms: 0}
    net.delay_ms: [0, 20]
  - comms:
      compensated: {predict_stale: true, plan_lead_ms: 30}
    net.loss_model: [gilbert_elliott]
    net.loss: [0.2]
