"""The run review: KPIs against values computed here from the raw messages, report, compare, bad input."""

from __future__ import annotations

import base64
import json
import re
import shutil
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock

from support.message_samples import message_class
from support.ros_env import require_built_workspace
from uvms_mission import bag
from uvms_mission.review import ReviewError, compare, load_run, review
from uvms_mission.review_cli import main

from .synthetic import REPO, SCENARIO, TOPICS, RunSpec, planar_end_effector, truncate, write_run, write_scenario_run

IMAGES = {"task.png", "joints.png", "trajectories.png", "scene.png", "guidance.png", "animation.gif"}


def raw_messages(run: Path) -> dict[str, list[tuple[int, Any]]]:
    """(log time ns, message) per topic, deserialised with rclpy from the bag's raw CDR."""
    out: dict[str, list[tuple[int, Any]]] = defaultdict(list)
    for record in bag.read_messages(run / "bag"):
        out[record.topic].append((record.log_time, deserialize_message(record.data, message_class(record.type_name))))
    return out


def stamp(message: Any) -> float:
    return message.header.stamp.sec + message.header.stamp.nanosec * 1e-9


def wrap(angle: float) -> float:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def stamp_ns(message: Any) -> int:
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


def expected_kpis(raw: dict[str, list[tuple[int, Any]]]) -> dict[str, Any]:
    """The KPIs of a synthetic 7.1.1-like run computed directly from its messages (closed-form planar FK)."""
    joints = [m for _log, m in raw["/uvms/joint_states"]]
    by_stamp = {stamp_ns(m): dict(zip(m.name, m.position)) for m in joints}

    def end_effector(q: dict[str, float]) -> np.ndarray:
        return planar_end_effector(np.array([q[n] for n in ("q_v1", "q_v2", "q_v3")]),
                                   np.array([q[n] for n in ("q_m1", "q_m2", "q_m3")]))

    task_norms, ee_position, ee_orientation = [], [], []
    for _log, desired in raw["/uvms/task_reference"]:
        actual = dict(by_stamp[stamp_ns(desired)])
        pose = end_effector(actual)
        actual.update(q_t1=pose[0], q_t2=pose[1], q_t3=pose[2])       # q_a of the task chain, Eq. 7.3
        wanted = dict(zip(desired.name, desired.position))
        errors = [wrap(wanted[n] - actual[n]) if n in ("q_v3", "q_t3") else wanted[n] - actual[n] for n in wanted]
        task_norms.append(np.sqrt(np.sum(np.square(errors))))
        ee_position.append(np.hypot(wanted["q_t1"] - pose[0], wanted["q_t2"] - pose[1]))
        ee_orientation.append(abs(wrap(wanted["q_t3"] - pose[2])))
    step = stamp_ns(joints[1]) - stamp_ns(joints[0])
    reference_for = {stamp_ns(m) + step: dict(zip(m.name, m.position))
                     for _log, m in raw["/uvms/reference_joint_states"]}
    closure, vehicle = [], []
    for message in joints:
        q = dict(zip(message.name, message.position))
        vehicle.append((q["q_v1"], q["q_v2"], q["q_v3"]))
        if stamp_ns(message) in reference_for:
            planned, pose = reference_for[stamp_ns(message)], end_effector(q)
            closure.append(max(abs(planned["q_t1"] - pose[0]), abs(planned["q_t2"] - pose[1]),
                               abs(wrap(planned["q_t3"] - pose[2]))))
    vehicle_array = np.array(vehicle)
    times = np.array([stamp(m) for m in joints])
    dt = np.diff(times)
    steps = np.hypot(*np.diff(vehicle_array[:, :2], axis=0).T)
    moving = (steps > 0.01 * dt) | (np.abs(np.diff(vehicle_array[:, 2])) > 0.01 * dt)
    states = [(stamp(m), m.systems[0].state) for _log, m in raw["/uvms/operating_state"]]
    switch_times = [t for (t, s), (_t0, s0) in zip(states[1:], states[:-1]) if s != s0]
    velocities = np.array([m.velocity for m in joints])
    jumps = []
    for switch in switch_times:
        later = [k for k in range(1, len(joints)) if abs(times[k] - switch) <= 0.05 + 1e-6]
        jumps.append(max(np.max(np.abs(velocities[k] - velocities[k - 1])) for k in later))
    status = [m for _log, m in raw["/uvms/guidance_status"]]
    solve = np.array([m.solve_time for m in status])
    finals = [dict((kv.key, kv.value) for kv in s.values) for _log, m in raw.get("/diagnostics", []) for s in m.status]
    return {
        "task_error_max": max(task_norms),
        "task_error_rms": float(np.sqrt(np.mean(np.square(task_norms)))),
        "ee_position_error_max": max(ee_position),
        "ee_position_error_rms": float(np.sqrt(np.mean(np.square(ee_position)))),
        "ee_orientation_error_max": max(ee_orientation),
        "closure_residual_fk_max": max(closure),
        "vehicle_travel": float(np.sum(steps)),
        "vehicle_time_moving": float(np.sum(dt[moving])),
        "state_switches": len(switch_times),
        "velocity_jump_at_switch_max": max(jumps) if jumps else None,
        "solve_time_median": float(np.median(solve)) * 1e3,
        "solve_time_p99": float(np.percentile(solve, 99)) * 1e3,
        "condition_number_max": max(m.condition_number for m in status),
        "closure_residual_max": max(m.closure_residual for m in status),
        "guidance_held_ticks": sum(bool(m.flags & 4) for m in status),
        "real_time_factor": float(finals[-1]["real_time_factor"]) if finals else None,
        "switch_times": switch_times,
    }


