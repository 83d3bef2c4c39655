# SPDX-License-Identifier: Apache-2.0
"""Two process runs at once on one machine never see each other, and nothing of a real run listens off
loopback, speaks UDP or joins a multicast group."""

from __future__ import annotations

import os
from pathlib import Path

import procfs
from live_launch import LiveLaunch, capturing
from log_checks import content, rejections, run_ids

from coloco.bus.log_layout import RUN_METADATA
from coloco.bus.log_reader import inspect
from coloco.deploy.launch import LaunchOptions, launch

ROOT = Path(__file__).resolve().parents[1]
SHORT = Path(__file__).resolve().parent / "fixtures" / "short-n2.yaml"
LOSSY = ROOT / "deploy/net/lossy.yaml"
SEEDS = (5, 6)  # different link fates: a message of the other run would show in the log content


def hub_port(endpoints: tuple[str, ...]) -> int:
    (endpoint,) = endpoints
    return int(endpoint.rpartition(":")[2])


def test_two_runs_at_once_stay_apart_and_closed(tmp_path) -> None:
    solo = {}
    for seed in SEEDS:  # the same runs alone (in-memory bus: the same messages as processes, test_cosim.py)
        summary, out = launch(SHORT, LaunchOptions(transport="memory", out=tmp_path / f"solo{seed}", net=LOSSY,
                                                   seed=seed, plots=False))  # fmt: skip
        assert summary["ok"]
        solo[seed] = content(out / "log.mcap")
    assert solo[SEEDS[0]] != solo[SEEDS[1]]

    groups_before = procfs.multicast_groups()
    with capturing():
        runs = {seed: LiveLaunch(SHORT, LaunchOptions(out=tmp_path / f"run{seed}", net=LOSSY, seed=seed, plots=False))
                for seed in SEEDS}  # fmt: skip
        for live in runs.values():
            live.start()
        try:
            for live in runs.values():
                live.wait_tick(20)
            # Both runs are live: every socket is TCP on loopback, each child talks only to its own hub.
            children = {seed: list(live.pids.values()) for seed, live in runs.items()}
            everyone = [os.getpid(), *(pid for pids in children.values() for pid in pids)]
            assert procfs.exposure(everyone) == []
            ports = {seed: hub_port(live.run.hub_endpoints) for seed, live in runs.items()}
            assert ports[SEEDS[0]] != ports[SEEDS[1]]
            listening = sorted((pid, s.local_port) for pid, s in procfs.sockets_of(everyone) if s.listening)
            assert listening == sorted((os.getpid(), port) for port in ports.values())  # the two hubs only
            for seed, pids in children.items():
                held = procfs.sockets_of(pids)
                assert len(held) >= len(pids)  # each child holds its connection to the hub …
                assert {s.remote_port for _pid, s in held} == {ports[seed]}  # … and nothing else
            assert procfs.multicast_groups() <= groups_before
            outcomes = {seed: live.join() for seed, live in runs.items()}
        finally:
            for live in runs.values():
                if live.thread.is_alive():
                    live.abandon()
        for live in runs.values():
            assert procfs.wait_gone(live.pids.values(), 30.0) == []

    run_id = {seed: live.run.run_id for seed, live in runs.items()}
    assert run_id[SEEDS[0]] != run_id[SEEDS[1]]
    for seed, (summary, out) in outcomes.items():
        log = out / "log.mcap"
        assert summary["ok"] and summary["log_complete"], summary.get("failure")
        assert run_ids(log) == {run_id[seed]: summary["messages"]}
        assert inspect(log)["metadata"][RUN_METADATA]["run_id"] == run_id[seed]
        assert summary["rejected"] == {} and rejections(log) == []
        assert runs[seed].result.rejection_total() == 0  # no participant saw a payload of the other run
        assert content(log) == solo[seed]
