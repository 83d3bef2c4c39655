# SPDX-License-Identifier: Apache-2.0
"""``coloco export --format foxglove``: the run's scene in Foxglove's schemas, read back by readers
not written here — the ``mcap`` package's reader with ``mcap-protobuf-support`` (the schemas embedded
in the file), Foxglove's published protobuf schemas (``foxglove-schemas-protobuf``) and ``jsonschema``
— and checked against the run log and Pinocchio's forward kinematics."""

from __future__ import annotations

import dataclasses
import functools
import importlib
import json
from collections import Counter, defaultdict
from importlib.resources import files
from pathlib import Path

import jsonschema
import numpy as np
import pinocchio as pin
import pytest
import yaml
from foxglove_schemas_protobuf import Log_pb2
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from coloco.bus.log_reader import inspect, iter_sent
from coloco.bus.messages import decode_message
from coloco.bus.protocol import AgentDiagnostics, FullTruth, PlanMessage
from coloco.cli import main
from coloco.deploy import assemble
from coloco.deploy.assemble import fullorder_scenario, world_config
from coloco.deploy.foxglove import layout
from coloco.deploy.foxglove.log_source import log_emissions, log_setup
from coloco.deploy.foxglove.scene import SceneBuilder, link_topic
from coloco.deploy.foxglove.setup import setup_from_scenario
from coloco.deploy.run.launch import LaunchOptions, launch
from coloco.deploy.run.replay import scenario_from_log
from coloco.models.robot import default_urdf_path
from coloco.simhost.terrain import StepProfile

ROOT = Path(__file__).resolve().parents[1]
REDUCED_LOG = ROOT / "tests/fixtures/short-n2-lossy.mcap"
SCENE_HZ = 50


@pytest.fixture(scope="module")
def full_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """full-n2 cut to 4 domains, on ±1–2 cm steps, 3 kg on agent 1, lossy links: the log."""
    tmp = tmp_path_factory.mktemp("foxglove")
    data = yaml.safe_load((ROOT / "deploy/scenarios/full-n2.yaml").read_text())
    data |= {"domains": 4, "terrain": {"kind": "steps", "start_x": 0.3}}
    data["agents"][0]["payload_kg"] = 3.0
    path = tmp / "full-n2-foxglove.yaml"
    path.write_text(yaml.safe_dump(data))
    launch(path, LaunchOptions(transport="memory", out=tmp / "run", net=ROOT / "deploy/net/lossy.yaml", seed=2,
                               plots=False))
    return tmp / "run" / "log.mcap"


