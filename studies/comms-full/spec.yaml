# SPDX-License-Identifier: Apache-2.0
# Communication effects on the full-order co-simulation (22-DOF robots in PyBullet, whole-body QP agents
# at 1 kHz): one-way delay with normal jitter (std 20 %) and loss (Bernoulli, or Gilbert-Elliott bursts of
# 4) on the wireless links (agents <-> supervisor, agent <-> agent; the onboard simhost <-> agent links stay
# ideal), N = 2 with and without the unknown 20 kg payload, leader vs homogeneous deployment, latency
# compensation on (predict_stale; the pybullet default lead of 0 ms) vs the plain scheme (without payload):
# delay 0, 10, 20, 50, 100 ms; loss 5, 20, 40 % (Bernoulli) and 20 % in bursts; the leader with its plan made
# 30 ms ahead ('lead30'); the leader with only its uplink (states) or only its downlink (plans) delayed by
# 20, 50, 100 ms; the stale states carried forward with constant acceleration ('const_acc') instead of the
# LIP. And N = 3 (bent line) with prediction at 0 and 100 ms, without and with 20 % loss.
# Issue 14: the distributed deployment (one-step-delay local QPs, no supervisor; only its agent <-> agent links
# carry anything) at N = 2 at 0-400 and 1000 ms, the same losses and 60 / 80 %, N = 3 at 0 / 100 ms without and with 20 % loss, and the
# leader with prediction at 200 ms (blocks 9-16, appended so that the earlier blocks keep their indices and runs);
# node-edge consensus ADMM at 0-50 ms and 20 % loss, and with a 70 ms lead (blocks 17-20, session 13); ADMM at
# 40 and 60 % loss (block 21, session 14).
# 102 grid points × 5 seeds (jitter draws and link fates differ per seed) = 510 runs. Seed 0 of the first 82
# points ran first (4604 s of worker time: 56 s per run). Session 11: 425 of the 510 runs done (the 95 distributed
# runs 72 s each on average at --jobs 2, load 3-20). Session 12: the other 85 (8698 s of worker time, 20 of them
# at load 10-34): all 510 done, every point has five seeds. Session 13: blocks 17-20, ADMM (55 runs, 837 s).
# 113 points x 5 seeds = 565 runs, all done. The points with delay 0 and no loss draw nothing at random
# (seeds made by the same code are the same run to the last digit; the homogeneous seed 0, of an older commit,
# differs from its seeds 1-4 by up to 0.04 mm).
# Run:  coloco sweep deploy/studies/comms-full.yaml --jobs 2 --out studies/comms-full      (docs/SWEEPS.md)

name: comms-full
description: >-
  Full-order N = 2 (0.5 kg bar; with and without an unknown 20 kg payload on agent 1): success, final
  error and COM tracking versus one-way delay (normal jitter 20 %) and loss (Bernoulli, bursts of 4) on
  the wireless links; leader vs homogeneous vs distributed deployment; stale-state prediction on vs off; and N = 3.
