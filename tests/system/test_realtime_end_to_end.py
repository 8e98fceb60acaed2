"""Realtime end to end: mission + guidance (realtime, 200 Hz) + bridge + fake controller on a spatial scenario,
with mission, guidance and bridge as three processes and in one (``uvms_bringup realtime_container``).

The fake controller speaks the BlueROV2 example's topics (MAVROS setpoints and odometry at 50 Hz with 20 ms
delay, ros2_control trajectory/forward commands and joint states at 100 Hz with 5 ms delay, Gaussian noise).
The task is tracked; when the feedback stops, the bridge pauses /uvms/joint_states and guidance holds
(FLAG_HOLD | FLAG_STALE_INPUT) after its stale_timeout. No timing assertions: the hold latency is printed.
"""

from __future__ import annotations

import pytest

from support.ros_env import require_built_workspace
from uvms_bridge.realtime_run import FLAG_HOLD, FLAG_STALE_INPUT, RunRecord, run_realtime, share
from uvms_core.outcome import COMPLETED_WITH_FAULTS, EXIT_COMPLETED_WITH_FAULTS
from uvms_core.scenario import load_scenario, resolve_scenario_file

pytestmark = pytest.mark.dds

RATE = 200.0                # Hz, the scenario's step is 5 ms
STALE_TIMEOUT = 1.5 / RATE  # s: guidance holds at most stale_timeout + one timer period after the last q_a
STOP_AFTER = 3.5            # s after the first tick
DURATION = 4.5              # s after the first tick
SCENARIO = "package://uvms_bridge/scenarios/bluerov2_5fn_arm.yaml"


@pytest.fixture(scope="module", params=["separate", "composed"])
def run(request: pytest.FixtureRequest) -> RunRecord:
    """The run with mission, guidance and bridge as three processes, or in one (``realtime_container``)."""
    require_built_workspace()
    return run_realtime(SCENARIO,
                        share("uvms_bridge", "config/bluerov2_5fn_arm.yaml"), RATE, STALE_TIMEOUT, DURATION,
                        stop_feedback_after=STOP_AFTER, composed=request.param == "composed")


def test_every_process_ran_and_the_bridge_processes_stopped_cleanly(run: RunRecord) -> None:
    assert run.actual, "the bridge never published /uvms/joint_states"
    assert run.statuses and run.references, "guidance never answered"
    hardware_side = ["fake_controller"] if "container" in run.return_codes else ["bridge", "fake_controller"]
    for name in hardware_side:
        assert run.return_codes[name] == 0, f"{name} exited with {run.return_codes[name]}:\n{run.outputs[name][-3000:]}"
    for name, output in run.outputs.items():
        assert "Traceback" not in output, f"{name}: {output[-3000:]}"
    # mission and guidance are the suite's own nodes: a failure to stop is reported, not this package's to test.
    for name in ("mission", "guidance", "container"):
        if run.return_codes.get(name, 0) != 0:
            print(f"\nnote: {name} exited with {run.return_codes[name]} on SIGINT: {run.outputs[name][-300:]}")


