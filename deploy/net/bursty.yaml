# SPDX-License-Identifier: Apache-2.0
# Bursty loss between the robots and the supervisor (Gilbert-Elliott): the link alternates
# between a good state (nothing lost) and a bad state (everything lost). With p = 0.02 and r = 0.3
# the long-run loss rate is p/(p+r) = 6.25 %, in bursts of 1/r = 3.3 messages on average, one
# burst every 1/p + 1/r = 53 messages. Onboard links stay ideal. Format: docs/NETWORK.md.

name: bursty
description: 10 ms +- 3 ms, Gilbert-Elliott loss 6.25 % in bursts of 3.3 messages, agents <-> supervisor
seed: 1                     # seed of every random draw; same seed => same fates, message by message

links:                      # rules, first match wins; unmatched links are ideal
  - from: "agent/*"         # sender role glob ('*' = within one '/'-chunk)
    to: "supervisor"        # receiver role glob
    delay:
      base_ms: 10           # mean one-way delay, ms of simulated time (1 tick = 1 ms)
      jitter_ms: 3          # normal: standard deviation, ms
      distribution: normal
    loss:
      gilbert_elliott:      # chain along the successive messages (seq) of each (sender, receiver, key)
        p: 0.02             # P(good -> bad) per message
        r: 0.3              # P(bad -> good) per message
        loss_bad: 1.0       # loss probability in the bad state (netem: 1-h); default 1
        loss_good: 0.0      # loss probability in the good state (netem: 1-k); default 0

  - from: "supervisor"
    to: "agent/*"
    delay: {base_ms: 10, jitter_ms: 3, distribution: normal}
    loss: {gilbert_elliott: {p: 0.02, r: 0.3}}
