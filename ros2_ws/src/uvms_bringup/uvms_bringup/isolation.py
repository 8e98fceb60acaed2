"""The main job's isolation: the ROS domain and discovery range of its nodes, and the pre-flight check.

``--domain`` (default ``auto``) chooses the domain the run's nodes talk on:
``auto`` reserves the lowest free domain of
:data:`uvms_ros.domains.AUTO_DOMAINS` for the job's lifetime
(:func:`uvms_ros.domains.reserve_domain`), ``env`` keeps ``ROS_DOMAIN_ID``
as set (0, ROS's default, when unset), a number is that domain.
``--discovery`` (default ``localhost``) sets ``ROS_AUTOMATIC_DISCOVERY_RANGE``:
``localhost`` (nodes find each other over the loopback only, nothing is
announced on the network), ``subnet`` (multicast on every interface, for a
suite spread over hosts), ``env`` keeps the variable (and ``ROS_STATIC_PEERS``)
as set. Both go into the job's environment, which its nodes inherit.

Before any node starts, :func:`foreign_publishers` looks at the graph of the
chosen domain: a publisher on a topic the suite's nodes publish
(:func:`uvms_bringup.suite.published_topics`) would be heard by the run's
readers, so the job refuses to run (:data:`EXIT_FOREIGN_PUBLISHERS`). With
localhost discovery, no ``ROS_STATIC_PEERS`` and no DDS participant of the
domain on this computer (:func:`uvms_ros.domains.local_participants`, which
sees Fast DDS participants by their UDP ports: the case of ``--domain auto``)
there is nobody to hear and the graph is not read. Otherwise a node of the
job's own reads it for :data:`PROBE_WAIT` s (subnet discovery, nobody here),
or up to :data:`PROBE_WAIT_SHARED` s when participants on this computer use
the domain (Fast DDS takes up to ~2.5 s to discover them on a loaded
computer), ending as soon as strangers were found with their node names.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Any

from uvms_bringup.suite import published_topics
from uvms_core.outcome import EXIT_FOREIGN_PUBLISHERS
from uvms_ros.domains import (
    DISCOVERY_RANGES,
    DomainError,
    DomainReservation,
    explicit_domain,
    local_participants,
    reserve_domain,
)

DOMAIN_CHOICES = "auto | env | 0..232"
DISCOVERY_CHOICES = ("localhost", "subnet", "env")
PROBE_WAIT = 1.0  # s of discovery before the graph is read
PROBE_WAIT_SHARED = 3.0  # s of it when other participants on this computer use the domain
PROBE_POLL = 0.1  # s between graph reads


def domain_option(text: str) -> str:
    """``--domain``'s value checked: ``auto``, ``env`` or a domain id (argparse's error otherwise)."""
    if text not in ("auto", "env"):
        try:
            explicit_domain(text)
        except DomainError as error:
            raise argparse.ArgumentTypeError(str(error)) from None
    return text


def choose_domain(option: str) -> DomainReservation:
    """The run's domain for ``--domain option``; DomainError when none can be had."""
    if option == "auto":
        return reserve_domain()
    if option == "env":
        return DomainReservation(explicit_domain(os.environ.get("ROS_DOMAIN_ID") or "0"), None)
    return DomainReservation(explicit_domain(option), None)


def apply_isolation(domain: int, discovery: str) -> str:
    """Put ``domain`` and the discovery range of ``--discovery discovery`` into this process's environment
    (inherited by the nodes it starts); the discovery range in effect (``LOCALHOST``, ``SUBNET``, or the
    environment's, ``SUBNET`` when unset, as ROS defaults)."""
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    if discovery != "env":
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = DISCOVERY_RANGES[discovery]
    return os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") or "SUBNET"


def describe_publisher(topic: str, endpoint: Any) -> str:
    """``<topic> by <namespace>/<node> (gid <hex>)`` of a graph endpoint; ``unknown`` for a node whose name
    has not been discovered (not a ROS node, or its name not yet announced)."""
    known = endpoint.node_name and not endpoint.node_name.startswith("_NODE_NAME_UNKNOWN_")
    name = f"{endpoint.node_namespace.rstrip('/')}/{endpoint.node_name}" if known else "unknown"
    return f"{topic} by {name} (gid {bytes(endpoint.endpoint_gid).hex()})"


def foreign_publishers(namespace: str, domain: int, discovery_range: str) -> list[str]:
    """Publishers on the suite's published topics of ``namespace`` seen on ``domain`` (this process's
    environment's) with ``discovery_range`` (:func:`describe_publisher`, sorted): before the run's nodes
    start, every one is a stranger. The graph is read for the module's probe time, or shorter once
    publishers were found and their node names are known."""
    import rclpy

    here = local_participants(domain)
    if here == 0 and discovery_range == DISCOVERY_RANGES["localhost"] and not os.environ.get("ROS_STATIC_PEERS"):
        return []
    wait = PROBE_WAIT_SHARED if here else PROBE_WAIT

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("uvms_preflight", context=context, start_parameter_services=False,
                                 enable_rosout=False)
        try:
            deadline = time.monotonic() + wait
            while True:
                found = sorted(describe_publisher(topic, endpoint) for topic in published_topics(namespace)
                               for endpoint in node.get_publishers_info_by_topic(topic))
                if (found and not any(" by unknown " in entry for entry in found)) or time.monotonic() >= deadline:
                    return found
                time.sleep(PROBE_POLL)
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def isolate(domain: str, discovery: str, namespace: str) -> tuple[DomainReservation, str] | int:
    """The main job's domain (``--domain domain``, reserved) and discovery range (``--discovery
    discovery``), put into the environment its nodes inherit, after the pre-flight check of ``namespace``'s
    topics; the exit code when the job cannot run (said in one line on stderr)."""
    try:
        reservation = choose_domain(domain)
    except DomainError as error:
        print(f"run_suite: --domain {domain}: {error}", file=sys.stderr)
        return 1
    discovery_range = apply_isolation(reservation.domain, discovery)
    print(f"run_suite: ROS domain {reservation.domain}, {discovery_range} discovery "
          f"(attach tools with ROS_DOMAIN_ID={reservation.domain} ROS_AUTOMATIC_DISCOVERY_RANGE={discovery_range})",
          flush=True)
    strangers = foreign_publishers(namespace, reservation.domain, discovery_range)
    if strangers:
        print(f"run_suite: refused: ROS domain {reservation.domain} already has publishers on the suite's topics, "
              f"which its nodes would hear: {'; '.join(strangers)} (stop them, or choose another --domain)",
              file=sys.stderr)
        return EXIT_FOREIGN_PUBLISHERS
    return reservation, discovery_range
