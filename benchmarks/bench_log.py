# SPDX-License-Identifier: Apache-2.0
"""Run-log throughput: writer msgs/s and bytes/msg, reader (inspect, iter_sent) msgs/s.

Usage: ``python benchmarks/bench_log.py [--messages N] [--floats F]``. Envelopes and their wire
bytes are built before timing, so the figures are the log's own cost (what a transport pays per
published message: the envelope plus its fates on two links).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from coloco.bus.envelope import Envelope
from coloco.bus.log_reader import inspect, iter_sent
from coloco.bus.mcap_log import RunLog


def make_traffic(n: int, floats: int, seed: int = 0) -> list[tuple[Envelope, bytes, dict[str, list[int]]]]:
    """n messages from 4 agents, each with ``floats`` numbers, delivered to two roles."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        agent, tick = i % 4 + 1, i // 4
        body = {"t": tick * 1e-3, "x": rng.normal(size=floats).tolist()}
        env = Envelope("bench", f"state/agent/{agent}", f"agent/{agent}", tick, tick, time.time_ns(),
                       "bench/State", 1, body)
        out.append((env, env.encode(), {"supervisor": [tick + 1], "simhost": [] if i % 50 == 0 else [tick + 2]}))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=200_000)
    parser.add_argument("--floats", type=int, default=12, help="numbers per message body")
    args = parser.parse_args()
    traffic = make_traffic(args.messages, args.floats)
    raw_bytes = sum(len(raw) for _, raw, _ in traffic)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mcap"
        t0 = time.perf_counter()
        with RunLog(path, {"run_id": "bench"}) as log:
            for env, raw, fates in traffic:
                log.record_sent(env, raw, fates)
        t_write = time.perf_counter() - t0
        size = path.stat().st_size
        t0 = time.perf_counter()
        summary = inspect(path)
        t_inspect = time.perf_counter() - t0
        t0 = time.perf_counter()
        n_sent = sum(1 for _ in iter_sent(path))
        t_iter = time.perf_counter() - t0
    assert summary["messages"] == n_sent == args.messages
    n = args.messages
    print(f"messages: {n}, wire bytes/msg: {raw_bytes / n:.1f}")
    print(f"write:    {n / t_write:,.0f} msgs/s, {size / n:.1f} bytes/msg in the log "
          f"(incl. fates; {raw_bytes / size:.1f}x smaller than the wire bytes), {log.chunks} chunks")
    print(f"inspect:  {n / t_inspect:,.0f} msgs/s")
    print(f"iter_sent:{n / t_iter:,.0f} msgs/s")


if __name__ == "__main__":
    main()
