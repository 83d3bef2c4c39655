# SPDX-License-Identifier: Apache-2.0
# Communication effects on the reduced-order co-simulation: where each configuration breaks down.
# One-way delay (0 ... 200 ms, normal jitter of 20 % of the delay) and loss (0 ... 40 %, independent
# or in Gilbert-Elliott bursts of 4 messages) on every wireless link (agents <-> supervisor in the
# leader deployment, agent <-> agent in the homogeneous one), for the paper's N = 2 and N = 3
# scenarios, leader vs homogeneous deployment, latency compensation vs the plain scheme; and, in the
# leader deployment, how far latency compensation reaches as its planning lead grows.
# Run:  coloco sweep deploy/studies/comms-reduced.yaml --jobs 2 --out studies/comms-reduced      (format: docs/SWEEPS.md)

name: comms-reduced
description: >-
  Success rate, arrival time and COM tracking error of the reduced-order co-simulation versus
  one-way delay (normal jitter, std 20 % of the delay) and versus loss (Bernoulli or Gilbert-Elliott
  bursts of 4 messages) on the wireless links; N = 2 and 3; leader vs homogeneous deployment;
  latency compensation (predict_stale, plan_lead_ms 30) vs the plain scheme.
scenario: ../scenarios/paper-n2.yaml
seeds: [0, 1, 2]
keep_logs: false            # ~1.7 MB per run; the summaries hold every number of the tables
keep_trajectories: false

network:                    # the template every run's profile is made from (net.* axes override it)
  jitter_ratio: 0.2         # jitter std = 0.2 x delay_ms
  distribution: normal
  burst_length: 4           # Gilbert-Elliott: mean burst of consecutive losses, messages

grid:
  # 1. delay, no loss
  - scenario: {n2: ../scenarios/paper-n2.yaml, n3: ../scenarios/paper-n3.yaml}
    deployment: [leader, homogeneous]
    comms:
      compensated: {predict_stale: true, plan_lead_ms: 30}
      plain: {predict_stale: false, plan_lead_ms: 0}
    net.delay_ms: [0, 10, 20, 50, 100, 200]
  # 2. loss, minimum delay (1 tick); loss 0 is the same run as delay 0 above (run once)
  - scenario: {n2: ../scenarios/paper-n2.yaml, n3: ../scenarios/paper-n3.yaml}
    deployment: [leader, homogeneous]
    comms:
      compensated: {predict_stale: true, plan_lead_ms: 30}
      plain: {predict_stale: false, plan_lead_ms: 0}
    net.loss_model: [bernoulli, gilbert_elliott]
    net.loss: [0, 0.05, 0.1, 0.2, 0.4]
  # 3. how far latency compensation reaches in the leader deployment: planning lead vs delay
  #    (plan_lead_ms 30 is the same run as 'compensated' in block 1: run once)
  - scenario: {n2: ../scenarios/paper-n2.yaml, n3: ../scenarios/paper-n3.yaml}
    deployment: [leader]
    comms.predict_stale: [true]
    comms.plan_lead_ms: [30, 60, 120, 240]
    net.delay_ms: [20, 50, 100, 200]

figures:
  - {name: fig-delay, x: net.delay_ms, blocks: [0], columns: scenario, lines: [deployment, comms], log_x: true,
     title: "comms-reduced: versus one-way delay (jitter std 20 %)"}
  - {name: fig-loss, x: net.loss, columns: scenario, lines: [deployment, comms, net.loss_model],
     title: "comms-reduced: versus loss rate (Bernoulli / Gilbert-Elliott bursts of 4)"}
  - {name: fig-lead, x: net.delay_ms, blocks: [2], columns: scenario, lines: [comms.plan_lead_ms], log_x: true,
     title: "comms-reduced: leader deployment, planning lead vs one-way delay"}
