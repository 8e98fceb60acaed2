"""The realtime nodes of a vehicle in one process: mission, guidance and bridge on one executor.

``ros2 run uvms_bringup realtime_container --node mission --ros-args ... --node guidance --ros-args ...
--node bridge --ros-args ...`` builds each named node with the ROS arguments that follow it, exactly
the arguments it takes as a process of its own (parameter files, ``-p`` overrides, ``-r`` remaps), as
a ROS 2 component container loads components with their own arguments. The nodes still talk over
DDS, so the controllers, a recorder or ``ros2 topic echo`` in other processes see every topic as
before; between the hosted nodes Fast DDS hands each message over in the publishing thread
(intra-process delivery) instead of waking another process. In a realtime tick the bridge's
``q_a(t_k)`` goes to the mission, the mission's answer back to the bridge and the sequenced ``q_a``
to guidance: three hops in series, here within the process, while the three nodes' work shares one
thread. On a 2-core machine the two layouts differ by less than the spread between runs
(``scripts/bench_realtime.py --layouts separate composed``, docs/benchmarks.md).

The hardware side (the controllers, or ``uvms_bridge fake_controller``) stays a process of its own.
The process ends on a signal or when a node ends its run; its exit code is the first non-zero one of
the nodes, in the order given (:func:`uvms_ros.node_support.run_nodes`).
"""

from __future__ import annotations

import sys
from typing import Callable, Sequence

from rclpy.node import Node

from uvms_bridge.bridge_node import BridgeNode
from uvms_bridge.config import BridgeConfigError
from uvms_core.lockstep import LockstepError
from uvms_core.scenario import ScenarioError
from uvms_guidance.guidance_node import GuidanceNode
from uvms_mission.mission_node import MissionNode
from uvms_ros.node_support import run_nodes
from uvms_ros.parameters import NodeConfigurationError

NODE_CLASSES: dict[str, Callable[[list[str]], Node]] = {
    "mission": lambda cli_args: MissionNode(cli_args=cli_args),
    "guidance": lambda cli_args: GuidanceNode(cli_args=cli_args),
    "bridge": lambda cli_args: BridgeNode(cli_args, cli_args=cli_args),
}
"""The nodes this container hosts, by the name ``--node`` takes: a constructor of the node's ROS arguments."""


def hosted_nodes(argv: Sequence[str]) -> list[tuple[str, list[str]]]:
    """``(name, ROS arguments)`` of every ``--node NAME [--ros-args ...]`` group of ``argv`` (without the
    program name), in order; :class:`NodeConfigurationError` for anything else."""
    groups: list[tuple[str, list[str]]] = []
    tokens = list(argv)
    if tokens and tokens[0] != "--node":
        raise NodeConfigurationError(f"realtime_container: expected --node NAME first, got {tokens[0]!r}")
    for token in tokens:
        if groups and groups[-1][0] == "":
            if token not in NODE_CLASSES:
                raise NodeConfigurationError(f"realtime_container: --node {token!r} is not one of "
                                             f"{sorted(NODE_CLASSES)}")
            groups[-1] = (token, [])
        elif token == "--node":
            groups.append(("", []))
        else:
            groups[-1][1].append(token)
    if not groups or groups[-1][0] == "":
        raise NodeConfigurationError("realtime_container: --node needs a node name "
                                     f"({', '.join(sorted(NODE_CLASSES))})")
    names = [name for name, _ in groups]
    if len(set(names)) != len(names):
        raise NodeConfigurationError(f"realtime_container: a node is named twice in {names}")
    return groups


def main(args: Sequence[str] | None = None) -> None:
    """Entry point of ``ros2 run uvms_bringup realtime_container``."""
    argv = list(sys.argv if args is None else args)
    try:
        groups = hosted_nodes(argv[1:])
    except NodeConfigurationError as error:
        print(error, file=sys.stderr)
        raise SystemExit(2) from None

    def maker(name: str, cli_args: list[str]) -> Callable[[], Node]:
        return lambda: NODE_CLASSES[name](cli_args)

    run_nodes([maker(name, cli_args) for name, cli_args in groups], "uvms_realtime_container",
              (BridgeConfigError, ScenarioError, LockstepError, NodeConfigurationError), argv[:1])
