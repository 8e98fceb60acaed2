"""A bridge restarted mid-run resumes task time where the mission is, instead of starting again at t = 0.

Mission + guidance (realtime, 200 Hz) + bridge + fake controller on the BlueROV2 example, as in
``test_realtime_end_to_end``; the bridge is killed with SIGKILL 1.5 s after the first tick and started
again at once. The live mission is past t = 0 and ignores older ticks: a bridge starting over would
leave guidance without task references for the rest of the run.
"""

from __future__ import annotations

import pytest

from support.ros_env import require_built_workspace
from uvms_bridge.realtime_run import FLAG_HOLD, RunRecord, run_realtime, share

pytestmark = pytest.mark.dds

RATE = 200.0        # Hz, the scenario's step is 5 ms
STEP_NS = 5_000_000
RESTART_AFTER = 1.5  # s after the first tick
# s of ticks in all: 1.5 before the restart, 6.5 from the new bridge's first. The killed bridge stays in the
# others' graph until its DDS lease ends: mission and guidance each take the new one as its successor 2 s
# after they first see it write alone (uvms_ros.authority), so the run resumes some 4 s after the restart.
DURATION = 8.0


@pytest.fixture(scope="module")
def run() -> RunRecord:
    require_built_workspace()
    return run_realtime("package://uvms_bridge/scenarios/bluerov2_5fn_arm.yaml",
                        share("uvms_bridge", "config/bluerov2_5fn_arm.yaml"), RATE, 1.5 / RATE, DURATION,
                        restart_bridge_after=RESTART_AFTER)


def test_the_restarted_bridge_goes_on_after_the_mission_s_last_answer(run: RunRecord) -> None:
    assert run.restart_time is not None and run.actual, run.outputs.get("bridge", "")[-2000:]
    before = [a.stamp_ns for a in run.actual if a.arrival < run.restart_time]
    after = [a.stamp_ns for a in run.actual if a.arrival > run.restart_time]
    assert before and after, (len(before), len(after), run.outputs["bridge"][-2000:])
    # Task time goes on, tick after tick (not from 0): from the tick after the mission's last answer, so the
    # killed bridge's last tick again if the mission had not answered it yet, or a gap of the outage at most.
    assert after[0] >= before[-1], (before[-1], after[:5])
    # (A q_a the mission has not answered is sent again, same stamp: the new bridge's first, while the mission
    # waits to take the restarted bridge as the successor of the killed one, still in its graph.)
    ticks = sorted(set(after))
    assert ticks == after[:1] + ticks[1:] and all(b - a == STEP_NS for a, b in zip(ticks, ticks[1:])), \
        "ticks after the restart are not consecutive"
    assert "task time resumes at tick" in run.outputs["bridge"], run.outputs["bridge"][-2000:]
    # The mission answers the resumed ticks, so guidance solves them (a restart at t = 0 left it holding).
    solved = [s for s in run.statuses if s.stamp_ns > before[-1] and not s.flags & FLAG_HOLD]
    assert len(solved) >= 50, f"{len(solved)} solved guidance ticks after the restart: " \
        f"{sorted({s.message for s in run.statuses if s.arrival > run.restart_time and s.flags & FLAG_HOLD})[:5]}"
    assert run.return_codes["bridge"] == 0, run.outputs["bridge"][-2000:]
