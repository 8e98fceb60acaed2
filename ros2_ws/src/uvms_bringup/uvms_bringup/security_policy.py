"""The suite's SROS2 access-control policy, made from its table of topics (:data:`~uvms_bringup.suite.NODE_TOPICS`).

``ros2 run uvms_bringup security_policy --namespace NS > policy.xml`` writes
the policy ``ros2 security create_permission`` (and ``create_enclave`` with
``--policy``, or ``generate_artifacts -p``) takes: one enclave
``/uvms[/NS]/<node>`` per node of the suite, whose profile (the node's name
and namespace) allows publishing and subscribing exactly the suite topics the
table gives that node, fully qualified in ``NS``, plus what every rclpy node
uses: publishing ``/rosout`` and ``/parameter_events`` and answering its
parameter services. Started with ``--ros-args --enclave /uvms/<node>`` under
``ROS_SECURITY_ENABLE=true`` and ``ROS_SECURITY_STRATEGY=Enforce`` a node can
then neither publish nor read anything else, and a process without the
keystore's certificates cannot join (docs/deployment.md). Enforcing needs a
DDS with the security plugins (a full ROS install); the Fast DDS of the PyPI
wheels has none.
"""

from __future__ import annotations

import argparse
import sys
import xml.etree.ElementTree as ElementTree
from typing import Sequence

from uvms_bringup.suite import NODE_TOPICS
from uvms_ros import topics

POLICY_VERSION = "0.2.0"  # the sros2 policy schema
NODE_PUBLISHES = ("/rosout", "/parameter_events")  # every rclpy node's own topics
PARAMETER_SERVICES = ("describe_parameters", "get_parameter_types", "get_parameters", "list_parameters",
                      "set_parameters", "set_parameters_atomically")  # answered by every rclpy node (~/...)
ENCLAVE_ROOT = "/uvms"


def enclave_path(namespace: str, node: str) -> str:
    """The enclave of ``node`` of a suite in ``namespace``: ``/uvms/<node>`` or ``/uvms/<ns>/<node>``."""
    return f"{ENCLAVE_ROOT}{topics.normalise_namespace(namespace)}/{node}"


def _topics_element(profile: ElementTree.Element, permission: str, names: Sequence[str]) -> None:
    if names:
        element = ElementTree.SubElement(profile, "topics", {permission: "ALLOW"})
        for name in names:
            ElementTree.SubElement(element, "topic").text = name


def policy(namespace: str = "") -> ElementTree.Element:
    """The policy of the suite's nodes in ``namespace`` (ValueError for a name ROS would refuse)."""
    ns = topics.normalise_namespace(namespace)
    root = ElementTree.Element("policy", {"version": POLICY_VERSION})
    enclaves = ElementTree.SubElement(root, "enclaves")
    for entry in NODE_TOPICS.values():
        enclave = ElementTree.SubElement(enclaves, "enclave", {"path": enclave_path(ns, entry.node)})
        profiles = ElementTree.SubElement(enclave, "profiles")
        profile = ElementTree.SubElement(profiles, "profile", {"ns": ns or "/", "node": entry.node})
        services = ElementTree.SubElement(profile, "services", {"reply": "ALLOW"})
        for service in PARAMETER_SERVICES:
            ElementTree.SubElement(services, "service").text = f"~/{service}"
        published = [topics.qualified(topic, ns) for topic in entry.publishes]
        _topics_element(profile, "publish", [*published, *NODE_PUBLISHES])
        _topics_element(profile, "subscribe", [topics.qualified(topic, ns) for topic in entry.subscribes])
    return root


def policy_text(namespace: str = "") -> str:
    """:func:`policy` as an indented XML document."""
    root = policy(namespace)
    ElementTree.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ElementTree.tostring(root, encoding="unicode") + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Print the suite's SROS2 policy for ``--namespace``."""
    parser = argparse.ArgumentParser(prog="security_policy", description=__doc__.splitlines()[0])
    parser.add_argument("--namespace", default="", help="ROS namespace of the suite (run_suite --namespace)")
    args = parser.parse_args(argv)
    try:
        text = policy_text(args.namespace)
    except ValueError as error:
        parser.error(str(error))
    sys.stdout.write(text)
    return 0


def entry_point() -> None:
    """Console-script entry of ``ros2 run uvms_bringup security_policy``."""
    raise SystemExit(main())
