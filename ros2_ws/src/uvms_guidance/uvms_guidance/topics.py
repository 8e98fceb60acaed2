"""Topic names and QoS profiles shared by every node of the suite.

Latched topics (active chain, operating state) are reliable and
transient_local with depth 1, so a node that starts or restarts late still
receives the current model, as long as its publisher lives (DDS keeps a
latched sample in its writer: a restarted mission finds none of its
predecessor's). Streaming topics (joint states, references,
status) are reliable, volatile, keep-last.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

JOINT_STATES = "/uvms/joint_states"
TASK_REFERENCE = "/uvms/task_reference"
REFERENCE_JOINT_STATES = "/uvms/reference_joint_states"
ACTIVE_CHAIN = "/uvms/active_chain"
OPERATING_STATE = "/uvms/operating_state"
GUIDANCE_STATUS = "/uvms/guidance_status"
ENVIRONMENT = "/uvms/environment"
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
    """QoS of per-tick streams: reliable, volatile, keep last ``STREAM_DEPTH``."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=STREAM_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )
