"""The mission's answer to joint states older than its tick: ignored, with one WARN per episode."""

from __future__ import annotations

from sensor_msgs.msg import JointState

from support.suite_runs import JOINTS, SCENARIO, STEP_NS
from uvms_bringup.suite import SuiteNode, node_arguments
from uvms_core.scene_builder import load_and_build
from uvms_mission.mission_node import MissionNode


def test_joint_states_older_than_the_mission_s_tick_are_ignored_with_one_warning(ros) -> None:
    """A clock source that restarted at t = 0 (not resuming task time) gets one WARN, not one per tick
    and not silence; a newer tick ends the episode."""
    node = MissionNode(cli_args=node_arguments(SuiteNode("uvms_mission", "mission_node", "mission.yaml",
                                                         {"scenario": str(SCENARIO)})))
    initial = load_and_build(str(SCENARIO)).positions()
    warnings: list[str] = []
    node.diagnostics.report = lambda level, message, values=None: warnings.append(message)

    def tick(k: int) -> None:
        msg = JointState(name=JOINTS, position=[initial[n] for n in JOINTS], velocity=[0.0] * len(JOINTS))
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * STEP_NS, 10**9)
        node._on_joint_states(msg)

    try:
        for k in range(3):
            tick(k)
        assert warnings == []
        tick(0)
        tick(1)
        older = [m for m in warnings if "older than the tick the mission is on" in m]
        assert older == ["joint states of t = 0 s are older than the tick the mission is on (t = 0.02 s): ignored "
                         "(did their source restart without resuming task time?)"], warnings
        tick(3)  # the source caught up: the next regression is reported again
        tick(2)
        assert len([m for m in warnings if "older than the tick" in m]) == 2, warnings
    finally:
        node.destroy_node()
