# SPDX-License-Identifier: Apache-2.0
"""A short soak: the reduced-order N = 16 chain (deploy/scenarios/chain-n16.yaml) for a few domains as
18 role processes and the recorder. It finishes, its log holds every message (exactly the in-memory
bus's), and no process's resident memory grows by more than a few MiB while it ticks. The long
soaks (100 domains; full order N = 4 over the lossy profile) are benchmarks/bench_soak.py."""

from __future__ import annotations

from pathlib import Path

import procfs
import pytest
import yaml
from live_launch import LiveLaunch, capturing
from log_checks import content, seq_gaps

from coloco.deploy.launch import LaunchOptions, launch

ROOT = Path(__file__).resolve().parents[1]
CHAIN = ROOT / "deploy/scenarios/chain-n16.yaml"
DOMAINS = 3  # 960 ticks: start, one trot domain, stop
GROWTH_KIB = 8 * 1024  # allowed RSS growth per process from a quarter of the run to its end


def ticking_window(sampler: procfs.RssSampler, ticks: int) -> tuple[float, float]:
    """Times at which the run had done a quarter of its ticks and its last sampled tick before the end."""
    start = next(t for t, tick in sampler.rounds if tick >= ticks // 4)
    end = max(t for t, tick in sampler.rounds if tick < ticks)
    return start, end


@pytest.mark.slow
def test_n16_chain_as_processes_keeps_every_message_and_flat_memory(tmp_path) -> None:
    data = yaml.safe_load(CHAIN.read_text())
    data["domains"] = DOMAINS
    scenario = tmp_path / "chain-n16-short.yaml"
    scenario.write_text(yaml.safe_dump(data))
    reference, ref_out = launch(scenario, LaunchOptions(transport="memory", out=tmp_path / "memory", plots=False))
    assert reference["ok"]

    with capturing():
        live = LiveLaunch(scenario, LaunchOptions(out=tmp_path / "run", plots=False)).start()
        try:
            live.wait_tick(1)
            sampler = procfs.RssSampler(lambda: live.pids.values(), 0.25, lambda: live.tick).start()
            try:
                summary, out = live.join(timeout=300)
            finally:
                sampler.stop()
        finally:
            if live.thread.is_alive():
                live.abandon()
        assert procfs.wait_gone(live.pids.values(), 30.0) == []

    assert summary["ok"] and summary["log_complete"], summary.get("failure")
    assert len(live.pids) == 16 + 2 + 1  # agents, simhost, supervisor, recorder
    assert summary["ticks"] == reference["ticks"]
    log = out / "log.mcap"
    assert seq_gaps(log) == []
    assert content(log) == content(ref_out / "log.mcap")

    start, end = ticking_window(sampler, summary["ticks"])
    names = live.names()
    for index, pid in live.pids.items():
        window = [kib for t, kib in sampler.samples[pid] if start <= t <= end]
        assert len(window) >= 4, (names[index], len(window))
        assert window[-1] - window[0] <= GROWTH_KIB, (names[index], window[0], window[-1])