def check_kpis(kpis_file: Path, expected: dict[str, Any]) -> None:
    kpis = json.loads(kpis_file.read_text())["kpis"]
    for name, value in expected.items():
        if name == "switch_times":
            assert [s["time"] for s in kpis["state_switches"]["detail"]] == pytest.approx(value, abs=1e-9)
        elif value is None:
            assert kpis[name]["value"] is None, name
        else:
            assert kpis[name]["value"] == pytest.approx(value, rel=1e-7, abs=1e-10), name


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """An abrupt-like run (big velocity jump), a gentler one, and a truncated copy of the first."""
    require_built_workspace()
    root = tmp_path_factory.mktemp("review")
    first = write_run(root / "abrupt")
    second = write_run(root / "smooth", RunSpec(jump=0.05, task_offset=0.02))
    return {"abrupt": first, "smooth": second, "truncated": truncate(first, root / "killed", 0.6)}


@pytest.fixture(scope="module")
def reviewed(runs: dict[str, Path]) -> Path:
    """The full review (with animation) of the abrupt run, into its run folder."""
    review(runs["abrupt"], scenario=SCENARIO)
    return runs["abrupt"] / "review"


def test_kpis_match_the_raw_messages(runs: dict[str, Path], reviewed: Path) -> None:
    expected = expected_kpis(raw_messages(runs["abrupt"]))
    assert expected["state_switches"] == 2 and expected["velocity_jump_at_switch_max"] > 0.4
    check_kpis(reviewed / "kpis.json", expected)
    document = json.loads((reviewed / "kpis.json").read_text())
    assert document["kpis"]["real_time_factor"]["value"] == 2.0
    assert document["kpis"]["real_time_factor"]["detail"]["wall_time_s"] == pytest.approx(1.5)
    assert document["complete"] is True and document["warnings"] == []
    assert document["kpis"]["grasp_position_error_max"]["value"] is None  # 7.1.1 has no grasp
    assert "task_error_max" in (reviewed / "kpis.md").read_text()


def test_report_embeds_every_image_and_every_file_exists(reviewed: Path) -> None:
    assert {p.name for p in reviewed.iterdir()} >= IMAGES | {"report.html", "kpis.json", "kpis.md"}
    text = (reviewed / "report.html").read_text()
    tags = re.findall(r'<img src="data:image/(\w+);base64,([^"]+)" data-file="([^"]+)"', text)
    assert {name for _kind, _data, name in tags} == IMAGES
    for kind, data, name in tags:
        file = reviewed / name
        assert file.is_file() and file.stat().st_size > 0
        assert base64.b64decode(data) == file.read_bytes()
        assert kind == file.suffix[1:]
    for link in re.findall(r'href="([^"]+)"', text):
        assert (reviewed / link).is_file()


