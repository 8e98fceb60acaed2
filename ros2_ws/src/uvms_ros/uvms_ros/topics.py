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
