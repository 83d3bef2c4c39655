# SPDX-License-Identifier: Apache-2.0
# The role sessions (Zenoh clients) on the other lab hosts: they connect to the hub and listen on
# nothing. Read by coloco.bus.zenoh_files.endpoints_from_files(roles=...), on every host that
# serves roles (coloco.deploy.run.processes.serve_remote).

connect:
  endpoints: ["tcp/10.0.0.5:7447"]  # the hub as the role hosts reach it; nothing else is ever dialled
