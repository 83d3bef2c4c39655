# SPDX-License-Identifier: Apache-2.0
"""coloco: co-simulation of cooperative legged locomotion.

Sub-packages (each a top-level folder of the repository):

- :mod:`coloco.models` — pure computation: interconnected LIP network, gait, footholds,
  support polygons, Bézier curves, robot description.
- :mod:`coloco.supervisor` — the event-based supervisory MPC and the individual-MPC baseline.
- :mod:`coloco.agents` — the per-robot controllers.
- :mod:`coloco.simhost` — the simulated worlds (LIP network, PyBullet).
- :mod:`coloco.bus` — messages, links, transports, logs.
- :mod:`coloco.deploy` — scenario files, runners and the launcher.
"""

__version__ = "0.1.0"
