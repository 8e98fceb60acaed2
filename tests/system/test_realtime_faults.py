"""Fault injection in real time: bad measurements into guidance, and bad arm feedback into the bridge.

The realtime chain of ``tests/bridge`` (mission, guidance at 200 Hz on a
timer, bridge, fake controller with lag, delay and noise, on the BlueROV2 +
5-function-arm scenario) runs with one input read through
``tests/support/fault_injector.py``, which corrupts one message early in
the run:

- guidance's q_a: guidance must never plan from it: it holds that tick (the
  last safe reference, zero velocity) with the reason, unless the next q_a
  replaced it before guidance's timer ticked; then it goes on tracking;
- the arm's ``/joint_states`` feedback into the bridge: the bridge refuses
  the message with a WARN and keeps the last good feedback, so no bad value
  reaches q_a.

In every case no process crashes, no reference is non-finite, and no
reference strays from the measurement of its tick by more than the
tracking error could explain (nothing is planned from the bad value).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

from support.ros_env import REPO, require_built_workspace
from uvms_bridge.realtime_run import FLAG_HOLD, Relay, RunRecord, guidance_input_topic, run_realtime, share
from uvms_core.guidance_core import FLAG_INVALID_INPUT, FLAG_NONFINITE_INPUT

pytestmark = pytest.mark.dds

INJECTOR = REPO / "tests" / "support" / "fault_injector.py"
RATE = 200.0
# s: guidance's stale_timeout. Four timer periods, not the 1.5 of tests/bridge: the injector is one more
# process on the q_a path, and with one core busy elsewhere it delivered q_a 8-12 ms late, so a 7.5-ms
# timeout turned most ticks after the fault into staleness holds. Staleness is tested in tests/bridge.
STALE_TIMEOUT = 4.0 / RATE
DURATION = 3.0   # s after the first tick
# The message of guidance's input that is corrupted: early, since on a loaded machine the mission may
# release only about 90 ticks in the run's 3 s (it released 490 on a quiet one).
FAULT_AT = 40
# The arm feedback's messages that are corrupted, counted from the bridge's match (the bridge reads feedback
# best effort with a short queue, as MAVROS and ros2_control publish it: the burst the injector releases at
# the match may not be kept whole): half a second later at 100 Hz, well before the run ends (which stops
# the bridge before the injector). Five in a row, as best effort may lose one.
ARM_FAULTS = "50,51,52,53,54"
PLAUSIBLE = 10.0  # m or rad: a reference farther than that from the measurement of its tick was planned from
                  # a wild value (tracking error under load reaches decimetres here; the spike is 1e6)
FAULTY = "/uvms/faulty_input"
ARM_FEEDBACK = "/joint_states"  # the fake controller's arm joint states, which the bridge reads


def _run(folder: Path, reader: str, topic: str, fault: str, *options: str, at: str = str(FAULT_AT)
         ) -> tuple[RunRecord, dict]:
    require_built_workspace()
    report = folder / "injector.json"
    command = [sys.executable, str(INJECTOR), "--type", "sensor_msgs/msg/JointState", "--input", topic,
               "--output", FAULTY, "--fault", fault, "--at", at, "--wait-subscribers", "1",
               "--report", str(report), "--count-after-match", *options]
    record = run_realtime("package://uvms_bridge/scenarios/bluerov2_5fn_arm.yaml",
                          share("uvms_bridge", "config/bluerov2_5fn_arm.yaml"), RATE, STALE_TIMEOUT, DURATION,
                          relay=Relay(reader, topic, FAULTY, command))
    return record, json.loads(report.read_text()) if report.is_file() else {}


def _common_checks(record: RunRecord, report: dict, fault: str, count: int = 1) -> None:
    assert report.get("injected", {}).get(fault) == count, (report, record.outputs.get("relay", "")[-2000:])
    for name, output in record.outputs.items():
        assert "Traceback" not in output, f"{name}:\n{output[-3000:]}"
    # Never a non-finite value, and no reference planned from the bad one: every reference q_r(t_k+1) stays
    # within PLAUSIBLE of the (unfaulted) measurement q_a(t_k) of its tick: they differ by the tracking error
    # and one step of motion; one planned from the 1e6 spike would be 1e6 off.
    assert all(math.isfinite(v) for r in record.references + record.actual for v in r.positions + r.velocities)
    measured = {a.stamp_ns: dict(zip(a.names, a.positions)) for a in record.guidance_input}
    checked = [reference for reference in record.references if reference.stamp_ns in measured]
    assert checked
    for reference in checked:
        q_a, q_r = measured[reference.stamp_ns], dict(zip(reference.names, reference.positions))
        gap = max(abs(q_r[name] - value) for name, value in q_a.items())
        assert gap <= PLAUSIBLE, (gap, reference.stamp_ns)


@pytest.mark.parametrize(("fault", "options", "flag", "reason"), [
    ("nan", ("--index", "7"), FLAG_NONFINITE_INPUT, "actual joint positions are not finite"),
    ("out_of_range", ("--index", "7", "--value", "1e6"), FLAG_INVALID_INPUT, "refused as a measurement fault"),
], ids=["nan", "wild value"])
def test_a_bad_measurement_in_real_time_is_never_planned_from_and_tracking_goes_on(
        tmp_path: Path, fault: str, options: tuple[str, ...], flag: int, reason: str) -> None:
    record, report = _run(tmp_path, "guidance", guidance_input_topic(True), fault, *options)
    _common_checks(record, report, fault)
    # Guidance solves on its timer from the newest q_a: the bad one is held on with the reason, or the next
    # q_a replaced it before a timer tick. Either way no reference is planned from it: every status of its
    # tick is a hold (the staleness watchdog may add one of its own while the tick waits).
    stamp = report["faulted"][0]["stamp_ns"]
    at_fault = [s for s in record.statuses if s.stamp_ns == stamp]
    assert all(s.flags & FLAG_HOLD for s in at_fault), [(s.flags, s.message) for s in at_fault]
    assert all(reason in s.message for s in at_fault if s.flags & flag), [(s.flags, s.message) for s in at_fault]
    faulted = [s for s in at_fault if s.flags & flag]
    # Tracking goes on: most of the ticks after the fault are solved.
    after_fault = [s for s in record.statuses if s.stamp_ns > stamp]
    solved = [s for s in after_fault if not s.flags & FLAG_HOLD]
    assert len(solved) >= 0.5 * len(after_fault) > 0, sorted({s.message for s in after_fault})[:5]
    print(f"\n{fault} at t = {stamp / 1e9:g} s: " + (f"held with {faulted[0].message!r}" if faulted else
          "replaced by the next q_a before guidance's timer ticked") +
          f"; then {len(solved)} of {len(after_fault)} ticks solved")


def test_non_finite_arm_feedback_is_refused_by_the_bridge_and_never_reaches_guidance(tmp_path: Path) -> None:
    record, report = _run(tmp_path, "bridge", ARM_FEEDBACK, "nan", "--index", "1", at=ARM_FAULTS)
    _common_checks(record, report, "nan", count=len(ARM_FAULTS.split(",")))
    # The WARN goes to the log and /diagnostics (where the probe may have matched the bridge too late).
    assert "feedback refused: joint states on /joint_states have non-finite values" in record.outputs["bridge"], \
        record.outputs["bridge"][-2000:]
    held = [s for s in record.statuses if s.flags & (FLAG_NONFINITE_INPUT | FLAG_INVALID_INPUT)]
    assert not held, [s.message for s in held]  # guidance never saw the bad value