def _export(log: Path, out: Path, capsys) -> Path:
    assert main(["export", str(log), "--format", "foxglove", "--out", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    return out


@pytest.fixture(scope="module")
def full_export(full_log: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("export") / "scene.mcap"
    assert main(["export", str(full_log), "--format", "foxglove", "--out", str(out)]) == 0
    return out


class _JsonDecoderFactory(McapDecoderFactory):
    def decoder_for(self, message_encoding: str, schema: object):
        return json.loads if message_encoding == "json" else None


@functools.cache
def _read(path: Path) -> list[tuple[str, str, str, int, bytes, object]]:
    """(topic, schema name, encoding, log time, data, decoded) of every message, decoded by the
    independent reader: protobuf from the file's own schemas, JSON validated against its JSON schema.
    Cached: each export is read (and validated) once."""
    out = []
    validators: dict[int, jsonschema.protocols.Validator] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), _JsonDecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            if channel.message_encoding == "json":
                assert schema.encoding == "jsonschema"
                if schema.id not in validators:
                    definition = json.loads(schema.data)
                    cls = jsonschema.validators.validator_for(definition)
                    cls.check_schema(definition)
                    validators[schema.id] = cls(definition)
                validators[schema.id].validate(decoded)
            else:
                assert (channel.message_encoding, schema.encoding) == ("protobuf", "protobuf")
            out.append((channel.topic, schema.name, channel.message_encoding, message.log_time, message.data, decoded))
    return out


def _published_schema_round_trip(name: str, data: bytes) -> None:
    """``data`` parses with Foxglove's published schema ``name`` and re-serialises to the same bytes
    (so it holds no field that schema lacks)."""
    short = name.removeprefix("foxglove.")
    cls = getattr(importlib.import_module(f"foxglove_schemas_protobuf.{short}_pb2"), short)
    msg = cls()
    msg.ParseFromString(data)
    assert msg.SerializeToString() == data, name


EXPECTED_FULL = {
    "/tf": "foxglove.FrameTransforms", "/events": "foxglove.Log", "/scene/robots": "foxglove.SceneUpdate",
    "/scene/terrain": "foxglove.SceneUpdate", "/scene/bars": "foxglove.SceneUpdate",
    "/scene/com": "foxglove.SceneUpdate", "/scene/com_path": "foxglove.SceneUpdate",
    "/scene/plan/supervisor": "foxglove.SceneUpdate", "/scene/support": "foxglove.SceneUpdate",
    "/scene/footholds": "foxglove.SceneUpdate", "/scene/targets": "foxglove.SceneUpdate",
    "/scene/cop": "foxglove.SceneUpdate", "/agent/1/outputs": "coloco.AgentOutputs",
    "/agent/2/torques": "coloco.JointTorques", "/bars/forces": "coloco.BarForces",
    "/planner/supervisor": "coloco.PlannerEvent", "/links/agent1_to_supervisor/com/agent/1": "coloco.LinkFate",
    "/links/supervisor_to_agent2/plan/supervisor": "coloco.LinkFate",
}


@pytest.mark.slow  # a full-order walk
def test_every_message_decodes_and_validates_against_foxglove_schemas(full_export: Path) -> None:
    messages = _read(full_export)
    schemas = {topic: name for topic, name, *_ in messages}
    for topic, name in EXPECTED_FULL.items():
        assert schemas.get(topic) == name, topic
    for _topic, name, encoding, _t, data, _decoded in messages:
        if encoding == "protobuf":
            _published_schema_round_trip(name, data)
    with open(full_export, "rb") as f:
        reader = make_reader(f)
        assert reader.get_summary().statistics.message_count == len(messages)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert "scenario" in meta["coloco.run"] and meta["coloco.foxglove"]["source_complete"] == "true"


def _world_poses(tfs: list) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Compose one FrameTransforms message into world poses (R, p) of every child frame."""
    parent = {t.child_frame_id: t for t in tfs}

    def pose(name: str) -> tuple[np.ndarray, np.ndarray]:
        if name == "world":
            return np.eye(3), np.zeros(3)
        t = parent[name]
        R0, p0 = pose(t.parent_frame_id)
        q = t.rotation
        R = pin.Quaternion(q.w, q.x, q.y, q.z).toRotationMatrix()
        return R0 @ R, p0 + R0 @ np.array([t.translation.x, t.translation.y, t.translation.z])

    return {name: pose(name) for name in parent}


@pytest.mark.slow  # a full-order walk
def test_the_frame_tree_puts_every_link_where_pinocchio_does(full_log: Path, full_export: Path) -> None:
    messages = _read(full_export)
    tf_ticks = defaultdict(dict)  # tick -> agent -> transforms
    for topic, _n, _e, t, _d, decoded in messages:
        if topic == "/tf":
            agent = int(decoded.transforms[0].child_frame_id.split("/")[0].removeprefix("agent"))
            tf_ticks[t // 1_000_000][agent] = list(decoded.transforms)
    assert set(tf_ticks) == set(range(0, max(tf_ticks) + 1, 1000 // SCENE_HZ))
    model = pin.buildModelFromUrdf(str(default_urdf_path()), pin.JointModelFreeFlyer())
    data = model.createData()
    checked = 0
    for env, _raw, _fates in iter_sent(full_log, keys=["state/agent/*"]):
        if env.tick not in tf_ticks or env.tick % 160:
            continue
        m = decode_message(env)
        pin.framesForwardKinematics(model, data, np.asarray(m.q))
        poses = _world_poses(tf_ticks[env.tick][m.agent])
        for link in ("torso", "fl_foot", "rr_shank", "arm_wrist", "ee"):
            R, p = poses[f"agent{m.agent}/{link}"]
            placement = data.oMf[model.getFrameId(link)]
            np.testing.assert_allclose(p, placement.translation, atol=1e-9)
            np.testing.assert_allclose(R, placement.rotation, atol=1e-9)
            checked += 1
    assert checked >= 5 * 2 * 4


@pytest.mark.slow  # a full-order walk
def test_bodies_payload_and_terrain_come_from_the_world_geometry(full_log: Path, full_export: Path) -> None:
    messages = _read(full_export)
    robots = next(d for topic, *_, d in messages if topic == "/scene/robots")
    ids = {e.id for e in robots.entities}
    assert {"agent1/torso", "agent2/fl_shank", "agent1/ee", "agent1/payload"} <= ids and "agent2/payload" not in ids
    assert all(e.frame_locked and (e.frame_id == e.id or e.id.endswith("/payload")) for e in robots.entities)
    torso = next(e for e in robots.entities if e.id == "agent1/torso")
    assert [(c.size.x, c.size.y, c.size.z) for c in torso.cubes] == [(0.80, 0.25, 0.16)]
    terrain = next(d for topic, *_, d in messages if topic == "/scene/terrain")
    scenario = scenario_from_log(full_log)
    setup = setup_from_scenario(scenario)
    tops = sorted(round(c.pose.position.z + 0.5 * c.size.z, 9) for c in terrain.entities[0].cubes)
    assert tops == sorted(round(h, 9) for _, _, h in setup.levels)
    description = setup.robot.description
    profile = StepProfile.from_config(world_config(fullorder_scenario(scenario, description), description).terrain)
    assert {round(h, 9) for h in profile.heights} <= set(tops) and len(profile.heights) > 0


@pytest.mark.slow  # a full-order walk
def test_bars_join_the_end_effectors_and_carry_the_logged_force(full_log: Path, full_export: Path) -> None:
    messages = _read(full_export)
    tfs = defaultdict(list)
    for topic, _n, _e, t, _d, decoded in messages:
        if topic == "/tf":
            tfs[t].extend(decoded.transforms)
    truth = {env.tick: decode_message(env) for env, _r, _f in iter_sent(full_log, keys=["truth/full"])}
    bars = [(t, d) for topic, _n, _e, t, _d, d in messages if topic == "/scene/bars"]
    assert len(bars) >= 10
    for t, update in bars[::5]:
        (bar,) = update.entities
        ends = [np.array([p.x, p.y, p.z]) for p in bar.lines[0].points]
        poses = _world_poses(tfs[t])
        np.testing.assert_allclose(ends[0], poses["agent1/ee"][1], atol=1e-9)
        np.testing.assert_allclose(ends[1], poses["agent2/ee"][1], atol=1e-9)
        m: FullTruth = truth[t // 1_000_000]
        logged = float(np.linalg.norm(np.asarray(m.bar_forces).reshape(2, 3), axis=1).mean())
        assert float(dict((kv.key, kv.value) for kv in bar.metadata)["force_N"]) == pytest.approx(logged, abs=1e-3)
    forces = [d for topic, *_, d in messages if topic == "/bars/forces"]
    assert len(forces) == len(truth) and max(f["bar_1"] for f in forces) > 1.0  # a 0.5 kg bar weighs 4.9 N


@pytest.mark.slow  # a full-order walk
def test_link_series_and_events_count_the_logged_fates(full_log: Path, full_export: Path) -> None:
    messages = _read(full_export)
    last = {}
    for topic, _n, _e, _t, _d, decoded in messages:
        if topic.startswith("/links/"):
            last[topic] = decoded
    summary = inspect(full_log)
    for link in summary["links"]:
        name = link_topic(link["from"], link["to"], link["key"])
        assert (last[name]["sent_total"], last[name]["dropped_total"]) == (link["sent"], link["dropped"]), name
    assert any(link["dropped"] for link in summary["links"])  # the lossy profile dropped something
    logs = [d for topic, *_, d in messages if topic == "/events"]
    plan_links = [link for link in summary["links"] if link["key"] == "plan/supervisor"]
    arrivals = [entry for entry in logs if "arrived after" in entry.message]
    assert len(arrivals) == sum(link["delivered"] for link in plan_links)
    assert sum("was lost" in entry.message for entry in logs) == sum(link["dropped"] for link in plan_links)
    assert logs[-1].message.startswith("run ended") and logs[-1].level == 2  # INFO: completed


def test_reduced_order_log_has_the_team_without_bodies(tmp_path: Path, capsys) -> None:
    messages = _read(_export(REDUCED_LOG, tmp_path / "reduced.mcap", capsys))
    topics = Counter(topic for topic, *_ in messages)
    for topic in ("/scene/com", "/scene/com_path", "/scene/plan/supervisor", "/scene/cop", "/scene/support",
                  "/scene/bars", "/scene/targets", "/scene/footholds", "/events", "/bars/forces"):
        assert topics[topic] > 0, topic
    assert not {"/tf", "/scene/robots", "/scene/terrain"} & set(topics)
    for _topic, name, encoding, _t, data, _d in messages:
        if encoding == "protobuf":
            _published_schema_round_trip(name, data)
    plans = [decode_message(env) for env, _r, _f in iter_sent(REDUCED_LOG, keys=["plan/supervisor"])]
    drawn = [d for topic, *_, d in messages if topic == "/scene/plan/supervisor"]
    assert len(drawn) == len(plans)
    for plan, update in zip(plans, drawn, strict=True):
        for i, entity in enumerate(update.entities):
            xy = [(p.x, p.y) for p in entity.lines[0].points]
            np.testing.assert_allclose(xy, np.asarray(plan.states)[:, 2 * i: 2 * i + 2], atol=1e-12)
    targets = next(d for topic, *_, d in messages if topic == "/scene/targets")
    scenario = scenario_from_log(REDUCED_LOG)
    for entity, target in zip(targets.entities, assemble.team(scenario).targets(), strict=True):
        cross = np.array([[p.x, p.y] for p in entity.lines[0].points])
        np.testing.assert_allclose(cross.mean(axis=0), target, atol=1e-12)


# -- the builder fed message by message (the interface a live view will use) ------------------


def _log(emission) -> Log_pb2.Log:
    """An emitted ``foxglove.Log``, encoded by the SDK and parsed with Foxglove's published schema."""
    return Log_pb2.Log.FromString(emission.message.encode())


def _reduced_builder() -> SceneBuilder:
    return SceneBuilder(setup_from_scenario(scenario_from_log(REDUCED_LOG)))


def test_a_plan_arrival_is_held_until_it_happens_and_a_lost_plan_is_reported_at_once() -> None:
    b = _reduced_builder()
    plan = next(decode_message(env) for env, _r, _f in iter_sent(REDUCED_LOG, keys=["plan/supervisor"]))
    assert isinstance(plan, PlanMessage)
    out = b.on_message("plan/supervisor", 320, plan, "supervisor", {"agent/1": [345], "agent/2": []})
    texts = [_log(e).message for e in out if e.topic == "/events"]
    assert any(t.startswith(f"supervisor planned sample {plan.sample} ") for t in texts)
    assert [t for t in texts if "was lost" in t] and not [t for t in texts if "arrived" in t]
    assert all(e.log_time <= 320_000_000 for e in out)
    assert not b.release(344)
    (arrival,) = b.release(345)
    assert arrival.log_time == 345_000_000 and "arrived after 25 ms" in _log(arrival).message
    assert not b.finish()


@pytest.mark.slow  # a full-order walk
def test_falls_and_qp_fallbacks_become_log_messages_once_per_episode(full_log: Path) -> None:
    b = SceneBuilder(setup_from_scenario(scenario_from_log(full_log)))
    diag = next(decode_message(env) for env, _r, _f in iter_sent(full_log, keys=["diag/agent/1"]))
    truth = next(decode_message(env) for env, _r, _f in iter_sent(full_log, keys=["truth/full"]))
    assert isinstance(diag, AgentDiagnostics) and isinstance(truth, FullTruth)

    def logs(out):
        return [(_log(e).level, _log(e).message) for e in out if e.topic == "/events"]

    fallback = type(diag).from_body(diag.to_body() | {"fallback": True, "status": "PIQP_PRIMAL_INFEASIBLE"})
    assert logs(b.on_message("diag/agent/1", 100, diag)) == [(2, "domain 1 (start) starts at t = 0.100 s")]
    assert logs(b.on_message("diag/agent/1", 101, fallback)) == [
        (3, "QP fallback from tick 101 (PIQP status PIQP_PRIMAL_INFEASIBLE)")]  # 3 = WARNING
    assert logs(b.on_message("diag/agent/1", 102, fallback)) == []
    assert logs(b.on_message("diag/agent/1", 105, diag)) == [(2, "QP solved again after 4 fallback ticks")]
    fallen = type(truth).from_body(truth.to_body() | {"fallen": [1.0, 0.0]})
    assert [m for lvl, m in logs(b.on_message("truth/full", 200, fallen)) if lvl == 4] == [  # 4 = ERROR
        f"agent 1 fell at t = {fallen.t:.3f} s"]
    assert logs(b.on_message("truth/full", 201, fallen)) == []


# -- the shipped layout ---------------------------------------------------------------------------


@pytest.mark.slow  # a full-order walk
def test_the_shipped_layout_is_current_installed_and_plots_exported_topics(full_export: Path) -> None:
    assert layout.main(["--check"]) == 0
    shipped = json.loads((files("coloco.deploy.foxglove") / "layout.json").read_text(encoding="utf-8"))
    text = json.dumps(shipped)
    for panel in ("ThreeDee", "Plot", "Log"):
        assert f'"panelType": "{panel}"' in text
    values = [p["value"] for p in _panels(shipped["content"]) for p in p.get("config", {}).get("paths", [])]
    topics = {topic: d for topic, *_, d in _read(full_export)}
    three_d = next(p for p in _panels(shipped["content"]) if p["panelType"] == "ThreeDee")
    shown = {topic for topic, settings in three_d["config"]["topics"].items() if settings["visible"]}
    assert {topic for topic in topics if topic.startswith("/scene/")} <= shown
    assert len(values) == 2 * 3 + 2 * 3 + 2 * 2  # y per agent, FL torques per agent, two links per agent
    for value in values:
        topic, field = value.rsplit(".", 1)
        assert topic in topics, value
        assert field in topics[topic] or field == "delay_ms", value


def _panels(node: dict) -> list[dict]:
    if node.get("type") == "panel":
        return [node]
    return [p for item in node.get("items", []) for p in _panels(item["content"])]


def test_a_lower_series_rate_thins_dense_series_and_keeps_sparse_ones(tmp_path: Path, capsys) -> None:
    out = tmp_path / "thin.mcap"
    assert main(["export", str(REDUCED_LOG), "--format", "foxglove", "--out", str(out), "--series-hz", "100"]) == 0
    capsys.readouterr()
    topics = Counter(topic for topic, *_ in _read(out))
    ticks = inspect(REDUCED_LOG)["ticks"]["last"] + 1
    assert topics["/links/simhost_to_agent1/state/agent/1"] == ticks // 10  # one state per tick, every 10th kept
    plans = sum(1 for _ in iter_sent(REDUCED_LOG, keys=["plan/supervisor"]))
    assert topics["/links/supervisor_to_agent1/plan/supervisor"] == topics["/scene/plan/supervisor"] == plans


def test_a_run_failure_in_the_launchers_summary_becomes_an_error_event(tmp_path: Path, capsys) -> None:
    """A killed role is in ``summary.json`` (``coloco launch`` writes it beside the log), not in the log."""
    log = tmp_path / "run" / "log.mcap"
    log.parent.mkdir()
    log.write_bytes(REDUCED_LOG.read_bytes())
    run_id = inspect(log)["metadata"]["coloco.run"]["run_id"]
    failure = {"role": "agent/2", "tick": 700, "reason": "was killed by SIGKILL"}
    summary = log.parent / "summary.json"

    def errors() -> list[tuple[int, str]]:
        messages = _read(_export(log, tmp_path / f"scene-{len(list(tmp_path.iterdir()))}.mcap", capsys))
        return [(t // 1_000_000, d.message) for topic, _n, _e, t, _b, d in messages
                if topic == "/events" and d.level == 4]  # 4 = ERROR

    summary.write_text(json.dumps({"run_id": run_id, "ok": False, "failure": failure}))
    assert errors() == [(700, "failure: reason=was killed by SIGKILL role=agent/2")]
    summary.write_text(json.dumps({"run_id": "another-run", "ok": False, "failure": failure}))
    assert errors() == []


def test_the_scene_of_a_log_comes_in_time_order() -> None:
    times = [e.log_time for e in log_emissions(REDUCED_LOG, log_setup(REDUCED_LOG))]
    assert len(times) > 1000 and times == sorted(times)


def test_an_envelope_that_does_not_decode_shows_nothing_but_releases_what_is_due() -> None:
    b = _reduced_builder()
    sent = list(iter_sent(REDUCED_LOG, keys=["plan/supervisor"]))
    env, _raw, deliveries = sent[0]
    assert any(e.topic == "/scene/plan/supervisor" for e in b.on_envelope(env, deliveries))
    arrival = min(t for ticks in deliveries.values() for t in ticks)
    broken = dataclasses.replace(sent[1].envelope, tick=arrival, body={"planner": "supervisor"})
    out = b.on_envelope(broken, {})
    assert out and all(e.topic == "/events" and "arrived after" in _log(e).message for e in out)


def test_export_checks_its_output_before_reading_the_log(tmp_path: Path, capsys) -> None:
    assert main(["export", str(REDUCED_LOG), "--format", "foxglove", "--out", str(tmp_path)]) == 2
    assert "is a folder, not a file" in capsys.readouterr().err
    assert main(["export", str(REDUCED_LOG), "--format", "foxglove", "--out", str(REDUCED_LOG)]) == 2
    assert "is the input file itself" in capsys.readouterr().err
