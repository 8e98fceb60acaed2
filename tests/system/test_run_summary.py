"""The main job's summary from a bag (no DDS): held ticks, ERROR statuses, revisions, ticks after a stall."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from uvms_msgs.msg import ActiveChain, GuidanceStatus

from support.ros_env import require_built_workspace
from uvms_bringup.run_suite import judge_run
from uvms_bringup.run_summary import TICKS_FROM_BAG, TICKS_FROM_SIM, RunSummary, summarise_bag, write_summary
from uvms_core.messages import FLAG_HOLD
from uvms_core.outcome import COMPLETE, COMPLETED_WITH_FAULTS, EXIT_COMPLETED_WITH_FAULTS, EXIT_FAILED
from uvms_mission import bag

from .synthetic import LATCHED, STREAM, _time, run_complete

TOPICS = {"/uvms/joint_states": ("sensor_msgs/msg/JointState", STREAM),
          "/uvms/guidance_status": ("uvms_msgs/msg/GuidanceStatus", STREAM),
          "/uvms/active_chain": ("uvms_msgs/msg/ActiveChain", LATCHED),
          "/diagnostics": ("diagnostic_msgs/msg/DiagnosticArray", STREAM)}
HELD = range(40, 60)  # ticks guidance held in the recorded runs
COUNTS = {"uvms_mission": {}, "uvms_guidance": {}, "uvms_sim": {}}


def _status(level: bytes, node: str, message: str, values: dict[str, str], t: float) -> DiagnosticArray:
    array = DiagnosticArray(status=[DiagnosticStatus(level=level, name=f"{node}: x", message=message,
                                                     values=[KeyValue(key=k, value=v) for k, v in values.items()])])
    array.header.stamp = _time(t)
    return array


def _record(folder: Path, ticks: int, sim_report: bool, task_error: float = 1e-6, held: range = HELD,
            errors: bool = True) -> Path:
    """A bag of ``ticks`` steps: joint states 0..ticks, a status per tick (``held`` ones with FLAG_HOLD),
    revisions 1 and 1001 ('ROGUE'), an ERROR of guidance if ``errors``, every node's (empty) published counts,
    and the sim's final report if ``sim_report``."""
    with bag.create_bag(folder) as writer:
        for topic, (type_name, qos) in TOPICS.items():
            writer.add_topic(topic, type_name, [qos])

        def write(topic: str, message: object, t: float) -> None:
            writer.write(topic, serialize_message(message), int(1e9 * (100 + t)))

        write("/uvms/active_chain", ActiveChain(revision=1, scenario_name="7.1.1"), 0.0)
        for k in range(ticks + 1):
            joints = JointState(name=["q_v1"], position=[0.0])
            joints.header.stamp = _time(k * 0.01)
            write("/uvms/joint_states", joints, k * 0.01)
            if k == 30:
                write("/uvms/active_chain", ActiveChain(revision=1001, scenario_name="ROGUE"), k * 0.01)
            if k < ticks:
                status = GuidanceStatus(task_error=task_error, closure_residual=1e-6, flags=FLAG_HOLD * (k in held),
                                        message="holding: test" if k in held else "")
                status.header.stamp = _time(k * 0.01)
                write("/uvms/guidance_status", status, k * 0.01)
        if errors:
            write("/diagnostics", _status(DiagnosticStatus.ERROR, "uvms_guidance", "foreign publisher on /x",
                                          {"topic": "/x", "publisher": "/rogue"}, 0.3), 0.3)
        write("/diagnostics", _status(DiagnosticStatus.WARN, "uvms_sim", "a warning", {}, 0.4), 0.4)
        for node in COUNTS:
            write("/diagnostics", _status(DiagnosticStatus.OK, node, "published counts", {}, 0.5), 0.5)
        if sim_report:
            write("/diagnostics", run_complete(ticks * 0.01, 1.0, ticks * 0.01), ticks * 0.01)
    return folder


