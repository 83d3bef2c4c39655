# SPDX-License-Identifier: Apache-2.0
"""The real roles' promises (``Role.next_send_tick``), checked against what a run actually published:
never later than a publication (a broken promise would be the role's failure), and as tight as the
schedule allows (the supervisor's next planning event, an agent's next COM report)."""

from __future__ import annotations

import bisect
from collections import defaultdict
from pathlib import Path

import pytest

from coloco.bus.log_reader import iter_sent
from coloco.bus.role import NEVER
from coloco.deploy.run.cosim import build_role
from coloco.deploy.run.launch import LaunchOptions, launch
from coloco.deploy.run.replay import scenario_from_log

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def short_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    _, out = launch(HERE / "fixtures/short-n2.yaml", LaunchOptions(transport="memory", plots=False,
                    out=tmp_path_factory.mktemp("promises") / "run"))  # fmt: skip
    return out / "log.mcap"


def publications(log: Path) -> dict[tuple[str, str], list[int]]:
    """(sender, key) → the ticks it published on that key."""
    sent: dict[tuple[str, str], list[int]] = defaultdict(list)
    for env, _raw, _fates in iter_sent(log):
        sent[(env.sender, env.key)].append(env.tick)
    return sent


def next_after(ticks: list[int], tick: int) -> int:
    i = bisect.bisect_right(ticks, tick)
    return ticks[i] if i < len(ticks) else NEVER


@pytest.mark.parametrize(("role", "key", "tight"), [
    ("supervisor", "plan/supervisor", True), ("supervisor", "event/supervisor", True),
    ("agent/1", "com/agent/1", True), ("agent/2", "com/agent/*", True), ("agent/2", "cmd/agent/2", False),
])  # fmt: skip
def test_a_role_promises_no_later_than_it_publishes(short_log: Path, role: str, key: str, tight: bool) -> None:
    sent = publications(short_log)
    ticks = sorted(t for (sender, k), ts in sent.items() if sender == role and k.startswith(key.rstrip("*"))
                   for t in ts)  # fmt: skip
    assert ticks, (role, key)
    shell = build_role(scenario_from_log(short_log), role)
    last = max(t for ts in sent.values() for t in ts)
    for tick in range(last):
        promised, actual = shell.next_send_tick(key, tick), next_after(ticks, tick)
        assert tick < promised <= actual, (tick, promised, actual)
        if tight and actual < NEVER:
            assert promised == actual, (tick, promised, actual)
    shell.close()


def test_keys_a_role_never_sends_on_are_promised_never_or_the_next_tick() -> None:
    scenario = scenario_from_log(HERE / "fixtures/short-n2-lossy.mcap")
    supervisor, agent = build_role(scenario, "supervisor"), build_role(scenario, "agent/1")
    assert supervisor.next_send_tick("com/agent/*", 5) == 290  # it sends nothing but plans and events
    assert agent.next_send_tick("state/agent/1", 5) == 6  # no promise where it might send every tick
    assert agent.next_send_tick("**", 5) == 6
    assert supervisor.next_send_tick("plan/supervisor", 10_000) == NEVER  # the walk's events are over
