"""The package layering, read from every module's imports (AST, function-level imports included).

Bottom to top: ``uvms_msgs`` and ``uvms_core`` (pure Python, no rclpy) →
``uvms_ros`` (the ROS helpers every node shares) → ``uvms_guidance``,
``uvms_mission``, ``uvms_sim``, ``uvms_bridge`` (siblings: none imports
another) → ``uvms_bringup`` (composes them). An import that runs up, or
across between siblings, fails the test with the file and line. A package's own
tests (``test/``) keep to the same layering and use no helper of ``tests/support``,
so ``colcon test --packages-select <package>`` runs them alone.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from support.ros_env import REPO

SRC = REPO / "ros2_ws" / "src"
ALLOWED = {  # package → the suite packages it may import (itself always)
    "uvms_core": set(),
    "uvms_ros": {"uvms_core"},
    "uvms_guidance": {"uvms_core", "uvms_ros", "uvms_msgs"},
    "uvms_mission": {"uvms_core", "uvms_ros", "uvms_msgs"},
    "uvms_sim": {"uvms_core", "uvms_ros", "uvms_msgs"},
    "uvms_bridge": {"uvms_core", "uvms_ros", "uvms_msgs"},
    "uvms_bringup": {"uvms_core", "uvms_ros", "uvms_msgs", "uvms_guidance", "uvms_mission", "uvms_sim", "uvms_bridge"},
}
ROS_PACKAGES = ("rclpy", "rosidl", "rosgraph_msgs", "sensor_msgs", "std_msgs", "geometry_msgs", "diagnostic_msgs",
                "builtin_interfaces", "visualization_msgs", "action_msgs", "uvms_msgs", "mavros_msgs", "launch")
# Interface packages (no Python of their own): the suite's, and the copy of MAVROS's PositionTarget.
INTERFACES = {"uvms_msgs", "mavros_msgs"}


def modules(package: str) -> list[Path]:
    """Every Python file a package installs (its module tree and its launch files)."""
    root = SRC / package
    return sorted([*(root / package).rglob("*.py"), *(root / "launch").glob("*.py")])


def package_tests(package: str) -> list[Path]:
    """Every Python file of a package's own tests (its ``test/`` folder)."""
    return sorted((SRC / package / "test").rglob("*.py"))


def imported(path: Path) -> list[tuple[int, str]]:
    """(line, top-level module) of every import in ``path``."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name.split(".")[0]) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.lineno, node.module.split(".")[0]))
    return out


def test_every_suite_package_is_in_the_layering() -> None:
    found = {p.name for p in SRC.iterdir() if (p / "package.xml").is_file()}
    assert found == set(ALLOWED) | INTERFACES


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_no_import_runs_up_or_across(package: str) -> None:
    suite = set(ALLOWED) | {"uvms_msgs"}
    wrong = [f"{path.relative_to(REPO)}:{line}: imports {module}"
             for path in modules(package) + package_tests(package) for line, module in imported(path)
             if module in suite and module != package and module not in ALLOWED[package]]
    wrong += [f"{path.relative_to(REPO)}:{line}: imports {module} (a helper of tests/)"
              for path in package_tests(package) for line, module in imported(path) if module == "support"]
    assert not wrong, "\n".join(wrong)


def test_the_core_imports_nothing_of_ros() -> None:
    """Statically (no ROS package named in any import) and at run time (importing every module of
    uvms_core in a fresh interpreter loads no rclpy)."""
    wrong = [f"{path.relative_to(REPO)}:{line}: imports {module}"
             for path in modules("uvms_core") for line, module in imported(path) if module.startswith(ROS_PACKAGES)]
    assert not wrong, "\n".join(wrong)
    names = [".".join(p.relative_to(SRC / "uvms_core").with_suffix("").parts).removesuffix(".__init__")
             for p in modules("uvms_core")]
    probe = ("import importlib, sys\n"
             f"for name in {names!r}:\n    importlib.import_module(name)\n"
             "loaded = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosidl_runtime_py'))\n"
             "print(len(sys.modules), loaded)\nsys.exit(1 if loaded else 0)\n")
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                            env={"PYTHONPATH": str(SRC / "uvms_core"), "PATH": "/usr/bin:/bin"})
    assert result.returncode == 0, result.stdout + result.stderr


def test_the_core_mirror_of_the_message_constants_is_the_messages() -> None:
    from uvms_msgs.msg import GuidanceStatus, SystemOperatingState

    from uvms_core import messages
    flags = {name: value for name, value in vars(messages).items() if name.startswith("FLAG_")}
    assert flags == {name: getattr(GuidanceStatus, name) for name in dir(GuidanceStatus) if name.startswith("FLAG_")}
    codes = {name.lower(): getattr(SystemOperatingState, name) for name in
             ("STATIONARY", "MOBILE", "JOINT_FAULT", "COLLISION_AVOIDANCE", "HOLD", "COOPERATIVE")}
    assert messages.STATE_NAMES == {code: name for name, code in codes.items()}
    assert all(messages.STATE_CODES[name] == code for name, code in codes.items())