def test_truncated_bag_still_reviews(runs: dict[str, Path], tmp_path: Path) -> None:
    result = review(runs["truncated"], tmp_path / "out", scenario=SCENARIO, animation=False)
    raw = raw_messages(runs["truncated"])
    full = len(raw_messages(runs["abrupt"])["/uvms/joint_states"])
    assert 0 < len(raw["/uvms/joint_states"]) < full
    document = json.loads(result.kpi_json.read_text())
    assert document["complete"] is False
    assert "/diagnostics" not in raw and document["kpis"]["real_time_factor"]["value"] is None
    assert document["kpis"]["real_time_factor"]["note"].startswith("not available")
    check_kpis(result.kpi_json, expected_kpis(raw))


def test_compare_gives_the_kpi_differences(runs: dict[str, Path], tmp_path: Path) -> None:
    output, differences = compare(runs["abrupt"], runs["smooth"], tmp_path / "cmp", scenario=SCENARIO)
    a, b = (expected_kpis(raw_messages(runs[name])) for name in ("abrupt", "smooth"))
    for name in ("task_error_max", "velocity_jump_at_switch_max", "ee_position_error_max", "vehicle_travel"):
        assert differences[name]["b_minus_a"] == pytest.approx(b[name] - a[name], rel=1e-7, abs=1e-10), name
    assert differences["velocity_jump_at_switch_max"]["b_minus_a"] < 0
    saved = json.loads((output / "compare.json").read_text())["kpis"]
    assert saved["task_error_max"]["b_minus_a"] == pytest.approx(differences["task_error_max"]["b_minus_a"])
    assert (output / "compare.png").is_file() and 'data-file="compare.png"' in (output / "compare.html").read_text()


def test_without_scenario_the_kinematic_kpis_say_why(runs: dict[str, Path], tmp_path: Path) -> None:
    result = review(runs["abrupt"], tmp_path / "out", animation=False)
    kpis = {k.name: k for k in result.kpis}
    assert kpis["ee_position_error_max"].value is None and "scenario" in kpis["ee_position_error_max"].note
    # Only the hardware primaries (the vehicle, while stationary) are measured without the scene.
    raw = raw_messages(runs["abrupt"])
    actual = {stamp_ns(m): dict(zip(m.name, m.position)) for _log, m in raw["/uvms/joint_states"]}
    vehicle_errors = [np.sqrt(sum((value - actual[stamp_ns(m)][name]) ** 2 for name, value in zip(m.name, m.position)
                                  if name.startswith("q_v")))
                      for _log, m in raw["/uvms/task_reference"] if "q_v1" in m.name]
    assert kpis["task_error_max"].value == pytest.approx(max(vehicle_errors), rel=1e-9)
    assert "q_t1, q_t2, q_t3: not in /uvms/joint_states" in kpis["task_error_max"].note
    assert {p.name for p in result.images.values()} == {"task.png", "joints.png", "guidance.png"}


def test_missing_topics_are_reported_not_recorded(tmp_path: Path) -> None:
    require_built_workspace()
    with bag.create_bag(tmp_path / "run" / "bag") as writer:
        writer.add_topic("/uvms/joint_states", "sensor_msgs/msg/JointState",
                         [bag.QosProfileRecord("keep_last", 10, "reliable", "volatile")])
        joint_state = message_class("sensor_msgs/msg/JointState")
        for k in range(5):
            message = joint_state(name=["q_a"], position=[0.1 * k], velocity=[0.1])
            message.header.stamp.nanosec = k * 10_000_000
            writer.write("/uvms/joint_states", serialize_message(message), 1_000 + k)
    result = review(tmp_path / "run", animation=False)
    kpis = {k.name: k for k in result.kpis}
    assert kpis["solve_time_median"].value is None and "not recorded" in kpis["solve_time_median"].note
    assert kpis["state_switches"].value is None
    assert kpis["real_time_factor"].value is None and kpis["real_time_factor"].note.startswith("not available")
    assert json.loads(result.kpi_json.read_text())["not_recorded"][0] == "/uvms/reference_joint_states"


