# SPDX-License-Identifier: Apache-2.0
# A good Wi-Fi link between the robots and the supervisor: a few ms of delay with a right-skewed
# queueing jitter, ~1 % independent loss, rare duplicates. The onboard links (simhost <-> agent/N)
# match no rule and stay ideal. Format and formulas: docs/NETWORK.md.

name: wifi-like
description: 2 ms + exponential 2 ms mean jitter, 1 % Bernoulli loss, 0.1 % duplicates, agents <-> supervisor
seed: 1                     # seed of every random draw; same seed => same fates, message by message

links:                      # rules, first match wins; unmatched links are ideal
  - from: "agent/*"         # sender role glob: '*' = within one '/'-chunk, '**' = any chunks
    to: "supervisor"        # receiver role glob
    key: "**"               # relative key glob (e.g. "state/**"); "**" = every key (the default)
    delay:
      base_ms: 2            # minimum one-way delay, ms of simulated time (1 tick = 1 ms)
      jitter_ms: 2          # exponential: mean extra delay (= its std), ms => mean 4 ms
      distribution: exponential
    loss: {bernoulli: 0.01} # each message lost independently with probability 0.01
    duplicate: 0.001        # probability that a delivered message arrives a second time

  - from: "supervisor"      # the same model downlink
    to: "agent/*"
    delay: {base_ms: 2, jitter_ms: 2, distribution: exponential}
    loss: {bernoulli: 0.01}
    duplicate: 0.001
