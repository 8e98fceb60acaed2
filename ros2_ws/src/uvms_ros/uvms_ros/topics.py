"""Topic names and QoS profiles shared by every node of the suite.

Latched topics (active chain, operating state) are reliable and
transient_local with depth 1, so a node that starts or restarts late still
receives the current model, as long as its publisher lives (DDS keeps a
latched sample in its writer: a restarted mission finds none of its
predecessor's).

Streams (joint states, references, status, ``/clock``, ``/diagnostics``) are
written reliable, transient_local, keep last :data:`STREAM_DEPTH`
(:func:`stream_qos`) and read in two ways:

- live consumers (mission, guidance, sim, bridge) read them volatile
  (:func:`live_stream_qos`): they receive only what is written after they
  matched, never a backlog, also after a restart;
- the recorder reads them transient_local: a Fast DDS reader that matches a
  writer on its own side later than the writer matched it (discovery is not
  symmetric) misses what was written in between when it is volatile; when it
  is transient_local it asks the writer for its kept samples and loses
  nothing as long as it lags less than ``STREAM_DEPTH`` messages.
"""

from __future__ import annotations

from typing import Iterable

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# The suite's own topics are relative: a node resolves them in its namespace, so ``-r __ns:=/rov1``
# moves a whole suite to /rov1/uvms/... and two suites run side by side on one domain.
JOINT_STATES = "uvms/joint_states"
TASK_REFERENCE = "uvms/task_reference"
REFERENCE_JOINT_STATES = "uvms/reference_joint_states"
ACTIVE_CHAIN = "uvms/active_chain"
OPERATING_STATE = "uvms/operating_state"
GUIDANCE_STATUS = "uvms/guidance_status"
ENVIRONMENT = "uvms/environment"
SCENE_MARKERS = "uvms/scene_markers"
# The mission's operator services (std_srvs/Trigger).
HOLD_SERVICE = "uvms/hold"
RESUME_SERVICE = "uvms/resume"
# The mission's operating-state request (uvms_msgs/SetOperatingState).
SET_OPERATING_STATE_SERVICE = "uvms/set_operating_state"
# The mission's servo input (geometry_msgs/TwistStamped, frame world).
SERVO_TWIST = "uvms/servo_twist"
# The mission's task action (uvms_msgs/action/ExecuteTask): goals sent at run time.
EXECUTE_TASK_ACTION = "uvms/execute_task"
# The URDF under the topic name robot_state_publisher and RViz use, in the node's namespace.
ROBOT_DESCRIPTION = "robot_description"
# ROS's own conventions are absolute: rclpy's sim time reads /clock, diagnostic tools /diagnostics.
# A namespaced suite remaps both into its namespace (:func:`namespace_arguments`).
CLOCK = "/clock"
DIAGNOSTICS = "/diagnostics"

# Keep-last depth of streams: the slack (in ticks) a slow reliable reader, e.g. the recorder on a
# loaded machine, has before a lockstep publisher overwrites samples it has not acknowledged.
STREAM_DEPTH = 1000


def latched_qos() -> QoSProfile:
    """QoS of latched model topics: reliable, transient_local, keep last 1."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


def stream_qos() -> QoSProfile:
    """QoS the suite writes per-tick streams with: reliable, transient_local, keep last ``STREAM_DEPTH``.

    A writer keeps its last ``STREAM_DEPTH`` samples for readers that match late
    and ask for them (the recorder); volatile readers never receive them.
    """
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=STREAM_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


def live_stream_qos() -> QoSProfile:
    """QoS live consumers read streams with: :func:`stream_qos`, volatile (no backlog on a late match)."""
    profile = stream_qos()
    profile.durability = DurabilityPolicy.VOLATILE
    return profile


def normalise_namespace(namespace: str) -> str:
    """``namespace`` as ROS writes it: ``""`` for none, else ``/a/b`` (a leading slash, no trailing one).

    Raises ValueError for a name ROS would refuse (each part: letters, digits and underscores, not
    starting with a digit).
    """
    parts = [part for part in namespace.strip().strip("/").split("/")]
    if parts == [""]:
        return ""
    for part in parts:
        if not part or not (part[0].isalpha() or part[0] == "_") or not all(c.isalnum() or c == "_" for c in part):
            raise ValueError(f"namespace {namespace!r} is not a ROS namespace (parts of letters, digits and "
                             "underscores, not starting with a digit)")
    return "/" + "/".join(parts)


def namespace_arguments(namespace: str) -> list[str]:
    """ROS arguments that put a node in ``namespace`` with the clock and diagnostics of that namespace
    (``-r __ns:=/rov1 -r /clock:=/rov1/clock -r /diagnostics:=/rov1/diagnostics``); none for ``""``."""
    ns = normalise_namespace(namespace)
    if not ns:
        return []
    return ["-r", f"__ns:={ns}", "-r", f"{CLOCK}:={ns}{CLOCK}", "-r", f"{DIAGNOSTICS}:={ns}{DIAGNOSTICS}"]


def qualified(topic: str, namespace: str) -> str:
    """The fully qualified name of a suite topic in ``namespace`` (what a bag of that run records).

    Every suite topic is under the namespace, the absolute ones too (:func:`namespace_arguments`).
    """
    return normalise_namespace(namespace) + "/" + topic.lstrip("/")


def recorded_namespace(recorded: Iterable[str]) -> str:
    """The namespace of the run whose fully qualified topic names are ``recorded`` (e.g. a bag's channels).

    It is found from the joint-state stream, ``<ns>/uvms/joint_states``; ``""`` when that is at the
    root or absent. Raises ValueError when the names hold the stream of more than one namespace.
    """
    suffix = "/" + JOINT_STATES
    found = sorted({name[: -len(suffix)] for name in recorded if name.endswith(suffix)})
    if len(found) > 1:
        raise ValueError(f"topics of more than one suite namespace: {found}")
    return found[0] if found else ""
