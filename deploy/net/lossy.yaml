# SPDX-License-Identifier: Apache-2.0
# A slow, lossy link between the robots and the supervisor: 20 ms +- 5 ms (normal) one-way delay,
# 5 % independent loss, both directions. Onboard links (simhost <-> agent/N) stay ideal.
# Format and formulas: docs/NETWORK.md.

name: lossy
description: 20 ms, normal jitter 5 ms std, 5 % Bernoulli loss, agents <-> supervisor
seed: 1                     # seed of every random draw; same seed => same fates, message by message

links:                      # rules, first match wins; unmatched links are ideal
  - from: "agent/*"         # sender role glob ('*' = within one '/'-chunk)
    to: "supervisor"        # receiver role glob
    delay:
      base_ms: 20           # mean one-way delay, ms of simulated time (1 tick = 1 ms)
      jitter_ms: 5          # normal: standard deviation, ms (truncated at 0, negligible here)
      distribution: normal
    loss: {bernoulli: 0.05} # each message lost independently with probability 0.05

  - from: "supervisor"
    to: "agent/*"
    delay: {base_ms: 20, jitter_ms: 5, distribution: normal}
    loss: {bernoulli: 0.05}
