"""The suite's nodes for one lockstep run: which executables, with which parameters.

One table for both ways of starting a run: the main job
(:mod:`uvms_bringup.run_suite`, one process per node) and the launch file
``share/uvms_bringup/launch/suite.launch.py`` (``ros2 launch`` where the ROS 2
CLI is installed). Each node gets the parameter file its package installs,
then the overrides of the run:

- the recorder starts first, records into ``<run>/bag`` and stamps with
  simulated time;
- mission, guidance and the scene view hold their first stream messages until
  one recorder is matched (``recorders: 1``), so the bag holds every tick;
- the sim starts the lockstep once its four subscribers (mission, guidance,
  scene view, recorder) are matched, and its exit ends the run.

The recorder and the scene view are observers (:data:`OBSERVERS`): nothing
of the tick waits for them, and they run in processes of their own in every
layout (``--compose`` hosts the others).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ament_index_python.packages import get_package_share_directory

from uvms_mission.recorder_node import SUITE_TOPICS as RECORDED_TOPICS
from uvms_ros import topics

ParameterValue = bool | int | float | str


@dataclass(frozen=True)
class SuiteNode:
    """One node of a run: ``ros2 run <package> <executable> --ros-args --params-file <params_file>``
    with ``overrides`` (parameter name → value) after the file."""

    package: str
    executable: str
    params_file: str
    overrides: dict[str, Any]  # ParameterValue, or a launch substitution in the launch file

    @property
    def name(self) -> str:
        """``<package>/<executable>``, how the run names the node in its messages."""
        return f"{self.package}/{self.executable}"


RECORDER = "uvms_mission/recorder_node"
SIM = "uvms_sim/sim_node"
SCENE_VIEW = "uvms_mission/scene_view_node"
OBSERVERS = (RECORDER, SCENE_VIEW)  # they read the run; no node of the tick waits for them
CONTAINER = "uvms_bringup/suite_container"  # mission, guidance and sim in one process
# Nodes a run may restart when they die mid-run: they resume from the latched active chain and the
# ticks the sim sends again. The sim's plant state (and the recorder's open file) die with them.
RESTARTABLE = ("uvms_mission/mission_node", "uvms_guidance/guidance_node")
RESTART_REFERENCE_TIMEOUT = 30.0  # s a tick may wait for its reference while a restarted node starts


@dataclass(frozen=True)
class NodeTopics:
    """The ROS node ``node`` (its name in the graph) and the suite topics (as in :mod:`uvms_ros.topics`,
    resolved in the run's namespace) it publishes and subscribes."""

    node: str
    publishes: tuple[str, ...]
    subscribes: tuple[str, ...]


# Mission and guidance run on sim time (their parameter files' use_sim_time), so they read /clock; the sim
# owns /clock and reads none. Every node reports on /diagnostics.
NODE_TOPICS: dict[str, NodeTopics] = {
    RECORDER: NodeTopics("uvms_recorder", (), tuple(RECORDED_TOPICS)),
    "uvms_mission/mission_node": NodeTopics(
        "uvms_mission", (topics.ACTIVE_CHAIN, topics.OPERATING_STATE, topics.TASK_REFERENCE, topics.DIAGNOSTICS),
        (topics.JOINT_STATES, topics.ENVIRONMENT, topics.SERVO_TWIST, topics.CLOCK)),
    "uvms_guidance/guidance_node": NodeTopics(
        "uvms_guidance", (topics.REFERENCE_JOINT_STATES, topics.GUIDANCE_STATUS, topics.DIAGNOSTICS),
        (topics.ACTIVE_CHAIN, topics.TASK_REFERENCE, topics.JOINT_STATES, topics.CLOCK)),
    SIM: NodeTopics("uvms_sim", (topics.CLOCK, topics.JOINT_STATES, topics.DIAGNOSTICS),
                    (topics.REFERENCE_JOINT_STATES,)),
    SCENE_VIEW: NodeTopics(
        "uvms_scene_view", (topics.SCENE_MARKERS, topics.ROBOT_DESCRIPTION, topics.DIAGNOSTICS),
        (topics.JOINT_STATES, topics.TASK_REFERENCE, topics.ENVIRONMENT, topics.CLOCK)),
}


def published_topics(namespace: str) -> list[str]:
    """The fully qualified topics the suite's nodes publish in ``namespace``, sorted."""
    return sorted({topics.qualified(topic, namespace) for entry in NODE_TOPICS.values() for topic in entry.publishes})


def suite_nodes(scenario: Any, bag: Any, executor: Any = None, switching: Any = None,
                plant: Any = None, restarts: bool = False, view: bool = True) -> list[SuiteNode]:
    """The nodes of a lockstep run of ``scenario`` recorded to the bag folder ``bag``, recorder first.

    ``executor`` (``events`` / ``single_threaded``), ``switching`` (``smooth``
    / ``abrupt``) and the sim's ``plant`` (``kinematic`` / ``dynamic``;
    empty: the scenario's) override the parameter files when given. The
    values are strings, or launch substitutions resolved at launch time.
    With ``restarts`` (nodes of :data:`RESTARTABLE` are restarted when they
    die) the sim waits up to :data:`RESTART_REFERENCE_TIMEOUT` s for a reference. Without ``view``
    the run has no scene view, and the sim waits for one subscriber less.
    """
    common: dict[str, Any] = {"scenario": scenario}
    if executor is not None:
        common["executor"] = executor
    mission: dict[str, Any] = {**common, "recorders": 1}
    if switching is not None:
        mission["switching"] = switching
    observers = [SuiteNode("uvms_mission", "scene_view_node", "scene_view.yaml", {**common, "recorders": 1})
                 ] if view else []
    return [
        SuiteNode("uvms_mission", "recorder_node", "recorder.yaml", {"output": bag, "use_sim_time": True}),
        SuiteNode("uvms_mission", "mission_node", "mission.yaml", mission),
        SuiteNode("uvms_guidance", "guidance_node", "guidance.yaml", {**common, "recorders": 1}),
        *observers,
        SuiteNode("uvms_sim", "sim_node", "sim.yaml",
                  {**common, "expected_subscribers": 3 + len(observers),
                   **({"plant": plant} if plant is not None else {}),
                   **({"reference_timeout": RESTART_REFERENCE_TIMEOUT} if restarts else {})}),
    ]


def node_arguments(node: SuiteNode) -> list[str]:
    """The ROS arguments ``ros2 run`` would give ``node``: its package's parameter file, then the
    run's overrides (``--ros-args --params-file <share>/config/<file> -p name:=value ...``)."""
    share = Path(get_package_share_directory(node.package))
    arguments = ["--ros-args", "--params-file", str(share / "config" / node.params_file)]
    for name, value in node.overrides.items():
        arguments += ["-p", parameter_argument(name, value)]
    return arguments


def parameter_argument(name: str, value: ParameterValue) -> str:
    """``name:=value`` for ``--ros-args -p`` (booleans as YAML ``true`` / ``false``)."""
    text = ("true" if value else "false") if isinstance(value, bool) else str(value)
    return f"{name}:={text}"