def test_bad_input_gets_a_one_line_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    require_built_workspace()
    text = tmp_path / "notes.mcap"
    text.write_text("not a bag\n")
    with bag.create_bag(tmp_path / "clock_only") as writer:
        writer.add_topic("/clock", "rosgraph_msgs/msg/Clock",
                         [bag.QosProfileRecord("keep_last", 1, "reliable", "volatile")])
        writer.write("/clock", serialize_message(Clock()), 1)
    cases = {tmp_path / "absent": "no such file", text: "not an MCAP file",
             tmp_path / "clock_only": "no message on any suite topic"}
    for path, reason in cases.items():
        assert main([str(path)]) == 1
        error = capsys.readouterr().err.strip()
        assert len(error.splitlines()) == 1 and reason in error and str(path) in error
        with pytest.raises(ReviewError):
            load_run(path)


def test_cli_review_and_compare(runs: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([str(runs["smooth"] / "bag"), "--scenario", str(SCENARIO), "--output", str(tmp_path / "r"),
                 "--no-animation"]) == 0
    out = capsys.readouterr().out
    assert "| task_error_max |" in out and "review written to" in out
    assert not (tmp_path / "r" / "animation.gif").exists() and (tmp_path / "r" / "scene.png").is_file()
    assert main(["--compare", str(runs["abrupt"]), str(runs["smooth"]), "--output", str(tmp_path / "c")]) == 0
    assert "B − A" in capsys.readouterr().out


def test_a_message_that_gained_fields_decodes_from_the_recorded_schema(tmp_path: Path) -> None:
    """A recorded schema unlike the installed one (here GuidanceStatus with an extra field) still reads."""
    require_built_workspace()
    from mcap_ros2._dynamic import serialize_dynamic

    type_name = "uvms_msgs/msg/GuidanceStatus"
    definition = bag.message_definition(type_name).replace("string message", "string message\nfloat64 solve_budget", 1)
    encode = serialize_dynamic(type_name, definition)[type_name]
    with bag.create_bag(tmp_path / "run" / "bag") as writer:
        writer.add_channel("/uvms/guidance_status", type_name, definition,
                           bag.serialize_qos_profiles([bag.QosProfileRecord("keep_last", 10, "reliable", "volatile")]))
        for k in range(4):
            status = {"header": {"stamp": {"sec": k, "nanosec": 0}, "frame_id": ""}, "solve_time": 0.001 * (k + 1),
                      "condition_number": 5.0 + k, "closure_residual": 0.0, "task_error": 0.0, "velocity_residual": 0.0,
                      "chain_revision": 0, "rank": 3, "damping": 0.0, "flags": 0, "message": "", "solve_budget": 0.01}
            writer.write("/uvms/guidance_status", encode(status), 1_000 + k)
    run = load_run(tmp_path / "run")
    assert run.status["solve_time"].tolist() == pytest.approx([0.001, 0.002, 0.003, 0.004])
    assert run.status["time"].tolist() == [0.0, 1.0, 2.0, 3.0]


def test_foxglove_layout_shows_existing_fields_of_suite_topics() -> None:
    require_built_workspace()
    layout = json.loads((REPO / "ros2_ws" / "src" / "uvms_mission" / "config" / "foxglove_layout.json").read_text())
    panels = layout["configById"]

    def leaves(node: Any) -> list[str]:
        if isinstance(node, str):
            tabs = panels[node].get("tabs", [])
            return [node] + [leaf for tab in tabs for leaf in leaves(tab["layout"])]
        return leaves(node["first"]) + leaves(node["second"])

    shown = leaves(layout["layout"])
    assert set(shown) == set(panels)
    types = {topic: type_name for topic, (type_name, _qos) in TOPICS.items()}
    types["/diagnostics"] = "diagnostic_msgs/msg/DiagnosticArray"
    types["/uvms/scene_markers"] = "visualization_msgs/msg/MarkerArray"
    paths = [p["value"] for c in panels.values() for p in c.get("paths", [])]
    paths += [c[key] for c in panels.values() for key in ("topicPath", "topicToRender") if key in c]
    paths += [topic for c in panels.values() for topic in c.get("topics", {})]
    assert "/uvms/scene_markers" in panels["3D!scene"]["topics"]
    for value in paths:
        topic, _, field_path = value.partition(".")
        assert topic in types, value
        if field_path:
            field = re.match(r"\w+", field_path).group(0)
            assert field in message_class(types[topic]).get_fields_and_field_types(), value


def test_a_scenario_that_does_not_match_the_bag_is_an_error(runs: dict[str, Path]) -> None:
    with pytest.raises(ReviewError, match="does not match.*q_v1_1"):
        load_run(runs["abrupt"], scenario=REPO / "ros2_ws" / "src" / "uvms_core" / "scenarios" / "7.4.1.yaml")


def test_a_spatial_scene_reviews_with_3d_views(tmp_path: Path) -> None:
    require_built_workspace()
    scenarios = tmp_path / "scenarios"
    scenarios.mkdir()
    (tmp_path / "chains").symlink_to(REPO / "ros2_ws" / "src" / "uvms_core" / "chains")
    scenario = scenarios / "spatial.yaml"
    scenario.write_text((Path(__file__).parent / "spatial_smoke.yaml").read_text())
    run = write_scenario_run(tmp_path / "run", scenario, duration=0.5)
    result = review(run, scenario=scenario)
    kpis = {k.name: k.value for k in result.kpis}
    assert kpis["closure_residual_fk_max"] < 1e-9 and kpis["ee_position_error_max"] > 0
    assert {p.name for p in result.images.values()} == IMAGES


def copy_with_active_chain(source: Path, folder: Path, scenario_file: str) -> Path:
    """A copy of a run's bag whose active chain names ``scenario_file`` (as the mission's does)."""
    chain = message_class("uvms_msgs/msg/ActiveChain")(scenario_file=scenario_file, variable_names=["q_v1"])
    latched = bag.serialize_qos_profiles([bag.QosProfileRecord("keep_last", 1, "reliable", "transient_local")])
    with bag.create_bag(folder / "bag") as writer:
        for record in bag.read_messages(source / "bag"):
            if not writer.has_topic(record.topic):
                writer.add_channel(record.topic, record.type_name, bag.message_definition(record.type_name), latched)
            if record.topic != "/uvms/active_chain":
                writer.write(record.topic, record.data, record.log_time)
        writer.write("/uvms/active_chain", serialize_message(chain), 1)
    return folder


def test_the_scenario_comes_from_the_active_chain_message(runs: dict[str, Path], tmp_path: Path) -> None:
    """The scenario file the active chain names is enough to build the scene."""
    result = review(copy_with_active_chain(runs["abrupt"], tmp_path / "run", str(SCENARIO)), animation=False)
    kpis = {k.name: k.value for k in result.kpis}
    expected = expected_kpis(raw_messages(runs["abrupt"]))
    assert kpis["ee_position_error_max"] == pytest.approx(expected["ee_position_error_max"], rel=1e-7)
    assert "scene.png" in {p.name for p in result.images.values()} and result.warnings == []


def test_a_scenario_file_that_is_gone_is_a_warning(runs: dict[str, Path], tmp_path: Path) -> None:
    gone = str(tmp_path / "elsewhere" / "moved.yaml")
    result = review(copy_with_active_chain(runs["abrupt"], tmp_path / "run", gone), animation=False)
    assert result.warnings == [f"scenario file {gone} (named by /uvms/active_chain) not found: pass --scenario"]
    kpis = {k.name: k for k in result.kpis}
    assert kpis["ee_position_error_max"].value is None and "--scenario" in kpis["ee_position_error_max"].note
    assert "warning:</strong> scenario file" in (tmp_path / "run" / "review" / "report.html").read_text()


def test_a_corrupt_chunk_marks_the_bag_incomplete(runs: dict[str, Path], tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """A closed file with a damaged chunk reads up to it; the review says so instead of calling it complete."""
    damaged = tmp_path / "damaged"
    shutil.copytree(runs["abrupt"], damaged)
    mcap = next((damaged / "bag").glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    data[len(data) // 2:len(data) // 2 + 64] = bytes(64)
    mcap.write_bytes(bytes(data))
    assert main([str(damaged), "--scenario", str(SCENARIO), "--no-animation"]) == 0
    document = json.loads((damaged / "review" / "kpis.json").read_text())
    read = sum(document["topics"].values())
    full = sum(1 for _record in bag.read_messages(runs["abrupt"] / "bag"))
    assert document["complete"] is False and 0 < read < full
    assert document["warnings"] == [f"the file's summary counts {full} messages, {read} could be read "
                                    "(a corrupt chunk ends the reading)"]
    assert "warning: the file's summary counts" in capsys.readouterr().out


def test_report_shows_the_main_jobs_outcome_and_timing(runs: dict[str, Path], tmp_path: Path) -> None:
    run = tmp_path / "run"
    shutil.copytree(runs["abrupt"], run, ignore=shutil.ignore_patterns("review"))
    mcap = next((run / "bag").glob("*.mcap"))
    summary = {"outcome": "run complete", "ticks": 150, "held_ticks": 0, "wall_time": 1.5, "total_wall_time": 4.25,
               "real_time_factor": 2.0, "bag": str(mcap), "counted_nodes": ["uvms_mission", "uvms_sim"],
               "published_counts": {"/uvms/joint_states": 151, "/clock": 151}, "messages_lost": {}}
    (run / "summary.json").write_text(json.dumps(summary))
    text = (review(run / "bag", scenario=SCENARIO, animation=False).report).read_text()
    assert "outcome: <strong>run complete</strong>; 150 ticks, 0 held" in text
    assert "wall time 1.50 s stepping, 4.25 s in all; real-time factor 2.0" in text
    assert "publisher counts of uvms_mission, uvms_sim: 302 published, lost in the bag: none" in text
    assert "7.1.1" in text and "not recorded: nothing" not in text
    # A summary of another bag is not this run's.
    (run / "summary.json").write_text(json.dumps({**summary, "bag": str(tmp_path / "other" / mcap.name)}))
    text = (review(run / "bag", scenario=SCENARIO, animation=False).report).read_text()
    assert "no summary of the main job next to this bag" in text and "outcome:" not in text


def test_the_runs_foxglove_layout_points_at_its_task_variables(runs: dict[str, Path], tmp_path: Path) -> None:
    result = review(runs["abrupt"], tmp_path / "out", scenario=SCENARIO, animation=False)
    layout = json.loads(result.layout.read_text())
    first = raw_messages(runs["abrupt"])["/uvms/task_reference"][0][1]
    task_paths = [p for p in layout["configById"]["Plot!task"]["paths"] if p["value"].startswith("/uvms/task_ref")]
    shown = [first.name[int(re.search(r"\[(\d+)\]", p["value"]).group(1))] for p in task_paths]
    assert shown == ["q_t1", "q_t2", "q_t3"] and [p["label"] for p in task_paths] == [f"desired {n}" for n in shown]
    joints = raw_messages(runs["abrupt"])["/uvms/joint_states"][0][1]
    labels = [p["label"] for p in layout["configById"]["Plot!positions"]["paths"] if p["label"].startswith("actual")]
    assert labels == [f"actual {name}" for name in joints.name[:len(labels)]]


def test_the_runs_foxglove_layout_follows_the_runs_namespace(runs: dict[str, Path]) -> None:
    from dataclasses import replace

    from uvms_mission.review.foxglove import run_layout

    run = replace(load_run(runs["abrupt"], SCENARIO), namespace="/rov1")
    panels = run_layout(run)["configById"].values()
    values = [p["value"] for c in panels for p in c.get("paths", [])]
    values += [c[key] for c in panels for key in ("topicPath", "topicToRender") if key in c]
    values += [topic for c in panels for topic in c.get("topics", {})]
    assert "/rov1/uvms/scene_markers" in values
    assert values and all(v.startswith(("/rov1/uvms/", "/rov1/diagnostics")) for v in values), values


def test_the_summary_and_the_kpis_count_the_same_state_switches(runs: dict[str, Path], reviewed: Path) -> None:
    from uvms_bringup.run_summary import RunSummary, summarise_bag

    summary = RunSummary("synthetic", "run complete", True)
    summarise_bag(summary, runs["abrupt"] / "bag")
    kpis = json.loads((reviewed / "kpis.json").read_text())["kpis"]
    assert summary.state_switches == kpis["state_switches"]["value"] == 2
    assert len(summary.operating_states) == 3   # the initial state and one message per switch
    assert "operating states: 3 recorded, 2 switches" in summary.lines()
