# SPDX-License-Identifier: Apache-2.0
"""What every world role shares: it owns the clock, takes the agents' commands on
``cmd/agent/*``, and ends the run with a ``status/world`` message saying why."""

from __future__ import annotations

from collections.abc import Sequence

from coloco.bus.keyexpr import covers_any
from coloco.bus.protocol import STATUS_WORLD, WorldStatus, state_key
from coloco.bus.role import NEVER, Publish, Role


class WorldRole(Role):
    """Base of the world roles (``simhost``): outcome bookkeeping and the end of the run."""

    def __init__(self, subscriptions: Sequence[str], n_robots: int, truth_key: str, name: str = "simhost"):
        self.name = name
        self._subscriptions = list(subscriptions)
        self.outcome = "running"
        self.rejected_commands = 0
        self._finished = False
        self._keys = (*(state_key(i + 1) for i in range(n_robots)), truth_key, STATUS_WORLD)  # what it sends on

    def subscriptions(self) -> Sequence[str]:
        return self._subscriptions

    @property
    def finished(self) -> bool:
        return self._finished

    def next_send_tick(self, key: str, tick: int) -> int:
        """Every tick on the agents' states, its truth key and ``status/world``; never on anything else (so an
        agent whose command waits only on plans need not wait for the world's grants to promise it, and the
        supervisor, which hears nothing from it, is granted only from the tick it needs on)."""
        return tick + 1 if covers_any(key, self._keys) else NEVER

    def finish(self, tick: int, outcome: str) -> Publish:
        """End the run after this tick with ``outcome``; the ``status/world`` message to publish."""
        self.outcome = outcome
        self._finished = True
        return Publish(STATUS_WORLD, WorldStatus(tick=tick, outcome=outcome))
