"""Running the suite without a usable set-up says what to run instead of a traceback."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from support.ros_env import REPO


def _copy_entry_points(target: Path) -> Path:
    """A repo copy with the entry script and scripts/, but no venv and no build."""
    shutil.copy2(REPO / "uvms", target / "uvms")
    shutil.copytree(REPO / "scripts", target / "scripts")
    shutil.copy2(REPO / "requirements.txt", target / "requirements.txt")
    return target


def _run(root: Path, *args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    environment = {k: v for k, v in os.environ.items() if not k.startswith(("VIRTUAL_ENV", "AMENT", "COLCON"))}
    environment.update(env or {})
    return subprocess.run(
        ["bash", str(root / "uvms"), *args], cwd=root, env=environment,
        capture_output=True, text=True, timeout=120,
    )


def _assert_advice(result: subprocess.CompletedProcess[str], advice: str) -> None:
    assert result.returncode != 0
    assert advice in result.stderr, result.stderr
    assert "Traceback" not in result.stdout + result.stderr


def test_main_job_before_setup_says_run_setup(tmp_path: Path) -> None:
    root = _copy_entry_points(tmp_path)
    _assert_advice(_run(root, "run", "--no-setup"), "run './uvms setup'")


def test_tests_before_setup_say_run_setup(tmp_path: Path) -> None:
    root = _copy_entry_points(tmp_path)
    _assert_advice(_run(root, "test", "--no-setup"), "run './uvms setup'")


def _broken_venv(root: Path) -> None:
    """A venv whose interpreter starts but lacks every dependency, and a built workspace marker."""
    bin_dir = root / ".venv" / "bin"
    bin_dir.mkdir(parents=True)
    fake_python = bin_dir / "python"
    fake_python.write_text("#!/bin/sh\nexit 1\n")
    fake_python.chmod(0o755)
    install = root / "ros2_ws" / "install"
    install.mkdir(parents=True)
    (install / "setup.bash").write_text("")


def test_main_job_with_broken_venv_says_setup_clean(tmp_path: Path) -> None:
    root = _copy_entry_points(tmp_path)
    _broken_venv(root)
    _assert_advice(_run(root, "run", "--no-setup"), "./uvms setup --clean")


def test_setup_with_broken_venv_says_setup_clean(tmp_path: Path) -> None:
    root = _copy_entry_points(tmp_path)
    _broken_venv(root)
    _assert_advice(_run(root, "run"), "./uvms setup --clean")


def test_setup_with_wrong_python_names_the_version_needed(tmp_path: Path) -> None:
    root = _copy_entry_points(tmp_path)
    fake = tmp_path / "python-not-311"
    fake.write_text("#!/bin/sh\nexit 1\n")
    fake.chmod(0o755)
    _assert_advice(_run(root, "setup", env={"UVMS_PYTHON": str(fake)}), "need Python 3.11")


def test_setup_without_python_says_how_to_point_at_one(tmp_path: Path) -> None:
    root = _copy_entry_points(tmp_path)
    _assert_advice(_run(root, "setup", env={"UVMS_PYTHON": "no-such-python3.11"}), "set UVMS_PYTHON")


def test_setup_without_cmake_names_the_missing_tool_before_installing(tmp_path: Path) -> None:
    """On a machine without CMake, set-up stops at once with what to install, and creates no venv."""
    (tmp_path / "repo").mkdir()
    root = _copy_entry_points(tmp_path / "repo")
    tools = tmp_path / "bin"
    tools.mkdir()
    for tool in ("bash", "dirname", "mkdir", "cat", "tr", "sha256sum", "cut", "cc", "c++"):
        (tools / tool).symlink_to(shutil.which(tool))
    python = shutil.which("python3.11")
    assert python is not None, "python3.11 is needed to run the suite's tests"
    result = _run(root, "setup", env={"PATH": str(tools), "UVMS_PYTHON": python})
    _assert_advice(result, "cmake not found")
    assert not (root / ".venv").exists()


def test_unknown_command_is_rejected_with_usage(tmp_path: Path) -> None:
    root = _copy_entry_points(tmp_path)
    result = _run(root, "frobnicate")
    _assert_advice(result, "unknown command 'frobnicate'")
    assert "./uvms run" in result.stderr


@pytest.mark.dds
def test_run_suite_outside_the_workspace_environment_names_setup() -> None:
    """The main-job executable itself, with the workspace missing from the ament index."""
    environment = dict(os.environ)
    environment["AMENT_PREFIX_PATH"] = str(REPO / ".venv")
    result = subprocess.run(
        [str(REPO / ".venv" / "bin" / "python"), "-c",
         "from uvms_bringup.run_suite import main; raise SystemExit(main())"],
        env=environment, capture_output=True, text=True, timeout=60,
        cwd=REPO / "ros2_ws" / "src" / "uvms_mission",
    )
    _assert_advice(result, "run './uvms setup'")
