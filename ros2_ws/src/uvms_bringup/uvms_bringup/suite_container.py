"""The lockstep nodes of a run in one process: mission, guidance and sim on one executor.

``ros2 run uvms_bringup suite_container [--scenario FILE] [--executor E] [--switching S] [--plant P]``
builds the same three nodes, with the same parameter files and overrides, as
the main job starts in three processes (:func:`uvms_bringup.suite.suite_nodes`;
each node gets its own arguments, as in a ROS 2 component container). They
still talk over DDS, so a recorder, ``ros2 topic echo`` or a bridge in another
process sees every topic as before. What changes is the hop between them:
a message from one node to another in the process is handed over by Fast DDS
in the publishing thread (intra-process delivery), not woken up in another
process through shared memory. In lockstep a tick crosses sim → mission →
guidance → sim, three such hops in series, and on a 2-core machine the
wake-ups of the three-process ring cost more than the planning itself
(``scripts/bench_dds_ring.py``, ``scripts/bench_suite.py --compose``).

The sim is the clock of the process: mission and guidance, on sim time as
in separate processes, follow it directly (:meth:`SimNode.follow_clock`)
instead of each taking every ``/clock`` message through a subscription.

The recorder stays a process of its own, so a crash here does not take the
record down with it. The process ends with the sim: exit 0 after the last
step, the sim's exit code on a timeout; a mission or guidance that stops
with an error leaves the sim to time out, as in separate processes. Further
ROS arguments (``--ros-args -r ...``) apply to every node.
"""

from __future__ import annotations

import argparse
import sys
from functools import partial
from typing import Callable, Sequence

from rclpy.node import Node
from rclpy.time_source import CLOCK_TOPIC
from rclpy.utilities import remove_ros_args

from uvms_bringup.suite import OBSERVERS, node_arguments, suite_nodes
from uvms_core.lockstep import LockstepError
from uvms_core.scenario import DEFAULT_SCENARIO, ScenarioError
from uvms_guidance.guidance_node import GuidanceNode
from uvms_mission.mission_node import MissionNode
from uvms_ros.node_support import run_nodes
from uvms_ros.parameters import NodeConfigurationError
from uvms_sim.kinematic_plant import PlantInputError
from uvms_sim.sim_node import SimNode

NODE_CLASSES: dict[str, Callable[..., Node]] = {
    "uvms_mission/mission_node": MissionNode,
    "uvms_guidance/guidance_node": GuidanceNode,
    "uvms_sim/sim_node": SimNode,
}


def node_makers(scenario: str, executor: str | None = None, switching: str | None = None,
                plant: str | None = None, view: bool = True) -> list[Callable[[], Node]]:
    """One constructor per lockstep node of the suite table, each with its own ROS arguments (the sim's
    subscriber count with the scene view's process or, without ``view``, without it)."""
    nodes = [node for node in suite_nodes(scenario, "", executor, switching, plant, view=view)
             if node.name not in OBSERVERS]
    missing = [node.name for node in nodes if node.name not in NODE_CLASSES]
    if missing:
        raise NodeConfigurationError(f"the suite table names nodes this container cannot host: {missing}")
    return [partial(NODE_CLASSES[node.name], cli_args=node_arguments(node)) for node in nodes]


def share_sim_clock(nodes: Sequence[Node]) -> None:
    """Let the sim among ``nodes`` drive the clocks of the others on sim time (``use_sim_time``):
    their own ``/clock`` subscriptions are destroyed and their clocks follow the sim's ticks."""
    sims = [node for node in nodes if isinstance(node, SimNode)]
    if len(sims) != 1:
        raise NodeConfigurationError(f"a process shares one sim's clock, found {len(sims)} sims")
    for node in nodes:
        if node is sims[0] or not node.get_parameter("use_sim_time").value:
            continue
        clock_topic = node.resolve_topic_name(CLOCK_TOPIC)  # remapped in a namespaced suite
        for subscription in [s for s in node.subscriptions if s.topic_name == clock_topic]:
            node.destroy_subscription(subscription)
        sims[0].follow_clock(node.get_clock())


def main(args: Sequence[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_bringup suite_container``."""
    argv = list(sys.argv if args is None else args)
    parser = argparse.ArgumentParser(prog="suite_container", description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO, help="scenario file (path or package://...)")
    parser.add_argument("--executor", choices=("events", "single_threaded"), default=None,
                        help="executor of the process (default: the nodes' parameter files)")
    parser.add_argument("--switching", choices=("smooth", "abrupt"), default=None)
    parser.add_argument("--plant", choices=("kinematic", "dynamic"), default=None)
    parser.add_argument("--no-view", action="store_true", help="the run has no scene view: the sim waits for "
                        "one subscriber less")
    options = parser.parse_args(remove_ros_args(argv)[1:])
    makers = node_makers(options.scenario, options.executor, options.switching, options.plant, not options.no_view)
    run_nodes(makers, "uvms_suite_container",
              (PlantInputError, ScenarioError, LockstepError, NodeConfigurationError), argv, connect=share_sim_clock)