def test_a_run_with_held_ticks_and_an_error_completed_with_faults(tmp_path: Path) -> None:
    require_built_workspace()
    summary = RunSummary("x", COMPLETE, True)
    summarise_bag(summary, _record(tmp_path / "bag", 100, sim_report=True))
    judge_run(summary, reached_end=True)
    assert (summary.outcome, summary.ok, summary.exit_code) == (COMPLETED_WITH_FAULTS, False,
                                                                EXIT_COMPLETED_WITH_FAULTS)
    assert summary.held_ticks == len(HELD)
    assert summary.hold_episodes == ["t = 0.4-0.59 s (20 ticks): holding: test"]
    assert [(s.node, s.message, s.values) for s in summary.error_statuses] == [
        ("uvms_guidance", "foreign publisher on /x", {"topic": "/x", "publisher": "/rogue"})]
    assert [(r["revision"], r["scenario_name"]) for r in summary.chain_revisions] == [(1, "7.1.1"), (1001, "ROGUE")]
    assert summary.faults == ["20 ticks held (FLAG_HOLD)", "1 ERROR statuses on /diagnostics from uvms_guidance"]
    text = "\n".join(summary.lines())
    assert "outcome: completed with faults" in text and "fault: 20 ticks held" in text
    assert "ERROR uvms_guidance at t = 0.3 s: foreign publisher on /x" in text and "1001 ('ROGUE'" in text


def test_errors_beyond_the_bounds_are_faults_and_a_clean_run_is_complete(tmp_path: Path) -> None:
    require_built_workspace()
    over = RunSummary("x", COMPLETE, True, task_bound=1e-3)
    summarise_bag(over, _record(tmp_path / "over", 50, True, task_error=2e-3, held=range(0), errors=False))
    judge_run(over, reached_end=True)
    assert over.faults == ["max task error 0.002 is not within the scenario's bound 0.001"]
    assert over.exit_code == EXIT_COMPLETED_WITH_FAULTS
    clean = RunSummary("x", COMPLETE, True)
    summarise_bag(clean, _record(tmp_path / "clean", 50, True, held=range(0), errors=False))
    judge_run(clean, reached_end=True)
    assert (clean.outcome, clean.ok, clean.exit_code, clean.faults) == (COMPLETE, True, 0, [])


def test_without_the_sims_report_the_ticks_are_the_recorded_steps(tmp_path: Path) -> None:
    """A sim that ended on a reference timeout sends no final report: the summary counts the joint states
    the bag holds after the initial one, and the run (not at its end) keeps its outcome, exit 1."""
    require_built_workspace()
    summary = RunSummary("x", "uvms_sim/sim_node ended the run with exit code 3", False)
    summarise_bag(summary, _record(tmp_path / "bag", 137, sim_report=False))
    judge_run(summary, reached_end=False)
    assert (summary.ticks, summary.ticks_source) == (137, TICKS_FROM_BAG)
    assert summary.exit_code == EXIT_FAILED and summary.outcome.startswith("uvms_sim/sim_node ended")
    assert summary.faults  # listed even so
    reported = RunSummary("x", COMPLETE, True)
    summarise_bag(reported, _record(tmp_path / "reported", 137, sim_report=True))
    assert reported.ticks_source == TICKS_FROM_SIM


def test_a_summary_that_cannot_be_written_goes_to_stderr(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """summary.json on a device without space (a symbolic link to /dev/full): one line naming the file and
    the reason, the JSON on stderr; summary.txt is still written."""
    (tmp_path / "summary.json").symlink_to("/dev/full")
    summary = RunSummary("x", COMPLETE, True, ticks=7)
    assert not write_summary(tmp_path, summary)
    err = capsys.readouterr().err
    assert f"run_suite: cannot write {tmp_path / 'summary.json'}: No space left on device" in err
    assert json.loads(err[err.index("{"):])["ticks"] == 7
    assert "ticks: 7" in (tmp_path / "summary.txt").read_text()
    assert "Traceback" not in err
