# SPDX-License-Identifier: Apache-2.0
"""What every world role shares: it owns the clock, takes the agents' commands on
``cmd/agent/*``, and ends the run with a ``status/world`` message saying why."""

from __future__ import annotations

from collections.abc import Sequence

from coloco.bus.protocol import STATUS_WORLD, WorldStatus
from coloco.bus.role import Publish, Role


class WorldRole(Role):
    """Base of the world roles (``simhost``): outcome bookkeeping and the end of the run."""

    def __init__(self, subscriptions: Sequence[str], name: str = "simhost"):
        self.name = name
        self._subscriptions = list(subscriptions)
        self.outcome = "running"
        self.rejected_commands = 0
        self._finished = False

    def subscriptions(self) -> Sequence[str]:
        return self._subscriptions

    @property
    def finished(self) -> bool:
        return self._finished

    def finish(self, tick: int, outcome: str) -> Publish:
        """End the run after this tick with ``outcome``; the ``status/world`` message to publish."""
        self.outcome = outcome
        self._finished = True
        return Publish(STATUS_WORLD, WorldStatus(tick=tick, outcome=outcome))
