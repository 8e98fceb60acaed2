"""Fault injection in real time: bad measurements into guidance, and bad arm feedback into the bridge.

The realtime chain of ``tests/bridge`` (mission, guidance at 200 Hz on a
timer, bridge, fake controller with lag, delay and noise, on the BlueROV2 +
5-function-arm scenario) runs with one input read through
``tests/support/fault_injector.py``, which corrupts one message about a
second into the run:

- guidance's q_a: guidance must never plan from it: it holds that tick (the
  last safe reference, zero velocity) with the reason, unless the next q_a
  replaced it before guidance's timer ticked; then it goes on tracking;
- the arm's ``/joint_states`` feedback into the bridge: the bridge refuses
  the message with a WARN and keeps the last good feedback, so no bad value
  reaches q_a.

In every case no process crashes, no reference is non-finite and no
reference jumps faster than guidance's ``max_joint_rate``.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from support.ros_env import REPO, require_built_workspace
from uvms_bridge.realtime_run import FLAG_HOLD, Relay, RunRecord, guidance_input_topic, run_realtime, share
from uvms_guidance.guidance_core import DEFAULT_MAX_RATE, FLAG_INVALID_INPUT, FLAG_NONFINITE_INPUT

pytestmark = pytest.mark.dds

INJECTOR = REPO / "tests" / "support" / "fault_injector.py"
RATE = 200.0
STALE_TIMEOUT = 1.5 / RATE
DURATION = 3.0   # s after the first tick
FAULT_AT = 200   # the message of guidance's input that is corrupted (one second in at 200 Hz)
FAULTY = "/uvms/faulty_input"
ARM_FEEDBACK = "/joint_states"  # the fake controller's arm joint states, which the bridge reads


def _run(folder: Path, reader: str, topic: str, fault: str, *options: str) -> tuple[RunRecord, dict]:
    require_built_workspace()
    report = folder / "injector.json"
    command = [sys.executable, str(INJECTOR), "--type", "sensor_msgs/msg/JointState", "--input", topic,
               "--output", FAULTY, "--fault", fault, "--at", str(FAULT_AT), "--wait-subscribers", "1",
               "--report", str(report), *options]
    record = run_realtime("package://uvms_bridge/scenarios/bluerov2_5fn_arm.yaml",
                          share("uvms_bridge", "config/bluerov2_5fn_arm.yaml"), RATE, STALE_TIMEOUT, DURATION,
                          relay=Relay(reader, topic, FAULTY, command))
    return record, json.loads(report.read_text()) if report.is_file() else {}


def _common_checks(record: RunRecord, report: dict, fault: str) -> None:
    assert report.get("injected", {}).get(fault) == 1, (report, record.outputs.get("relay", "")[-2000:])
    for name, output in record.outputs.items():
        assert "Traceback" not in output, f"{name}:\n{output[-3000:]}"
    # Never a non-finite value, never a jump: consecutive references move at most max_rate per second.
    assert all(math.isfinite(v) for r in record.references + record.actual for v in r.positions + r.velocities)
    for before, after in zip(record.references, record.references[1:]):
        elapsed = max(after.stamp_ns - before.stamp_ns, 5_000_000) / 1e9
        jump = float(np.max(np.abs(np.subtract(after.positions, before.positions))))
        assert jump <= DEFAULT_MAX_RATE * elapsed, (jump, elapsed, after.stamp_ns)


@pytest.mark.parametrize(("fault", "options", "flag", "reason"), [
    ("nan", ("--index", "7"), FLAG_NONFINITE_INPUT, "actual joint positions are not finite"),
    ("out_of_range", ("--index", "7", "--value", "1e6"), FLAG_INVALID_INPUT, "refused as a measurement fault"),
], ids=["nan", "wild value"])
def test_a_bad_measurement_in_real_time_is_never_planned_from_and_tracking_goes_on(
        tmp_path: Path, fault: str, options: tuple[str, ...], flag: int, reason: str) -> None:
    record, report = _run(tmp_path, "guidance", guidance_input_topic(True), fault, *options)
    _common_checks(record, report, fault)
    # Guidance solves on its timer from the newest q_a: the bad one is held on with the reason, or the next
    # q_a replaced it before a timer tick. Either way no reference is planned from it.
    stamp = report["faulted"][0]["stamp_ns"]
    at_fault = [s for s in record.statuses if s.stamp_ns == stamp]
    assert all(s.flags & FLAG_HOLD and s.flags & flag and reason in s.message for s in at_fault), \
        [(s.flags, s.message) for s in at_fault]
    # Tracking goes on: most of the ticks after the fault are solved.
    after_fault = [s for s in record.statuses if s.stamp_ns > stamp]
    solved = [s for s in after_fault if not s.flags & FLAG_HOLD]
    assert len(solved) >= 0.5 * len(after_fault) > 0, sorted({s.message for s in after_fault})[:5]
    print(f"\n{fault} at t = {stamp / 1e9:g} s: " + (f"held with {at_fault[0].message!r}" if at_fault else
          "replaced by the next q_a before guidance's timer ticked") +
          f"; then {len(solved)} of {len(after_fault)} ticks solved")


def test_non_finite_arm_feedback_is_refused_by_the_bridge_and_never_reaches_guidance(tmp_path: Path) -> None:
    record, report = _run(tmp_path, "bridge", ARM_FEEDBACK, "nan", "--index", "1")
    _common_checks(record, report, "nan")
    assert "feedback refused: joint states on /joint_states have non-finite values" in record.outputs["bridge"]
    held = [s for s in record.statuses if s.flags & (FLAG_NONFINITE_INPUT | FLAG_INVALID_INPUT)]
    assert not held, [s.message for s in held]  # guidance never saw the bad value
