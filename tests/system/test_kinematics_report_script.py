"""The repository's kinematics report script runs and prints every thesis scenario."""
from __future__ import annotations

import subprocess
import sys

from support.ros_env import REPO


def test_script_runs():
    out = subprocess.run([sys.executable, str(REPO / "scripts" / "kinematics_report.py")], capture_output=True,
                         text=True, check=True).stdout
    assert "spatial 2 UVMS x 2 arms" in out
