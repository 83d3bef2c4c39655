# SPDX-License-Identifier: Apache-2.0
"""``coloco export LOG --format foxglove --out OUT.mcap``: the run's scene as an MCAP in Foxglove's schemas."""

from __future__ import annotations

from pathlib import Path

import foxglove

from coloco.bus.log_reader import LogReader
from coloco.deploy.foxglove.log_source import log_emissions, log_setup
from coloco.deploy.foxglove.sink import ContextSink
from coloco.errors import ConfigError


def export_foxglove(src: str | Path, dst: str | Path, scene_hz: float = 50.0, series_hz: float = 1000.0) -> dict:
    """Write ``dst`` (overwritten) from the run log ``src``; returns ``{"messages", "channels",
    "source_complete", "stop_reason"}``. The run's metadata records are copied as they are."""
    src, dst = Path(src), Path(dst)
    if dst.exists() and dst.resolve() == src.resolve():
        raise ConfigError(str(dst), "", "output would overwrite the log being read")
    setup = log_setup(src, scene_hz, series_hz)
    reader = LogReader(src)
    for _ in reader.records():  # metadata (and the log's read status) for the copy
        pass
    dst.parent.mkdir(parents=True, exist_ok=True)
    context = foxglove.Context()
    writer = foxglove.open_mcap(dst, allow_overwrite=True, context=context)
    sink = ContextSink(context)
    try:
        for emission in log_emissions(src, setup):
            sink.emit(emission)
        for name, values in reader.metadata.items():
            writer.write_metadata(name, dict(values))
        writer.write_metadata("coloco.foxglove", {"source": str(src), "source_complete": str(reader.status.complete)
                                                  .lower(), "scene_hz": f"{scene_hz:g}", "series_hz": f"{series_hz:g}"})
    finally:
        writer.close()
        channels = len(sink.channels)
        sink.close()
    return {"messages": sink.count, "channels": channels, "source_complete": reader.status.complete,
            "stop_reason": reader.status.stop_reason}
