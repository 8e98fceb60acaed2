"""Parameters declared with descriptors (``uvms_ros.parameters.declare``): description, range, clear refusals."""

from __future__ import annotations

import math

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter

from uvms_ros.parameters import FINITE, NON_NEGATIVE, POSITIVE, Bounds, NodeConfigurationError, declare

pytestmark = pytest.mark.usefixtures("ros")  # rclpy's default context, which the nodes are built in


def _node(*overrides: Parameter, automatic: bool = False) -> Node:
    return Node("parameters_probe", parameter_overrides=list(overrides),
                automatically_declare_parameters_from_overrides=automatic)


def test_a_parameter_gets_its_description_and_range() -> None:
    node = _node(Parameter("rate", value=50.0))
    assert declare(node, "rate", 100.0, "Hz of the timer", POSITIVE) == 50.0
    descriptor = node.describe_parameter("rate")
    assert descriptor.description == "Hz of the timer" and descriptor.additional_constraints == "must be positive"
    assert [(r.from_value, r.to_value) for r in descriptor.floating_point_range] == [(0.0, math.inf)]
    assert not node.set_parameters([Parameter("rate", value=-1.0)])[0].successful  # the range guards later sets
    node.destroy_node()


def test_an_integer_range_starts_above_an_open_low_end() -> None:
    node = _node()
    declare(node, "count", 2, "how many", POSITIVE)
    declare(node, "recorders", 0, "how many more", NON_NEGATIVE)
    assert [(r.from_value, r.to_value) for r in node.describe_parameter("count").integer_range] == [(1, 2 ** 63 - 1)]
    assert node.describe_parameter("recorders").integer_range[0].from_value == 0
    node.destroy_node()


@pytest.mark.parametrize("value, bounds, message", [
    (0.0, Bounds("positive (Hz)", above_low=True), "rate must be positive (Hz), got 0.0"),
    (math.nan, NON_NEGATIVE, "rate must be 0 or more, got nan"),
    (math.inf, Bounds("0 (never) or a positive time in s", high=FINITE),
     "rate must be 0 (never) or a positive time in s, got inf"),
])
def test_a_value_out_of_bounds_names_the_parameter_and_the_reason(value: float, bounds: Bounds, message: str) -> None:
    node = _node(Parameter("rate", value=value))
    with pytest.raises(NodeConfigurationError) as refused:
        declare(node, "rate", 1.0, "a rate", bounds)
    assert str(refused.value) == message
    node.destroy_node()


def test_a_parameter_declared_from_its_override_keeps_value_and_type() -> None:
    node = _node(Parameter("command_rate", value=5), Parameter("topic", value="/x"), automatic=True)
    assert declare(node, "command_rate", 0.0, "Hz", NON_NEGATIVE) == 5
    assert declare(node, "topic", "", "a topic") == "/x"
    assert node.describe_parameter("topic").description == "a topic"
    assert node.describe_parameter("command_rate").integer_range[0].from_value == 0
    node.destroy_node()


def test_a_parameter_without_default_is_none_while_unset() -> None:
    node = _node()
    assert declare(node, "joints", Parameter.Type.STRING_ARRAY, "joint names") is None
    assert node.describe_parameter("joints").description == "joint names"
    node.destroy_node()
