"""Library runs of every chapter-7 scenario against stored reference joints.

``tests/system/data/chapter7_reference_joints.npz`` holds, for each ``uvms_core/scenarios/7.*.yaml``
file and both switching modes, every 50th row (and the last) of the library
run's joint positions as the code computed them when the file was written:
``<scenario>|<switching>|q`` (rows × variables, m and rad), ``|names`` (the
variables) and ``|ticks`` (the row indices). A change that moves code
without meaning to change the planner must leave them equal within 1e-12.
Regenerate the file only for a change that is meant to move the joints, and
say so in its commit.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from support.ros_env import REPO, SCENARIO_DIR
from uvms_core.scenario import load_scenario
from uvms_mission.mission_run import run_mission

REFERENCE = REPO / "tests" / "system" / "data" / "chapter7_reference_joints.npz"
SCENARIOS = sorted(p.stem for p in (SCENARIO_DIR).glob("7.*.yaml"))


@cache
def reference() -> dict[str, np.ndarray]:
    with np.load(REFERENCE) as stored:
        return {key: stored[key] for key in stored.files}


def test_every_chapter_7_scenario_has_a_reference() -> None:
    stored = {key.split("|")[0] for key in reference()}
    assert stored == set(SCENARIOS)


@pytest.mark.parametrize("switching", ["smooth", "abrupt"])
@pytest.mark.parametrize("name", SCENARIOS)
def test_library_run_equals_the_stored_reference(name: str, switching: str) -> None:
    history = run_mission(load_scenario(SCENARIO_DIR / f"{name}.yaml"), switching)  # type: ignore[arg-type]
    stored = reference()
    assert history.variables == stored[f"{name}|{switching}|names"].tolist()
    rows = stored[f"{name}|{switching}|ticks"]
    assert rows[-1] == len(history.t) - 1
    worst = float(np.abs(history.q[rows] - stored[f"{name}|{switching}|q"]).max())
    assert worst <= 1e-12, worst
