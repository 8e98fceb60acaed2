"""Launch a lockstep run of the suite: recorder, mission, guidance and sim (where the ROS 2 CLI is installed).

    ros2 launch uvms_mission suite.launch.py scenario:=/path/to/scenario.yaml bag:=runs/mybag

The nodes and their parameters are those of the main job (``run_suite``), from
one table, :func:`uvms_bringup.suite.suite_nodes`. The sim's exit (after the
scenario's last step, or on a reference timeout) shuts the launch down; review
the bag with ``ros2 run uvms_mission review <bag>``.
"""

from launch.actions import DeclareLaunchArgument, Shutdown
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from launch import LaunchDescription
from uvms_bringup.suite import SIM, suite_nodes
from uvms_core.scenario import DEFAULT_SCENARIO

ARGUMENTS = {
    "scenario": (DEFAULT_SCENARIO, "scenario file: a path, or package://<package>/<path>"),
    "bag": ("runs/launched", "bag folder the recorder writes (must not hold a bag yet)"),
    "executor": ("events", "executor of every node: events or single_threaded"),
    "switching": ("smooth", "the mission's switching at state changes: smooth or abrupt"),
    "plant": ("", "the sim's plant: kinematic or dynamic (empty: the scenario's plant.model)"),
}


def generate_launch_description() -> LaunchDescription:
    """The nodes of :func:`suite_nodes`, their arguments substituted at launch time."""
    arguments = {name: LaunchConfiguration(name) for name in ARGUMENTS}
    actions = [DeclareLaunchArgument(name, default_value=default, description=text)
               for name, (default, text) in ARGUMENTS.items()]
    for node in suite_nodes(arguments["scenario"], arguments["bag"], arguments["executor"], arguments["switching"],
                            arguments["plant"]):
        actions.append(Node(
            package=node.package, executable=node.executable, output="screen",
            parameters=[PathJoinSubstitution([FindPackageShare(node.package), "config", node.params_file]),
                        node.overrides],
            on_exit=Shutdown(reason="the sim ended the run") if node.name == SIM else None,
        ))
    return LaunchDescription(actions)
