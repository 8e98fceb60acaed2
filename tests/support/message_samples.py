"""Deterministic messages with every field set, for round-trip tests.

``sample(msg_class, seed)`` walks the message's rosidl introspection
(``get_fields_and_field_types``) and fills each field with a value derived
from ``seed`` and the field's position, recursing into nested messages and
sequences, so a publisher process and a receiver process build equal
messages independently.

Run as a script, it publishes samples: ``python -m support.message_samples
PKG/msg/Type TOPIC COUNT``.
"""

from __future__ import annotations

import importlib
import sys
import time
from typing import Any

INTEGER_RANGES = {
    "int8": (-128, 127), "uint8": (0, 255), "octet": (0, 255), "char": (0, 255),
    "int16": (-(2**15), 2**15 - 1), "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1), "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1), "uint64": (0, 2**64 - 1),
}
SEQUENCE_LENGTH = 3


def message_class(type_name: str) -> type:
    """Import ``pkg/msg/Type`` and return the message class."""
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def _scalar(field_type: str, seed: int) -> Any:
    if field_type == "boolean":
        return seed % 2 == 1
    if field_type in ("float", "double"):
        return seed * 0.25 - 1.5  # exactly representable in float32 and float64
    if field_type in ("string", "wstring"):
        return f"value-{seed}"
    if field_type in INTEGER_RANGES:
        low, high = INTEGER_RANGES[field_type]
        value = low + (seed * 37) % (high - low + 1)
        return bytes([value]) if field_type == "octet" else value
    return sample(message_class(_qualified(field_type)), seed)


def _qualified(field_type: str) -> str:
    package, name = field_type.split("/")
    return f"{package}/msg/{name}"


def sample(msg_class: type, seed: int = 1) -> Any:
    """A message of ``msg_class`` whose every field depends on ``seed``."""
    message = msg_class()
    for index, (name, field_type) in enumerate(msg_class.get_fields_and_field_types().items()):
        field_seed = seed * 101 + index
        if field_type.startswith("sequence<"):
            element = field_type[len("sequence<"):-1].split(",")[0]
            value = [_scalar(element, field_seed + k) for k in range(SEQUENCE_LENGTH)]
        else:
            value = _scalar(field_type, field_seed)
        setattr(message, name, value)
    return message


def _publish(type_name: str, topic: str, count: int) -> None:
    import rclpy

    rclpy.init()
    node = rclpy.create_node("message_sample_publisher")
    msg_class = message_class(type_name)
    publisher = node.create_publisher(msg_class, topic, 10)
    deadline = time.monotonic() + 20.0
    while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    for seed in range(1, count + 1):
        publisher.publish(sample(msg_class, seed))
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.5)  # let reliable delivery finish before the participant goes away
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    _publish(sys.argv[1], sys.argv[2], int(sys.argv[3]))
