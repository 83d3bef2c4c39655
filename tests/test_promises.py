# SPDX-License-Identifier: Apache-2.0
"""The real roles' promises (``Role.next_send_tick``), checked against what a run actually published:
never later than a publication (a broken promise would be the role's failure), and as tight as the
schedule allows (the supervisor's next planning event, an agent's next COM report)."""

from __future__ import annotations

import bisect
from collections import defaultdict
from pathlib import Path

import pytest
import yaml
from test_cosim import log_content

from coloco.bus import conductor
from coloco.bus.log_reader import iter_sent
from coloco.bus.role import NEVER
from coloco.deploy.config.scenario import load_scenario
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
    ("agent/1", "com/agent/1", True), ("agent/2", "com/agent/*", True),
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


def deliveries(log: Path, receiver: str, key: str) -> list[int]:
    """Every tick at which a copy of a message on ``key`` was delivered to ``receiver``."""
    return sorted(t for env, _raw, fates in iter_sent(log) if env.key == key for t in fates.get(receiver, []))


@pytest.mark.parametrize("log", ["short", "lossy"])
def test_an_agents_command_promise_holds_given_the_plans_it_names(short_log: Path, log: str) -> None:
    """The COP changes at sample boundaries and when a plan arrives: the agent's own schedule alone is broken
    by a plan arriving mid-sample (the first one, a late one), the earlier of it and the next plan delivery
    (what the transport bounds from below) never is."""
    path = short_log if log == "short" else HERE / "fixtures/short-n2-lossy.mcap"
    shell = build_role(scenario_from_log(path), "agent/2")
    assert list(shell.send_triggers("cmd/agent/*")) == ["plan/supervisor"]
    assert shell.send_triggers("com/agent/*") == ()
    commands = publications(path)[("agent/2", "cmd/agent/2")]
    plans = deliveries(path, "agent/2", "plan/supervisor")
    broken_alone = 0
    for tick in range(max(commands)):
        own = shell.next_send_tick("cmd/agent/*", tick)
        promised, actual = min(own, next_after(plans, tick)), next_after(commands, tick)
        assert tick < promised <= actual, (tick, promised, actual)
        broken_alone += own > actual
    assert broken_alone > 0
    shell.close()


def test_keys_a_role_never_sends_on_are_promised_never_or_the_next_tick() -> None:
    scenario = scenario_from_log(HERE / "fixtures/short-n2-lossy.mcap")
    supervisor, agent = build_role(scenario, "supervisor"), build_role(scenario, "agent/1")
    assert supervisor.next_send_tick("com/agent/*", 5) == NEVER  # it sends nothing but plans and events
    assert supervisor.next_send_tick("cmd/agent/*", 5) == NEVER  # so the world never waits for it
    assert supervisor.next_send_tick("plan/**", 5) == 290
    assert agent.next_send_tick("state/agent/1", 5) == 6  # no promise where it might send every tick
    assert agent.next_send_tick("**", 5) == 6
    assert agent.next_send_tick("plan/supervisor", 5) == NEVER  # another agent's subscription
    assert agent.next_send_tick("cmd/agent/1", 5) == 79  # the next sample boundary (80 ms samples)
    world = build_role(scenario, "simhost")
    assert world.next_send_tick("state/agent/2", 5) == 6 and world.next_send_tick("plan/supervisor", 5) == NEVER
    assert supervisor.next_send_tick("plan/supervisor", 10_000) == NEVER  # the walk's events are over


#: Plans reach the agents 7 ms after they are sent; the robots' own links stay ideal.
LATE_PLANS = {"name": "late-plans", "seed": 1,
              "links": [{"from": "supervisor", "to": "agent/*", "delay": {"base_ms": 7, "distribution": "constant"}}]}


@pytest.mark.slow
@pytest.mark.parametrize("relayed", [False, True])
def test_plans_arriving_mid_sample_reach_the_world_at_the_same_tick_as_processes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, relayed: bool
) -> None:
    """Planned at the domain start (no lead), every plan arrives 7 ms into the sample it covers and changes
    the COP there. As processes the world runs ahead on the agents' promises, yet receives each such command
    at the tick it does in one process: the logs are the memory bus's message for message. (A promise that
    ignored the plans would have let the world run past them: the agent's failure, tests/test_lookahead.py.)"""
    data = yaml.safe_load((HERE / "fixtures/short-n2.yaml").read_text())
    data["comms"], data["domains"] = {"plan_lead_ms": 0, "predict_stale": True}, 3
    scenario, net = tmp_path / "late.yaml", tmp_path / "late-plans.yaml"
    scenario.write_text(yaml.safe_dump(data))
    net.write_text(yaml.safe_dump(LATE_PLANS))
    if relayed:  # grants through the conductor's relay (the conductor runs in this process)
        monkeypatch.setattr(conductor, "DIRECT_MAX_ROLES", 0)
    _, m_out = launch(scenario, LaunchOptions(transport="memory", net=net, plots=False, out=tmp_path / "m"))
    summary, p_out = launch(scenario, LaunchOptions(transport="processes", net=net, plots=False, out=tmp_path / "p"))
    assert summary["ok"], summary.get("failure")
    log = m_out / "log.mcap"
    for i in (1, 2):
        plans = set(deliveries(log, f"agent/{i}", "plan/supervisor"))
        mid_sample = [t for t in publications(log)[(f"agent/{i}", f"cmd/agent/{i}")] if t in plans and (t + 1) % 80]
        assert len(mid_sample) >= 3, mid_sample  # the case is exercised: commands the plans brought forward
    assert log_content(p_out / "log.mcap") == log_content(log)


@pytest.mark.slow
def test_homogeneous_agents_commands_wait_on_their_own_events_only(tmp_path: Path) -> None:
    """Homogeneous deployment: an agent's plans come from its own planner at its events (its promise to the
    world: the next sample boundary or event); as processes the log is the memory bus's, message for message."""
    data = yaml.safe_load((HERE / "fixtures/short-n2.yaml").read_text())
    data["deployment"], data["domains"] = "homogeneous", 3
    scenario = tmp_path / "homogeneous.yaml"
    scenario.write_text(yaml.safe_dump(data))
    shell = build_role(load_scenario(scenario), "agent/1")
    assert shell.send_triggers("cmd/agent/*") == () and shell.next_send_tick("cmd/agent/*", 100) == 159
    assert shell.next_send_tick("cmd/agent/*", 260) == 290  # its own planning event (30 ms lead) comes first
    _, m_out = launch(scenario, LaunchOptions(transport="memory", plots=False, out=tmp_path / "m"))
    summary, p_out = launch(scenario, LaunchOptions(transport="processes", plots=False, out=tmp_path / "p"))
    assert summary["ok"], summary.get("failure")
    assert log_content(p_out / "log.mcap") == log_content(m_out / "log.mcap")
