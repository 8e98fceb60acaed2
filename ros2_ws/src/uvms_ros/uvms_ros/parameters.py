"""A node's ROS parameters, declared with their descriptors: what each is, its units, its range.

:func:`declare` gives a parameter an ``rcl_interfaces/ParameterDescriptor``
(``ros2 param describe`` shows it) with its description and, for a number
given :class:`Bounds`, its range. A ROS range is a closed interval, and rclpy
refuses a value outside it at declaration with its own exception; so
:func:`declare` first declares the parameter without the range, checks the
value itself and refuses a bad one as a :class:`NodeConfigurationError` that
names the parameter and what it must be (``rate must be positive (Hz), got
0.0``), then attaches the range, which guards later changes.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from uvms_core.errors import UvmsError

FINITE = sys.float_info.max  # an upper bound that refuses infinity
INT64_MAX = 2 ** 63 - 1  # the largest bound an IntegerRange holds
SCENARIO = "scenario file: a path or package://<pkg>/<path> (one file for every node of a run)"


class NodeConfigurationError(UvmsError, ValueError):
    """A parameter every node shares (``executor``) or a node's own parameter is invalid."""


@dataclass(frozen=True)
class Bounds:
    """The values a numeric parameter admits: ``low ≤ value ≤ high``, or ``low < value`` when ``above_low``.

    ``requirement`` says it in the error, ``"<name> must be <requirement>,
    got <value>"``. NaN is never admitted; ``high = math.inf`` admits
    infinity, ``high =`` :data:`FINITE` does not. The descriptor's range is the
    closed ``[low, high]`` (an integer one starts at ``low + 1`` when
    ``above_low``) and its ``additional_constraints`` the requirement.
    """

    requirement: str
    low: float = 0.0
    high: float = math.inf
    above_low: bool = False

    def admits(self, value: Any) -> bool:
        """True for an int or float within the bounds."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        return (value > self.low if self.above_low else value >= self.low) and value <= self.high

    def describe(self, descriptor: ParameterDescriptor, value: int | float) -> None:
        """Put the range of ``value``'s type and the requirement into ``descriptor``."""
        descriptor.additional_constraints = f"must be {self.requirement}"
        if isinstance(value, int):
            low = int(self.low) + 1 if self.above_low else int(self.low)
            descriptor.integer_range = [IntegerRange(from_value=low, to_value=int(min(self.high, INT64_MAX)))]
        else:
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(self.low),
                                                                  to_value=float(self.high))]


POSITIVE = Bounds("positive", above_low=True)
NON_NEGATIVE = Bounds("0 or more")


def declare(node: Node, name: str, default: Any, description: str, bounds: Bounds | None = None) -> Any:
    """Declare parameter ``name`` of ``node`` with ``description`` (and ``bounds``) and return its value.

    ``default`` is the value when no override sets one, or a
    ``Parameter.Type`` for a parameter without a default (its value is then
    ``None`` while unset). A parameter declared already (a node built with
    ``automatically_declare_parameters_from_overrides`` declares every
    override) keeps its value and type and gets the descriptor. A value
    outside ``bounds`` is a :class:`NodeConfigurationError`.
    """
    descriptor = ParameterDescriptor(description=description)
    declared = node.has_parameter(name)
    value = node.get_parameter(name).value if declared else node.declare_parameter(name, default, descriptor).value
    if bounds is not None:
        if not bounds.admits(value):
            raise NodeConfigurationError(f"{name} must be {bounds.requirement}, got {value}")
        bounds.describe(descriptor, value)
    if declared or bounds is not None:
        descriptor.type = node.describe_parameter(name).type
        node.set_descriptor(name, descriptor)
    return value
