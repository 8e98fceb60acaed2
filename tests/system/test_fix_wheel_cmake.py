"""The rewrite of the wheels' hard-coded builder paths."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from support.ros_env import REPO

spec = importlib.util.spec_from_file_location("fix_wheel_cmake", REPO / "scripts" / "fix_wheel_cmake.py")
fix_wheel_cmake = importlib.util.module_from_spec(spec)
assert spec.loader is not None
spec.loader.exec_module(fix_wheel_cmake)


def test_rewrites_builder_paths_to_this_interpreter_once(tmp_path: Path) -> None:
    cmake_dir = tmp_path / "share" / "std_msgs" / "cmake"
    cmake_dir.mkdir(parents=True)
    export = cmake_dir / "export_std_msgs__rosidl_generator_pyExport.cmake"
    export.write_text(
        'INTERFACE_INCLUDE_DIRECTORIES "'
        f"{fix_wheel_cmake.WHEEL_BUILDER_PYTHON_INCLUDE};{fix_wheel_cmake.WHEEL_BUILDER_NUMPY_INCLUDE}"
        '"\n'
    )
    untouched = cmake_dir / "other.cmake"
    untouched.write_text("set(X 1)\n")
    assert fix_wheel_cmake.rewrite(tmp_path) == (2, 1)
    text = export.read_text()
    assert "/opt/python/cp311-cp311" not in text
    mapping = fix_wheel_cmake.replacements()
    for new in mapping.values():
        assert new in text
    assert fix_wheel_cmake.rewrite(tmp_path) == (2, 0), "a second run must change nothing"
    assert untouched.read_text() == "set(X 1)\n"


def test_installed_venv_has_no_builder_paths_left() -> None:
    leftover = [
        path for path in (Path(sys.prefix) / "share").glob("*/cmake/*.cmake")
        if "/opt/python/cp311-cp311" in path.read_text(encoding="utf-8")
    ]
    assert leftover == []
