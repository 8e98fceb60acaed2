"""Real-time guidance's holds on stale input: every tick holds, the WARN goes out once per episode."""

from __future__ import annotations

import time

from support.suite_runs import JOINTS, SCENARIO
from uvms_bringup.suite import SuiteNode, node_arguments
from uvms_guidance.guidance_node import GuidanceNode


def test_stale_joint_states_hold_every_tick_with_one_warning_per_episode(ros) -> None:
    """The hold's message carries the age, which changes every tick; the WARN (log and /diagnostics) must
    not: it once flooded both, a WARN every tick."""
    node = GuidanceNode(cli_args=node_arguments(SuiteNode(
        "uvms_guidance", "guidance_node", "guidance.yaml",
        {"scenario": str(SCENARIO), "mode": "realtime", "use_sim_time": False, "stale_timeout": 0.01})))
    warnings: list[str] = []
    holds: list[str] = []
    node.diagnostics.report = lambda level, message, values=None: warnings.append(message)
    publish = node._status_pub.publish
    node._status_pub.publish = lambda status: (holds.append(status.message), publish(status))

    def joint_states(arrived: float) -> None:
        """Joint states of tick 0 as if they had arrived at wall time ``arrived`` (s, monotonic)."""
        node._schedule.offer_joint_states(0, JOINTS, [0.0] * len(JOINTS), now=arrived)

    try:
        joint_states(time.monotonic() - 1.0)  # a second old: stale
        for _ in range(10):
            node._realtime_tick()
            time.sleep(0.002)
        assert len(holds) == 10 and all(h.startswith("joint states are ") and " s old (> 0.01 s)" in h for h in holds)
        assert len(set(holds)) > 2  # the ages differ tick by tick
        assert [w for w in warnings if "stale" in w or " old " in w] == [
            "joint states older than stale_timeout (0.01 s): holding"], warnings
    finally:
        node.destroy_node()
