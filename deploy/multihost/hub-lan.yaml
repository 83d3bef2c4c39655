# SPDX-License-Identifier: Apache-2.0
# The hub (the launcher's Zenoh router) on one lab host, plain TCP on the lab network.
# Zenoh configuration layout; read by coloco.bus.zenoh_files.endpoints_from_files(hub=...).
# Every key not set here keeps coloco's closed default (bus/zenoh_config.py): multicast and gossip
# scouting off, shared memory off, 3 s link lease. Replace 10.0.0.5 with the hub host's address.

listen:
  endpoints: ["tcp/10.0.0.5:7447"]  # this address only: never tcp/[::] or 0.0.0.0 (every interface)
