# SPDX-License-Identifier: Apache-2.0
"""Emissions onto the channels of a ``foxglove.Context`` (an MCAP file, a WebSocket server, or both).

Foxglove message types get the SDK's typed channels (protobuf encoding, ``foxglove.*`` schemas);
numeric series get JSON channels whose JSON schema is the series' :class:`SeriesSchema`.
"""

from __future__ import annotations

from typing import Any

import foxglove
from foxglove import channels

from coloco.deploy.foxglove.scene import Emission


class ContextSink:
    """Creates one channel per topic on first use and logs each emission at its simulated ``log_time``."""

    def __init__(self, context: foxglove.Context):
        self.context = context
        self.channels: dict[str, Any] = {}
        self._first: dict[str, Emission] = {}  # topic -> the emission its channel was made for (its type)
        self.count = 0

    def declare(self, e: Emission) -> None:
        """Create the channel of ``e``'s topic now (a server advertises it) without logging ``e``."""
        if e.topic not in self.channels:
            self.channels[e.topic] = self._channel(e)
            self._first[e.topic] = e

    def reopen(self, topic: str) -> None:
        """Close ``topic``'s channel and open it again (a server unadvertises it and advertises it anew)."""
        self.channels.pop(topic).close()
        self.channels[topic] = self._channel(self._first[topic])

    def emit(self, e: Emission) -> None:
        self.declare(e)
        self.channels[e.topic].log(e.message, log_time=e.log_time)
        self.count += 1

    def _channel(self, e: Emission) -> Any:
        if e.schema is not None:
            schema = foxglove.Schema(name=e.schema.name, encoding="jsonschema", data=e.schema.data())
            return foxglove.Channel(e.topic, schema=schema, message_encoding="json", context=self.context)
        typed = getattr(channels, f"{type(e.message).__name__}Channel")
        return typed(e.topic, context=self.context)

    def close(self) -> None:
        for channel in self.channels.values():
            channel.close()
        self.channels.clear()
