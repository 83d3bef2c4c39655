# SPDX-License-Identifier: Apache-2.0
# Ideal network: every message delivered once, exactly 1 tick (1 ms of simulated time) after it
# was sent. Same behaviour as running without --net. Format: docs/NETWORK.md.

name: ideal                 # free text, stored in the run log
description: every message delivered once, one tick after it was sent
seed: 0                     # seed of the link randomness (unused here: no rule draws anything)
links: []                   # no rules: every link (sender, receiver, key) is ideal
