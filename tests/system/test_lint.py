"""The suite's lint, run as part of the tests (so ``./uvms test`` and CI run it).

``ruff`` (pyflakes, pycodestyle, isort, pydocstyle; ``ruff.toml``) over the
packages, tests and scripts, and ``mypy`` (``mypy.ini``) over the pure core
``uvms_core``; both are pinned in requirements.txt and installed in the venv.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from support.ros_env import REPO

BIN = Path(sys.executable).parent


def _run(*command: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(list(command), cwd=REPO, capture_output=True, text=True, timeout=600)


def test_ruff_finds_nothing() -> None:
    result = _run(str(BIN / "ruff"), "check", "--no-cache", "ros2_ws/src", "tests", "scripts")
    assert result.returncode == 0, result.stdout[-6000:] + result.stderr[-2000:]


def test_mypy_finds_nothing_in_the_core() -> None:
    result = _run(str(BIN / "mypy"), "--no-incremental")
    assert result.returncode == 0, result.stdout[-6000:] + result.stderr[-2000:]
