# SPDX-License-Identifier: Apache-2.0
# Communication effects on the distributed deployments (issue 14), reduced order: where the one-step-delay
# protocol (`distributed`) and node-edge ADMM (`admm`) break under delay and loss on the agent <-> agent
# links, beside the leader deployment of comms-reduced.yaml (which breaks at 50 ms one-way delay).
# paper-n2 only (one bar) and 5 seeds per point, 13 points: a cut sized for ~40 min of one core (about 25 s
# per run on an idle core); a wider grid (delay 10-200 for both, loss 0.05-0.4) is the obvious extension.
# Run:  coloco sweep deploy/studies/comms-distributed.yaml --jobs 2 --out studies/comms-distributed      (format: docs/SWEEPS.md)

name: comms-distributed
description: >-
  paper-n2, deployments distributed (one-step delay, every sample) and admm (K = 10): success rate, final
  error and tracking versus one-way delay on the agent <-> agent links (normal jitter, std 20 % of the
  delay) and versus loss (Bernoulli or Gilbert-Elliott bursts of 4 messages).
scenario: ../scenarios/paper-n2.yaml
seeds: [0, 1, 2, 3, 4]
keep_logs: false
keep_trajectories: false

network:
  jitter_ratio: 0.2
  distribution: normal
  burst_length: 4

grid:
  # 1. delay, no loss (default leads: distributed 1 ms, admm 30 ms)
  - deployment: [distributed]
    net.delay_ms: [0, 50, 100, 200]
  - deployment: [admm]
    net.delay_ms: [0, 20, 50]
  # 2. ADMM with its iterations given most of the domain (250 of 320 ms): one event per domain (since session 9
  #    ADMM plans every sample by default, and a lead must be shorter than the event period)
  - deployment: [admm]
    mpc.admm_event_samples: [4]
    comms.plan_lead_ms: [250]
    net.delay_ms: [50, 100]
  # 3. loss, minimum delay (1 tick)
  - deployment: [distributed, admm]
    net.loss_model: [bernoulli, gilbert_elliott]
    net.loss: [0.2]

figures:
  - {name: fig-delay, x: net.delay_ms, blocks: [0, 1, 2], lines: [deployment, comms.plan_lead_ms], log_x: true,
     title: "comms-distributed: paper-n2 versus one-way delay on the agent links (jitter std 20 %)"}
  - {name: fig-loss, x: net.loss, blocks: [3], lines: [deployment, net.loss_model],
     title: "comms-distributed: paper-n2 versus loss (Bernoulli / Gilbert-Elliott bursts of 4)"}
