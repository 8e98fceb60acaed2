"""Several nodes in one process (``run_nodes``, the suite container): exit codes and bad configuration."""

from __future__ import annotations

import subprocess
import sys

from support.ros_env import INSTALL, REPO, installed_node_command, require_built_workspace

TWO_NODES = """
import sys
from rclpy.node import Node
from rclpy.parameter import Parameter
from uvms_ros.node_support import NodeConfigurationError, run_nodes

class Ends(Node):
    def __init__(self, name, executor, code):
        super().__init__(name, parameter_overrides=[Parameter("executor", value=executor)])
        def end():
            self.exit_code = code  # how a node ends its run: run_nodes stops spinning every node
        if code is not None:
            self.create_timer(0.2, end)

class Refuses(Node):
    def __init__(self):
        super().__init__("refuses")
        raise NodeConfigurationError("refuses: gain must be positive")

case = sys.argv[1]
makers = {
    "exit": [lambda: Ends("a", "events", None), lambda: Ends("b", "events", 3)],
    "executors": [lambda: Ends("a", "events", None), lambda: Ends("b", "single_threaded", None)],
    "refused": [lambda: Ends("a", "events", None), Refuses],
}[case]
run_nodes(makers, "test_process", ())
"""


def _run_case(case: str) -> subprocess.CompletedProcess[str]:
    require_built_workspace()
    return subprocess.run([sys.executable, "-c", TWO_NODES, case], capture_output=True, text=True, timeout=60)


def test_the_process_ends_with_the_exit_code_of_the_node_that_ended_it() -> None:
    result = _run_case("exit")
    assert result.returncode == 3, result.stderr


def test_nodes_of_one_process_must_agree_on_the_executor() -> None:
    result = _run_case("executors")
    assert result.returncode == 2
    assert "bad parameters: nodes of one process share one executor" in result.stderr
    assert "'a': 'events'" in result.stderr and "'b': 'single_threaded'" in result.stderr


def test_a_node_refusing_its_configuration_ends_the_process_with_exit_2() -> None:
    result = _run_case("refused")
    assert result.returncode == 2
    assert "bad parameters: refuses: gain must be positive" in result.stderr
    assert "Traceback" not in result.stderr


def test_the_suite_container_names_a_missing_scenario_file(tmp_path) -> None:
    require_built_workspace()
    missing = tmp_path / "nowhere.yaml"
    container = INSTALL / "uvms_bringup" / "lib" / "uvms_bringup" / "suite_container"
    result = subprocess.run([str(container), "--scenario", str(missing)], capture_output=True, text=True,
                            timeout=60, cwd=REPO)
    assert result.returncode == 2
    assert "bad parameters" in result.stderr and str(missing) in result.stderr
    assert "Traceback" not in result.stderr


def test_a_negative_resend_period_is_refused_by_the_sim() -> None:
    require_built_workspace()
    command = installed_node_command("uvms_sim", "sim_node", "sim.yaml", "resend_period:=-1.0")
    result = subprocess.run(command, capture_output=True, text=True, timeout=60, cwd=REPO)
    assert result.returncode == 2
    assert "bad parameters: resend_period must be 0 (never) or a positive time in s, got -1.0" in result.stderr