scenario: ../scenarios/full-n2.yaml
seeds: [0, 1, 2, 3, 4]
keep_logs: false
keep_trajectories: false
network: {jitter_ratio: 0.2, distribution: normal, burst_length: 4}
grid:
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [leader, homogeneous]
    comms:
      predict: {predict_stale: true}
      plain: {predict_stale: false}
    net.delay_ms: [0, 10, 20, 50, 100]
  - scenario: {n2-payload20: ../scenarios/full-n2-payload20.yaml}
    deployment: [leader, homogeneous]
    comms:
      predict: {predict_stale: true}
    net.delay_ms: [0, 10, 20, 50, 100]
  - scenario: {n2: ../scenarios/full-n2.yaml, n2-payload20: ../scenarios/full-n2-payload20.yaml}
    deployment: [leader, homogeneous]
    comms:
      predict: {predict_stale: true}
    net.loss_model: [bernoulli, gilbert_elliott]
    net.loss: [0.2]
  - scenario: {n2: ../scenarios/full-n2.yaml, n2-payload20: ../scenarios/full-n2-payload20.yaml}
    deployment: [leader, homogeneous]
    comms:
      predict: {predict_stale: true}
    net.loss_model: [bernoulli]
    net.loss: [0.05, 0.4]
  - scenario: {n3: ../scenarios/full-n3.yaml}
    deployment: [leader, homogeneous]
    comms:
      predict: {predict_stale: true}
    net.delay_ms: [0, 100]
    net.loss: [0, 0.2]
  # the plan made 30 ms ahead of each domain (the reduced world's default lead; 0 in the full-order world)
  - scenario: {n2: ../scenarios/full-n2.yaml, n2-payload20: ../scenarios/full-n2-payload20.yaml}
    deployment: [leader]
    comms:
      lead30: {predict_stale: true, plan_lead_ms: 30}
    net.delay_ms: [0, 10, 20, 50, 100]
  # one direction delayed at a time (the other ideal): is it the states' age or the plans' lateness?
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [leader]
    comms:
      predict: {predict_stale: true}
    net.links:
      uplink: [{from: "agent/*", to: supervisor}]
      downlink: [{from: supervisor, to: "agent/*"}]
    net.delay_ms: [20, 50, 100]
  # the stale states carried forward with each robot's last two reports' acceleration instead of the LIP
  - scenario: {n2: ../scenarios/full-n2.yaml, n2-payload20: ../scenarios/full-n2-payload20.yaml}
    deployment: [leader]
    comms:
      const_acc: {predict_stale: true, predict_model: const_acc}
    net.delay_ms: [0, 10, 20, 50, 100]
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [homogeneous]
    comms:
      const_acc: {predict_stale: true, predict_model: const_acc}
    net.delay_ms: [50, 100]
  # the distributed deployment (issue 14; one-step-delay local QPs, once per domain in full order, no supervisor):
  # only the agent <-> agent links carry anything (each agent's prediction, once per domain). No comms axis:
  # predict_stale / predict_model / plan_lead_ms act on the leader's and homogeneous agents' EventPlanner; a
  # distributed agent plans from its own state measured at the event (1 ms lead) and its neighbours' newest
  # predictions as received. Blocks 9-12, after the others so that their indices and keys stay.
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [distributed]
    net.delay_ms: [0, 10, 20, 50, 100, 200]
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [distributed]
    net.loss_model: [bernoulli, gilbert_elliott]
    net.loss: [0.2]
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [distributed]
    net.loss_model: [bernoulli]
    net.loss: [0.05, 0.4]
  - scenario: {n3: ../scenarios/full-n3.yaml}
    deployment: [distributed]
    net.delay_ms: [0, 100]
    net.loss: [0, 0.2]
  # block 13: the leader with prediction at 200 ms, so that leader and distributed meet at the same delays
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [leader]
    comms:
      predict: {predict_stale: true}
    net.delay_ms: [200]
  # block 14: the distributed deployment past one domain (320 ms, its event period): its neighbours' predictions
  # then arrive one event late (two events old)
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [distributed]
    net.delay_ms: [300, 400]
  # blocks 15, 16: where the distributed deployment breaks, if it does (it held every point above, session 11)
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [distributed]
    net.delay_ms: [1000]
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [distributed]
    net.loss_model: [bernoulli]
    net.loss: [0.6, 0.8]
  # blocks 17, 18 (session 13): node-edge consensus ADMM in full order (K = 10 inside the 30 ms lead, every
  # sample, no planned bar forces: docs/SUPERVISOR.md "Full order"), only the agent <-> agent links carrying its
  # targets and iterates: where does it break? (reduced order: from 20 ms, when no iteration fits in the lead)
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [admm]
    net.delay_ms: [0, 10, 20, 50]
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [admm]
    net.loss_model: [bernoulli, gilbert_elliott]
    net.loss: [0.2]
  # block 19: the same loss with events once per domain (ADMM's first full-order default): does the cadence matter?
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [admm]
    mpc: {once-per-domain: {admm_event_samples: 4}}
    net.loss_model: [bernoulli]
    net.loss: [0.2]
  # block 20: a 70 ms lead (the longest under the 80 ms event period) with K = 3, so that iterations fit at
  # 20 ms (one) and 10 ms (three), as they held in reduced order (comms-distributed blocks 9, 10)
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [admm]
    mpc.admm_iterations: [3]
    comms.plan_lead_ms: [70]
    net.delay_ms: [0, 10, 20, 50]
  # block 21 (session 14): ADMM re-sending its lost targets and iterates (mpc.admm_resend, the default since) held
  # 20 % loss, Bernoulli and bursts (5/5 each, against 1/5 and 0/5 when a loss stalled the event): where does it break?
  - scenario: {n2: ../scenarios/full-n2.yaml}
    deployment: [admm]
    net.loss_model: [bernoulli]
    net.loss: [0.4, 0.6]
figures:
  - {name: fig-delay, x: net.delay_ms, blocks: [0, 1, 5, 7, 8, 9, 13, 14, 15, 17], columns: scenario, lines: [deployment, comms], log_x: true,
     title: "comms-full, N = 2: versus one-way delay (jitter std 20 %)"}
  - {name: fig-loss, x: net.loss, blocks: [2, 3, 10, 11, 16, 18, 21], columns: scenario, lines: [deployment, net.loss_model],
     title: "comms-full, N = 2: versus loss (Bernoulli / Gilbert-Elliott bursts of 4), minimum delay"}
  - {name: fig-split, x: net.delay_ms, blocks: [6], lines: [net.links], log_x: true,
     title: "N = 2 leader: only states (uplink) or plans (downlink) delayed"}
  - {name: fig-n3, x: net.delay_ms, blocks: [4, 12], lines: [deployment, net.loss],
     title: "comms-full, N = 3: 0 and 100 ms, without and with 20 % loss"}
  - {kind: outcomes, blocks: [0, 2, 3, 9, 10, 11, 13, 14, 15, 16, 17, 18, 19, 20, 21], name: fig-outcomes,
     title: "comms-full, N = 2 delay (block 0) and loss (blocks 2, 3): every run's outcome, grid point × seed"}
