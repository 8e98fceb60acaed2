"""The realtime container's command line: ``--node NAME`` groups, each with the ROS arguments of that node."""

from __future__ import annotations

import pytest

from uvms_bringup.realtime_container import hosted_nodes
from uvms_ros.parameters import NodeConfigurationError


def test_each_node_takes_the_arguments_that_follow_it() -> None:
    argv = ["--node", "mission", "--ros-args", "--params-file", "m.yaml", "-p", "use_sim_time:=false",
            "--node", "guidance", "--ros-args", "-p", "mode:=realtime", "-r", "/uvms/joint_states:=/seq",
            "--node", "bridge"]
    assert hosted_nodes(argv) == [
        ("mission", ["--ros-args", "--params-file", "m.yaml", "-p", "use_sim_time:=false"]),
        ("guidance", ["--ros-args", "-p", "mode:=realtime", "-r", "/uvms/joint_states:=/seq"]),
        ("bridge", []),
    ]


@pytest.mark.parametrize(("argv", "reason"), [
    ([], "--node needs a node name"),
    (["--ros-args", "-p", "a:=1"], "expected --node NAME first, got '--ros-args'"),
    (["--node"], "--node needs a node name"),
    (["--node", "sim"], "--node 'sim' is not one of ['bridge', 'guidance', 'mission']"),
    (["--node", "mission", "--node", "mission"], "a node is named twice in ['mission', 'mission']"),
])
def test_a_malformed_command_line_is_refused_with_its_reason(argv: list[str], reason: str) -> None:
    with pytest.raises(NodeConfigurationError) as raised:
        hosted_nodes(argv)
    assert reason in str(raised.value)
