# SPDX-License-Identifier: Apache-2.0
"""The Foxglove layout shipped as ``layout.json``: the 3-D scene beside plots of the COM virtual
constraints y_x, y_y, y_z, the front-left leg torques, the wireless links' delays, and the event log.

``python -m coloco.deploy.foxglove.layout --write`` regenerates the file (for N = 2 agents, the
shipped scenarios' size; a layout for N agents is :func:`team_layout`), ``--check`` exits 1 if it is
stale. Import it in Foxglove with "Layouts → Import from file".
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import foxglove.layouts as fl

from coloco.deploy.foxglove.scene import EVENTS_TOPIC, STATIC_TOPICS, link_topic

LAYOUT_FILE = Path(__file__).resolve().parent / "layout.json"
#: Every scene topic but the plans (one per planner), shown in the 3-D panel.
SCENE_TOPICS = (*STATIC_TOPICS, "/scene/bars", "/scene/com", "/scene/com_path", "/scene/support", "/scene/cop")
#: The paper's Figs. 6–7 torques: the front-left leg.
TORQUE_JOINTS = ("fl_hip_roll", "fl_hip_pitch", "fl_knee")


def _plot(title: str, series: list[tuple[str, str]]) -> fl.PlotPanel:
    return fl.PlotPanel(title=title, config=fl.PlotConfig(paths=[fl.PlotSeries(value=v, label=label, enabled=True,
                                                                               timestamp_method="receiveTime")
                                                                 for v, label in series]))


def team_layout(n_agents: int) -> fl.Layout:
    """The layout for a team of ``n_agents`` (leader deployment: the supervisor's wireless links)."""
    agents = range(1, n_agents + 1)
    shown = fl.BaseRendererSceneUpdateTopicSettings(visible=True)
    planners = ["supervisor", *(f"agent{i}" for i in agents)]  # leader and homogeneous deployments
    scene = fl.ThreeDeePanel(title="team", config=fl.ThreeDeeConfig(
        follow_tf="world", follow_mode="follow-none",
        topics={topic: shown for topic in (*SCENE_TOPICS, *(f"/scene/plan/{p}" for p in planners))},
        camera_state=fl.ThreeDeeCameraState(distance=4.5, perspective=True, phi=55.0, theta_offset=35.0,
                                            target=(0.3, 0.5 * (n_agents - 1), 0.3)),
    ))
    outputs = _plot("COM virtual constraints y = h0(q) − hd(t) (m)", [
        (f"/agent/{i}/outputs.{c}", f"{c} agent {i}") for i in agents for c in ("y_x", "y_y", "y_z")])
    torques = _plot("front-left leg torques (N·m)", [
        (f"/agent/{i}/torques.{j}", f"{j} agent {i}") for i in agents for j in TORQUE_JOINTS])
    delays = _plot("wireless link delays (simulated ms)", [
        (f"{link_topic(f'agent/{i}', 'supervisor', f'com/agent/{i}')}.delay_ms", f"COM agent {i} → supervisor")
        for i in agents] + [
        (f"{link_topic('supervisor', f'agent/{i}', 'plan/supervisor')}.delay_ms", f"plan → agent {i}")
        for i in agents])
    events = fl.LogPanel(title="run events", config=fl.LogConfig(topic_to_render=EVENTS_TOPIC, show_name=True))
    column = fl.SplitContainer(direction="column", items=[fl.SplitItem(proportion=1, content=p)
                                                          for p in (outputs, torques, delays, events)])
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=3, content=scene), fl.SplitItem(proportion=2, content=column)]))


def layout_text(n_agents: int = 2) -> str:
    """The layout as indented JSON text (what ``layout.json`` holds)."""
    return json.dumps(json.loads(team_layout(n_agents).to_json()), indent=2, ensure_ascii=False) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m coloco.deploy.foxglove.layout", description=__doc__)
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--write", action="store_true", help="write layout.json into the package")
    group.add_argument("--check", action="store_true", help="exit 1 if layout.json is stale")
    args = parser.parse_args(argv)
    text = layout_text()
    if args.write:
        LAYOUT_FILE.write_text(text, encoding="utf-8")
        print(f"wrote {LAYOUT_FILE}")
        return 0
    if args.check:
        stale = not LAYOUT_FILE.exists() or LAYOUT_FILE.read_text(encoding="utf-8") != text
        print(f"{LAYOUT_FILE}: {'stale' if stale else 'up to date'}")
        return int(stale)
    print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
