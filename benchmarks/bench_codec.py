# SPDX-License-Identifier: Apache-2.0
"""The message codec per message type: decode with the exact-type path and with the per-field checks, encode.

Every receiver decodes each message it takes (envelope, then body against its schema) and the recorder decodes
every envelope; every sender encodes (body, envelope, CRC). This prints, per message type of a run's log, the
CPU time of one decode both ways (:func:`coloco.bus.envelope._well_formed` and
:func:`coloco.bus.messages._plain_values` on, then forced off), interleaved, best of ``--repeat``; one encode;
and the messages per tick of that type. Figures only, never asserted.

    python benchmarks/bench_codec.py [--log RUN/log.mcap ...] [--repeat 15]

Without ``--log`` it records two short runs first (``coloco launch --in-process``, 3 domains): paper-n2
(reduced) and full-n2 (full order).
"""

from __future__ import annotations

import argparse
import collections
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import yaml

import coloco.bus.protocol  # noqa: F401  (registers the message types)
from coloco.bus import envelope as envelope_module
from coloco.bus import messages as messages_module
from coloco.bus.envelope import Envelope
from coloco.bus.log_reader import iter_sent
from coloco.bus.messages import decode_message
from coloco.bus.scheduler import crc_of

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ("paper-n2", "full-n2")


def record(tmp: Path, name: str, domains: int) -> Path:
    """A short in-process run of a shipped scenario; its log."""
    spec = yaml.safe_load((ROOT / "deploy" / "scenarios" / f"{name}.yaml").read_text())
    spec["domains"] = domains
    scenario = tmp / f"{name}.yaml"
    scenario.write_text(yaml.safe_dump(spec))
    out = tmp / name
    subprocess.run([sys.executable, "-m", "coloco", "launch", str(scenario), "--in-process", "--out", str(out),
                    "--no-plots", "--quiet"], check=True, cwd=ROOT, stdout=subprocess.DEVNULL)  # fmt: skip
    return out / "log.mcap"


def best_us(fn: Callable[[Any], Any], items: Sequence[Any]) -> float:
    t0 = time.thread_time()
    for x in items:
        fn(x)
    return 1e6 * (time.thread_time() - t0) / len(items)


def decode(raw: bytes) -> Any:
    return decode_message(Envelope.decode(raw))


def encode(pair: tuple[Envelope, Any]) -> int:
    env, m = pair
    body, _bad = m.checked_body()
    return crc_of(Envelope(env.run_id, env.key, env.sender, env.seq, env.tick, env.wall_ns, m.TYPE, m.VERSION,
                           body).encode())  # fmt: skip


def table(log: Path, repeat: int) -> None:
    raws: dict[str, list[bytes]] = collections.defaultdict(list)
    count: collections.Counter[str] = collections.Counter()
    last_tick = 0
    for s in iter_sent(log):
        count[s.envelope.type] += 1
        last_tick = max(last_tick, s.envelope.tick)
        if len(raws[s.envelope.type]) < 300:
            raws[s.envelope.type].append(s.raw)
    fast = (envelope_module._well_formed, messages_module._plain_values)
    print(f"\n{log}: {sum(count.values())} messages over {last_tick + 1} ticks")
    print(f"{'type':26} {'per tick':>8} {'bytes':>6} {'decode checked':>15} {'exact types':>12} {'ratio':>6} "
          f"{'encode':>7}   (µs per message, thread CPU)")  # fmt: skip
    for kind, items in sorted(raws.items()):
        pairs = [(Envelope.decode(r), decode(r)) for r in items]
        new = old = enc = float("inf")
        for _ in range(repeat):
            envelope_module._well_formed, messages_module._plain_values = fast
            new = min(new, best_us(decode, items))
            envelope_module._well_formed = lambda raw, run_id: None
            messages_module._plain_values = lambda cls, body: None
            old = min(old, best_us(decode, items))
            envelope_module._well_formed, messages_module._plain_values = fast
            enc = min(enc, best_us(encode, pairs))
        print(f"{kind:26} {count[kind] / (last_tick + 1):8.2f} {len(items[0]):6d} {old:15.1f} {new:12.1f} "
              f"{new / old:6.2f} {enc:7.1f}")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--log", type=Path, nargs="*", help="run logs to read (default: record two short runs)")
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--domains", type=int, default=3, help="domains of the recorded runs")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}; "
          f"load average {os.getloadavg()[0]:.2f}")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        logs = args.log or [record(Path(tmp), name, args.domains) for name in SCENARIOS]
        for log in logs:
            table(log, args.repeat)


if __name__ == "__main__":
    main()
