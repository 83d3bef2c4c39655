# SPDX-License-Identifier: Apache-2.0
"""Wall-clock cost of one 1 kHz step of the PyBullet world, for N = 1, 2, 4 agents with bars.

Each step reads every robot's state (Pinocchio convention), writes a joint-PD torque and
steps PyBullet, as simhost does in lockstep. Run: ``python benchmarks/bench_pybullet_world.py``.
"""

from __future__ import annotations

import time

import numpy as np

from coloco.simhost.pybullet_world import PyBulletWorld
from coloco.simhost.world_config import WorldConfig

KP = np.array([400.0] * 12 + [100.0, 100.0, 50.0, 20.0])
KD = np.array([15.0] * 12 + [2.0, 2.0, 1.0, 0.3])


def bench(n_agents: int, steps: int = 2000) -> tuple[float, float, float]:
    """Median and p99 step time with state reads and torque writes, and the bare step (µs)."""
    with PyBulletWorld(WorldConfig(starts=tuple((0.0, float(k)) for k in range(n_agents)), bar_mass=0.5)) as world:
        q0 = world.description.nominal_joint_positions
        times = []
        for _ in range(steps):
            t0 = time.perf_counter()
            for i in range(n_agents):
                q, v = world.state(i)
                world.apply_torques(i, KP * (q0 - q[7:]) - KD * v[6:])
            world.step()
            times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _ in range(steps):
            world.step()
        bare = (time.perf_counter() - t0) / steps
    us = 1e6 * np.array(times)
    return float(np.median(us)), float(np.percentile(us, 99)), 1e6 * bare


if __name__ == "__main__":
    for n in (1, 2, 4):
        median, p99, bare = bench(n)
        print(f"{n} agent(s): step with state + torques median {median:.0f} µs, p99 {p99:.0f} µs; bare {bare:.0f} µs")
