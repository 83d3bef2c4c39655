# SPDX-License-Identifier: Apache-2.0
"""``coloco render LOG``: snapshots and an animated GIF of a full-order run, from its log alone.

The robots' recorded full states (``state/agent/<i>``) are set, frame by frame, on a fresh
PyBullet world built from the scenario in the log (terrain and payloads included; the bars are
not drawn: they are bodies held by constraints, not part of the recorded state) and drawn by
the TinyRenderer, which needs no display (like the paper's Figs. 12–14).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render",
        help="snapshots and an animated GIF of a full-order run, from its log",
        description="Replay the recorded robot states of a full-order log into PyBullet's headless "
        "TinyRenderer: PNG snapshots and an animated GIF (bars are not drawn).",
    )
    p.add_argument("log", type=Path, help="MCAP log of a full-order coloco run")
    p.add_argument("--out", type=Path, default=None, help="folder for the images (default: beside the log)")
    p.add_argument("--fps", type=float, default=5.0, help="frames per simulated second in the GIF (default 5)")
    p.add_argument("--snapshots", type=int, default=4, help="PNG snapshots spread over the run (default 4)")
    p.add_argument("--size", type=int, nargs=2, default=(480, 320), metavar=("W", "H"), help="image size in pixels")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from coloco.bus.log_reader import iter_sent
    from coloco.bus.messages import decode_message
    from coloco.bus.protocol import FullState
    from coloco.deploy.fullorder import fullorder_scenario, robot_params, world_config
    from coloco.deploy.replay import scenario_from_log
    from coloco.errors import ConfigError
    from coloco.models.robot import RobotDescription
    from coloco.outputs import check_out_dir
    from coloco.simhost.pybullet_world import PyBulletWorld
    from coloco.simhost.render import save_png, snapshot, write_gif

    out = check_out_dir(args.out or args.log.parent)
    scenario = scenario_from_log(args.log)
    if scenario.world != "pybullet":
        raise ConfigError(str(args.log), "world", "rendering needs a full-order (world: pybullet) log")
    desc = RobotDescription(robot_params(scenario))
    full = fullorder_scenario(scenario, desc)
    every = max(1, round(1000.0 / args.fps))
    frames_states: dict[int, dict[int, FullState]] = {}
    for env, _raw, _fates in iter_sent(args.log, keys=["state/agent/*"]):
        m = decode_message(env)
        if isinstance(m, FullState) and m.tick % every == 0:
            frames_states.setdefault(m.tick, {})[m.agent] = m
    ticks = sorted(t for t, s in frames_states.items() if len(s) == full.n_agents)
    if not ticks:
        raise ConfigError(str(args.log), "state/agent/*", "no complete set of robot states to draw")
    out.mkdir(parents=True, exist_ok=True)
    width, height = args.size
    config = dataclasses.replace(world_config(full, desc), bars=False)
    frames, snaps = [], []
    picks = {ticks[round(j * (len(ticks) - 1) / max(1, args.snapshots - 1))] for j in range(args.snapshots)}
    with PyBulletWorld(config) as world:
        for tick in ticks:
            for agent, m in frames_states[tick].items():
                world.set_state(agent - 1, m.q, m.v)
            frame = snapshot(world, width, height)
            frames.append(frame)
            if tick in picks:
                snaps.append(save_png(out / f"snapshot_{tick * 1e-3:07.3f}s.png", frame))
    gif = write_gif(out / "run.gif", frames, fps=args.fps * 2)  # played at twice the simulated speed
    print(f"wrote {gif} ({len(frames)} frames) and {len(snaps)} snapshots in {out}")
    return 0
