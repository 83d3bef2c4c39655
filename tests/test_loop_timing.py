# SPDX-License-Identifier: Apache-2.0
"""The two full-order loops — ``coloco full`` (one process, idealised) and ``coloco launch`` (the bus) —
differ by their timing and nothing else: the one-process loop with the bus's timing
(:data:`~coloco.deploy.run.fullorder.BUS_TIMING`) sends the same torques, tick for tick, as the roles over
the memory bus on ideal links; the leader's supervisor plans on the footholds the agents walk on."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from coloco.deploy.assemble import build_role, full_order, team
from coloco.deploy.config.scenario import load_scenario, parse_scenario
from coloco.deploy.records.log_record import fullorder_from_log
from coloco.deploy.run.fullorder import BUS_TIMING, IDEAL_TIMING, run_fullorder
from coloco.deploy.run.launch import LaunchOptions, launch

#: The locked-arms, out-of-phase baseline of the coupling-full study, cut to three domains (planning events
#: at ticks 320 and 640, so the COM reports and the late plan are in the comparison).
SCENARIO = {
    "name": "loop-timing",
    "world": "pybullet",
    "agents": [{"start": [0.0, 0.0], "phase": 0}, {"start": [0.0, 1.0], "phase": 1}],
    "step": [0.05, 0.0],
    "domains": 3,
    "bars": {"mass_kg": 0.5},
    "controller": "individual",
    "wbc": {"arm": "locked"},
}


def test_the_leader_plans_on_the_agents_footholds() -> None:
    """Full order: the supervisor's walks use the robot's stance (``full_order``), as the agents' and the
    one-process loop's planners do — not the scenario's default LIP feet (0.30 × 0.15 m)."""
    for controller in ("individual", "supervisory"):
        sc = parse_scenario({**SCENARIO, "controller": controller})
        planned = build_role(sc, "supervisor").events.planner.team  # type: ignore[attr-defined]
        walked = team(full_order(sc)[0])
        for a, b in zip(planned.agents, walked.agents, strict=True):
            assert a.layout == b.layout
        assert sc.feet.half_length != walked.agents[0].layout.half_length  # (the check can fail)


@pytest.mark.slow
def test_one_process_loop_with_bus_timing_sends_the_bus_torques(tmp_path: Path) -> None:
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(SCENARIO), encoding="utf-8")
    _summary, out = launch(path, LaunchOptions(transport="memory", out=tmp_path / "run", plots=False))
    scenario = load_scenario(path)
    bus, _final, fell, _domains = fullorder_from_log(out / "log.mcap", full_order(scenario)[0])
    emulated = run_fullorder(scenario, loop=BUS_TIMING).record
    ideal = run_fullorder(scenario, loop=IDEAL_TIMING).record
    assert fell == [None, None] and emulated.ticks == bus.ticks == 960
    # Same controller inputs every tick (state, plans, time) ⇒ the same torques and tracked COMs, to the bit.
    np.testing.assert_array_equal(emulated.tau, bus.tau)
    np.testing.assert_array_equal(emulated.com, bus.com)
    np.testing.assert_array_equal(emulated.y, bus.y)
    # The idealised loop does differ, from its first tick on (torques at tick 0, the bus has none then).
    assert np.abs(ideal.tau[0]).max() > 1.0 and not np.abs(bus.tau[0]).any()
    assert not np.allclose(ideal.tau[1:], bus.tau[1:], atol=1e-3)
