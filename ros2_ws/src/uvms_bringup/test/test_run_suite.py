"""The main job's summary and how it names a node's end."""

from __future__ import annotations

import math
from pathlib import Path

from uvms_bringup.run_suite import check_output_folder, describe_exit
from uvms_bringup.run_summary import RunSummary


def test_exit_descriptions_name_the_signal() -> None:
    assert describe_exit(-9) == "killed by SIGKILL"
    assert describe_exit(3) == "exit code 3"


def test_summary_lines_hold_the_figures() -> None:
    summary = RunSummary("7.1.1", "run complete", True, ticks=3200, max_task_error=1e-5, max_closure_residual=2e-5,
                         operating_states=["revision 1: uvms1: stationary"], wall_time=2.0,
                         total_wall_time=4.0, real_time_factor=16.0, bag="b.mcap", bag_complete=True,
                         topic_counts={"/clock": 3201}, ros_domain=7, discovery_range="LOCALHOST")
    text = "\n".join(summary.lines())
    assert "max task error: 1e-05" in text and "real-time factor 16.0" in text
    assert "ROS domain: 7 (LOCALHOST discovery)" in text
    assert "revision 1: uvms1: stationary" in text and "complete" in text


def test_truncated_bag_says_how_to_recover() -> None:
    text = "\n".join(RunSummary("x", "node died", False, wall_time=math.nan).lines())
    assert "TRUNCATED" in text and "recover" in text


def test_the_run_folder_is_probed_and_left_clean(tmp_path: Path) -> None:
    assert check_output_folder(tmp_path / "run") is None
    assert list((tmp_path / "run").iterdir()) == []  # the probe is removed
    (tmp_path / "file").write_text("x")
    assert check_output_folder(tmp_path / "file" / "run") == (
        f"cannot write to the run folder {tmp_path / 'file' / 'run'}: Not a directory (choose another --output)")
