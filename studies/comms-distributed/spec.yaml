# SPDX-License-Identifier: Apache-2.0
# Communication effects on the distributed deployments (issue 14), reduced order: where the one-step-delay
# protocol (`distributed`) and node-edge ADMM (`admm`) break under delay and loss on the agent <-> agent
# links, beside the leader deployment of comms-reduced.yaml (which breaks at 50 ms one-way delay).
# Blocks 0-3: paper-n2 only (one bar) and 5 seeds per point, 13 points (about 25 s per run on an idle core).
# Blocks 4-12 (session 12): more delays and loss rates, ADMM with fewer iterations and a longer lead, and the
# shipped graph shapes (triangle, star, ring, zig-zag chain) at 0 / 50 / 100 ms and 20 % loss: 64 points x 5
# seeds = 320 runs; the 255 new ones took 3059 s of worker time (--jobs 1-2, 102 of them at load 10-34).
# Run:  coloco sweep deploy/studies/comms-distributed.yaml --jobs 2 --out studies/comms-distributed      (format: docs/SWEEPS.md)

name: comms-distributed
description: >-
  paper-n2 and the graph shapes (triangle, star, ring, zig-zag chain), deployments distributed (one-step
  delay, every sample) and admm (K = 10, or 3 and 5): success rate, final error and tracking versus one-way
  delay on the agent <-> agent links (normal jitter, std 20 % of the delay) and versus loss (Bernoulli or
  Gilbert-Elliott bursts of 4 messages).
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
  # session 12 (issue 14), blocks 4-12, appended so that blocks 0-3 keep their indices and runs:
  # 4. the one-step-delay protocol between 0 and 50 ms and between 100 ms (4/5) and 200 ms (0/5)
  - deployment: [distributed]
    net.delay_ms: [10, 20, 150]
  # 5. loss rates other than 20 % (minimum delay): Bernoulli 5-80 %, bursts of 4 at 40 %
  - deployment: [distributed]
    net.loss_model: [bernoulli]
    net.loss: [0.05, 0.4, 0.6, 0.8]
  - deployment: [distributed]
    net.loss_model: [gilbert_elliott]
    net.loss: [0.4]
  # 7. ADMM (K = 10, lead 30 ms) under Bernoulli loss 5 and 40 %, and at 10 ms (between 0 and 20 ms)
  - deployment: [admm]
    net.loss_model: [bernoulli]
    net.loss: [0.05, 0.4]
  - deployment: [admm]
    net.delay_ms: [10]
  # 9. ADMM with fewer iterations per event, default lead 30 ms: does a smaller K fit in the lead?
  #    (an iteration takes two link hops: 20 ms at 10 ms one-way, so 1 iteration fits in 30 ms, none at 20 ms)
  - deployment: [admm]
    mpc.admm_iterations: [3, 5]
    net.delay_ms: [10, 20]
  # 10. the same with a 70 ms lead (the longest under the 80 ms event period): 3 iterations fit at 10 ms, 1 at 20 ms
  - deployment: [admm]
    mpc.admm_iterations: [3, 5]
    comms.plan_lead_ms: [70]
    net.delay_ms: [10, 20]
  # 11, 12. the shipped graph shapes (one bar per edge): triangle, star, ring, zig-zag chain of 4
  - scenario: &graphs
      triangle-n3: ../scenarios/triangle-n3.yaml
      star-n5: ../scenarios/star-n5.yaml
      ring-n6: ../scenarios/ring-n6.yaml
      coupled-n4: ../scenarios/coupled-n4.yaml
    deployment: [distributed, admm]
    net.delay_ms: [0, 50, 100]
  - scenario: *graphs
    deployment: [distributed, admm]
    net.loss_model: [bernoulli]
    net.loss: [0.2]

figures:
  - {name: fig-delay, x: net.delay_ms, blocks: [0, 1, 2, 4, 8], lines: [deployment, comms.plan_lead_ms], log_x: true,
     title: "comms-distributed: paper-n2 versus one-way delay on the agent links (jitter std 20 %)"}
  - {name: fig-loss, x: net.loss, blocks: [3, 5, 6, 7], lines: [deployment, net.loss_model],
     title: "comms-distributed: paper-n2 versus loss (Bernoulli / Gilbert-Elliott bursts of 4)"}
