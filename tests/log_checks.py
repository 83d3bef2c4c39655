# SPDX-License-Identifier: Apache-2.0
"""What the reliability tests check in a run log: its content without wall-clock fields, gaps in
sequence numbers, the run ids it holds, and its rejection records."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import msgpack

from coloco.bus.log_layout import REJECTED_TOPIC
from coloco.bus.log_reader import LogReader, iter_sent
from coloco.deploy.run.replay import wall_clock_fields

Row = tuple[str, str, int, int, str, bytes, tuple[tuple[str, tuple[int, ...]], ...]]


def content(path: Path, last_tick: int | None = None) -> list[Row]:
    """Every logged message up to send tick ``last_tick`` in log order, without wall-clock fields:
    (key, sender, seq, tick, type, packed body, fates per receiver)."""
    out = []
    for env, _raw, fates in iter_sent(path):
        if last_tick is not None and env.tick > last_tick:
            continue
        body = {k: v for k, v in env.body.items() if k not in wall_clock_fields(env.type)}
        fate_rows = tuple(sorted((r, tuple(t)) for r, t in fates.items()))
        out.append((env.key, env.sender, env.seq, env.tick, env.type, msgpack.packb(body), fate_rows))
    return out


def seq_gaps(path: Path) -> list[tuple[str, str]]:
    """(sender, key) pairs whose logged sequence numbers are not exactly 0 … n − 1 in order."""
    seqs: dict[tuple[str, str], list[int]] = {}
    for env, _raw, _fates in iter_sent(path):
        seqs.setdefault((env.sender, env.key), []).append(env.seq)
    return sorted(k for k, v in seqs.items() if v != list(range(len(v))))


def run_ids(path: Path) -> Counter[str]:
    """How many logged envelopes carry each run id."""
    return Counter(env.run_id for env, _raw, _fates in iter_sent(path))


def rejections(path: Path) -> list[dict]:
    """The log's rejection records: {receiver, tick, key, reason, detail, size, head}."""
    reader = LogReader(path)
    return [msgpack.unpackb(m.data) for m in reader.messages() if m.topic == REJECTED_TOPIC]


def topic_violations(path: Path, world: str, deployment: str, roles: list[str],
                     neighbours: dict[str, tuple[int, ...]] | None = None) -> list[str]:  # fmt: skip
    """Logged messages that break the topic table (:data:`coloco.bus.protocol.TOPICS`): a key with no
    row, another message type or sender than its row's, or receivers other than the row's subscribers
    among ``roles`` (``neighbours``: each agent role's graph neighbours, 1-based). Also the rows of this
    world and deployment that no logged message used."""
    from coloco.bus.keyexpr import matches
    from coloco.bus.protocol import subscriptions, topic_of, topics

    nb = neighbours or {}
    subs = {r: subscriptions(r, world, deployment, nb.get(r, ())) for r in roles}  # type: ignore[arg-type]
    problems: list[str] = []
    used: set[int] = set()
    for env, _raw, fates in iter_sent(path):
        row = topic_of(env.key, world, deployment)  # type: ignore[arg-type]
        if row is None:
            problems.append(f"{env.key}: no row")
            continue
        used.add(id(row))
        number = env.key.rpartition("/")[2]
        sender = row.sender.replace("<i>", number).replace("<planner>", env.key.partition("/")[2])
        if env.type != row.message.TYPE or env.sender != sender:
            problems.append(f"{env.key}: {env.type} from {env.sender}, the table says {row.message.TYPE} from {sender}")
        expected = {r for r in roles if r != env.sender and any(matches(s, env.key) for s in subs[r])}
        if set(fates) != expected:
            problems.append(f"{env.key}: received by {sorted(fates)}, the table says {sorted(expected)}")
    unused = [t.key for t in topics(world, deployment) if id(t) not in used]  # type: ignore[arg-type]
    return problems + [f"{k}: row never used" for k in unused]