def test_the_task_is_tracked_in_real_time(run: RunRecord) -> None:
    start = run.actual[0].arrival + 0.5     # after the start transient
    tracking = [s for s in run.statuses if start <= s.arrival < run.stop_time]
    solved = [s for s in tracking if not s.flags & FLAG_HOLD]
    before_stop = [a for a in run.actual if a.arrival < run.stop_time]
    task_time = before_stop[-1].stamp_ns / 1e9
    # Under load (2 shared cores) the mission may lag: task time then runs slower and guidance holds more.
    print(f"\n{len(solved)} of {len(tracking)} guidance ticks solved; task time {task_time:.2f} s in "
          f"{before_stop[-1].arrival - run.actual[0].arrival:.2f} s of wall time")
    assert len(solved) >= 50, f"only {len(solved)} solved guidance ticks in {run.stop_time - start:.1f} s: " \
        f"{sorted({s.message for s in tracking if s.flags & FLAG_HOLD})[:5]}"
    worst = max(s.task_error for s in solved)
    achieved = len(tracking) / (run.stop_time - start)
    # With guidance near its rate the end-effector error stays at the millimetre level despite the fake
    # controller's lag, delay and noise; a machine too loaded for that still must not let it diverge.
    bound = 0.01 if achieved >= 0.5 * RATE else 0.1
    print(f"guidance achieved {achieved:.0f} Hz; task error up to {worst * 1e3:.2f} mm (bound {bound * 1e3:g} mm)")
    assert worst < bound, f"task error up to {worst:.4f} m at {achieved:.0f} Hz"
    # q_a ticks are consecutive multiples of Δt (the mission gets every tick; a tick it has not answered
    # within MISSION_SILENCE is sent again, same stamp, so repeats in a row count once) ...
    stamps = [a.stamp_ns for k, a in enumerate(run.actual) if k == 0 or a.stamp_ns != run.actual[k - 1].stamp_ns]
    assert stamps == [k * 5_000_000 for k in range(len(stamps))], "q_a ticks are not consecutive multiples of Δt"
    # ... and the feedback shows the vehicle following q_v1 (0 -> 0.2 m over t = 1..6 s, quintic rest to rest).
    progress = min(max((task_time - 1.0) / 5.0, 0.0), 1.0)
    planned = 0.2 * (10 * progress**3 - 15 * progress**4 + 6 * progress**5)
    measured = before_stop[-1].positions[0]
    assert abs(measured - planned) < 0.02 + 0.2 * planned, (
        f"vehicle x fed back {measured:.3f} m, planned {planned:.3f} m")


def test_stopped_feedback_makes_guidance_hold(run: RunRecord) -> None:
    assert run.stop_time is not None
    last_actual = max(a.arrival for a in run.actual)
    assert last_actual < run.stop_time + 0.2, "the bridge kept publishing q_a after the feedback stopped"
    last_input = max(a.arrival for a in run.guidance_input)     # guidance reads the sequenced copy
    last_stamp = max(a.stamp_ns for a in run.guidance_input)
    assert all(s.stamp_ns <= last_stamp for s in run.statuses), "guidance answered a tick it never received"
    # Statuses and references come in pairs, in publication order: the final streak of holds follows the last solve.
    pairs = list(zip(run.statuses, run.references))
    last_solved = max(i for i, (status, _) in enumerate(pairs) if not status.flags & FLAG_HOLD)
    final = pairs[last_solved + 1:]
    assert final, "guidance never held"
    for status, _ in final:
        assert status.flags & (FLAG_HOLD | FLAG_STALE_INPUT) == FLAG_HOLD | FLAG_STALE_INPUT
        assert status.message.startswith("joint states are") and status.message.endswith(f"(> {STALE_TIMEOUT} s)")
    last_safe = pairs[last_solved][1].positions
    assert all(reference.positions == last_safe for _, reference in final), "the hold is not the last safe reference"
    assert all(v == 0.0 for _, reference in final for v in reference.velocities)
    latency = final[0][0].arrival - last_input
    print(f"\nhold reported {latency * 1e3:.1f} ms = {latency * RATE:.2f} ticks after guidance's last q_a "
          f"(stale_timeout {STALE_TIMEOUT * 1e3:.1f} ms = {STALE_TIMEOUT * RATE:.1f} ticks)")


def test_a_run_whose_feedback_was_cut_completed_with_faults(run: RunRecord) -> None:
    """The main job's rule on the realtime run: guidance held once the feedback stopped, so the run is not
    'run complete' (exit 5, the held ticks named)."""
    bounds = load_scenario(resolve_scenario_file(SCENARIO)).spec.bounds
    outcome, code, faults = run.judge(bounds.task, bounds.closure)
    assert (outcome, code) == (COMPLETED_WITH_FAULTS, EXIT_COMPLETED_WITH_FAULTS), faults
    final_holds = len(run.statuses) - 1 - max(i for i, s in enumerate(run.statuses) if not s.flags & FLAG_HOLD)
    held = int(next(f for f in faults if f.endswith("ticks held (FLAG_HOLD)")).split()[0])
    assert held >= final_holds > 0, (held, final_holds)
