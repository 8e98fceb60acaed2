#!/usr/bin/env python3
"""Print mobility and rank of N for every thesis scenario (wrapper of uvms_core.kinematics.report).

Usage: .venv/bin/python scripts/kinematics_report.py [--task]
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "ros2_ws" / "src" / "uvms_core"))

from uvms_core.kinematics.report import main  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(main())
