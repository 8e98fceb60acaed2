"""The suite's mavros_msgs/PositionTarget: MAVROS's public field list, and never shadowing an installed MAVROS.

The definition must keep MAVROS's field names, types and order (so the type and its hash match) and its
constants; the package's CMakeLists builds nothing when another prefix of the ament index has mavros_msgs.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from support.ros_env import REPO, require_built_workspace

PACKAGE = REPO / "ros2_ws" / "src" / "mavros_msgs"
MARKER = Path("share/ament_index/resource_index/packages/mavros_msgs")   # an ament prefix's index entry
# MAVROS's mavros_msgs/PositionTarget, from its public field list: (type, name) in order, and the constants.
FIELDS = [("std_msgs/Header", "header"), ("uint8", "coordinate_frame"), ("uint16", "type_mask"),
          ("geometry_msgs/Point", "position"), ("geometry_msgs/Vector3", "velocity"),
          ("geometry_msgs/Vector3", "acceleration_or_force"), ("float32", "yaw"), ("float32", "yaw_rate")]
CONSTANTS = {
    "FRAME_LOCAL_NED": ("uint8", 1), "FRAME_LOCAL_OFFSET_NED": ("uint8", 7), "FRAME_BODY_NED": ("uint8", 8),
    "FRAME_BODY_OFFSET_NED": ("uint8", 9),
    "IGNORE_PX": ("uint16", 1), "IGNORE_PY": ("uint16", 2), "IGNORE_PZ": ("uint16", 4),
    "IGNORE_VX": ("uint16", 8), "IGNORE_VY": ("uint16", 16), "IGNORE_VZ": ("uint16", 32),
    "IGNORE_AFX": ("uint16", 64), "IGNORE_AFY": ("uint16", 128), "IGNORE_AFZ": ("uint16", 256),
    "FORCE": ("uint16", 512), "IGNORE_YAW": ("uint16", 1024), "IGNORE_YAW_RATE": ("uint16", 2048),
}


def parsed_definition() -> tuple[list[tuple[str, str]], dict[str, tuple[str, int]]]:
    """(type, name) of every field and name → (type, value) of every constant of the .msg file, in order."""
    fields, constants = [], {}
    for raw in (PACKAGE / "msg" / "PositionTarget.msg").read_text(encoding="utf-8").splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        constant = re.fullmatch(r"(\S+)\s+([A-Z_]+)\s*=\s*(\d+)", line)
        if constant:
            constants[constant[2]] = (constant[1], int(constant[3]))
        else:
            kind, name = line.split()
            fields.append((kind, name))
    return fields, constants


def test_the_definition_is_mavros_field_list_and_constants() -> None:
    fields, constants = parsed_definition()
    assert fields == FIELDS
    assert constants == CONSTANTS


def test_the_built_message_and_the_bridge_agree_with_it() -> None:
    require_built_workspace()
    from mavros_msgs.msg import PositionTarget

    from uvms_bridge import ardusub

    assert list(PositionTarget.get_fields_and_field_types()) == [name for _, name in FIELDS]
    types = PositionTarget.get_fields_and_field_types()
    assert [types[n] for _, n in FIELDS] == ["std_msgs/Header", "uint8", "uint16", "geometry_msgs/Point",
                                             "geometry_msgs/Vector3", "geometry_msgs/Vector3", "float", "float"]
    for name, (_, value) in CONSTANTS.items():
        assert getattr(PositionTarget, name) == value, name
    for name in [n for n in CONSTANTS if n.startswith("IGNORE_")] + ["FORCE", "FRAME_LOCAL_NED"]:
        assert getattr(ardusub, name) == CONSTANTS[name][1], f"uvms_bridge.ardusub.{name}"


def configure(tmp_path: Path, ament_prefixes: list[Path], install_prefix: Path) -> tuple[str, Path]:
    """Run CMake's configure step of the package; its output and build folder."""
    build = tmp_path / "build"
    build.mkdir()
    # the environment's prefixes without any mavros_msgs (this workspace's own build has one)
    others = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)
              if p and not (Path(p) / MARKER).exists()]
    env = {**os.environ, "AMENT_PREFIX_PATH": os.pathsep.join([*map(str, ament_prefixes), *others])}
    result = subprocess.run(["cmake", str(PACKAGE), f"-DCMAKE_INSTALL_PREFIX={install_prefix}",
                             f"-DPython3_EXECUTABLE={sys.executable}", "-DBUILD_TESTING=OFF"],
                            cwd=build, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    return result.stdout, build


def fake_mavros_prefix(root: Path) -> Path:
    marker = root / MARKER
    marker.parent.mkdir(parents=True)
    marker.write_text("")
    return root


def test_an_installed_mavros_msgs_is_never_shadowed(tmp_path: Path) -> None:
    """Another prefix with mavros_msgs in its ament index: a STATUS line, nothing generated, nothing installed."""
    mavros = fake_mavros_prefix(tmp_path / "mavros")
    install = tmp_path / "install"
    output, build = configure(tmp_path, [mavros], install)
    assert f"using the installed mavros_msgs of {mavros}" in output
    assert not [p for p in build.iterdir() if p.name.startswith(("rosidl", "ament", "mavros_msgs__"))]
    installed = subprocess.run(["cmake", "--install", str(build)], capture_output=True, text=True, timeout=60)
    assert installed.returncode == 0, installed.stderr
    assert not install.exists(), sorted(str(p) for p in install.rglob("*"))


@pytest.mark.parametrize("where", ["own install prefix", "no mavros"])
def test_the_own_install_prefix_does_not_count_as_mavros(tmp_path: Path, where: str) -> None:
    """Rebuilding over its own install (its index entry in AMENT_PREFIX_PATH), or no MAVROS: it generates."""
    own = fake_mavros_prefix(tmp_path / "own")
    output, build = configure(tmp_path, [own] if where == "own install prefix" else [], own)
    assert "using the installed mavros_msgs" not in output
    assert (build / "rosidl_generator_py__arguments.json").is_file()
