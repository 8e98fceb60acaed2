"""Guidance adopts the first active chain as it arrives, before any tick."""

from __future__ import annotations

import signal
import subprocess
from pathlib import Path

import pytest

from support.ros_env import installed_node_command, require_built_workspace, start, wait_until


@pytest.mark.dds
def test_the_first_chain_is_adopted_on_arrival_not_in_the_first_tick(tmp_path: Path) -> None:
    """Mission and guidance without a sim: no joint state ever comes, so no tick runs; the chain
    is configured anyway, and its cost (numpy's lazy imports, the first partition) is not paid
    inside tick 0."""
    require_built_workspace()
    log = tmp_path / "guidance.log"
    mission = start(installed_node_command("uvms_mission", "mission_node", "mission.yaml"))
    with log.open("w") as out:  # to a file: read while the node runs
        guidance = subprocess.Popen(installed_node_command("uvms_guidance", "guidance_node", "guidance.yaml"),
                                    stdout=out, stderr=subprocess.STDOUT, text=True)
    try:
        adopted = wait_until(lambda: "active chain revision 1 of" in log.read_text(), 60.0, poll=0.2)
    finally:
        for process in (guidance, mission):
            process.send_signal(signal.SIGINT)
        for process in (guidance, mission):
            process.communicate(timeout=30)
    text = log.read_text()
    assert adopted, text
    assert "adopted" in text.split("active chain revision 1 of", 1)[1].splitlines()[0], text
    assert guidance.returncode == 0 and mission.returncode == 0, text
