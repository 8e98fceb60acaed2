"""The installed launch file starts the main job's nodes with the main job's parameters.

``launch`` and ``launch_ros`` are not installable from PyPI, so the launch file
is evaluated against stand-ins of the five names it uses: each records its
arguments. What is checked is the launch file's side of the contract (the
nodes, their installed executables and parameter files, the overrides, the
sim's exit ending the launch), not the launch system itself.
"""

from __future__ import annotations

import runpy
import sys
import types
from dataclasses import dataclass, field
from typing import Any

import pytest

from support.ros_env import INSTALL, require_built_workspace
from uvms_bringup.suite import SIM, suite_nodes

LAUNCH_FILE = INSTALL / "uvms_bringup" / "share" / "uvms_bringup" / "launch" / "suite.launch.py"


@dataclass(frozen=True)
class Recorded:
    """A stand-in launch object: its class name and constructor arguments."""

    kind: str
    args: tuple[Any, ...] = ()
    kwargs: dict[str, Any] = field(default_factory=dict)


def _stand_in(kind: str) -> type:
    def new(cls, *args: Any, **kwargs: Any) -> Recorded:
        return Recorded(kind, args, kwargs)
    return type(kind, (), {"__new__": new})


@pytest.fixture()
def launch_stand_ins(monkeypatch: pytest.MonkeyPatch) -> None:
    modules = {
        "launch": ["LaunchDescription"],
        "launch.actions": ["DeclareLaunchArgument", "Shutdown"],
        "launch.substitutions": ["LaunchConfiguration", "PathJoinSubstitution"],
        "launch_ros": [],
        "launch_ros.actions": ["Node"],
        "launch_ros.substitutions": ["FindPackageShare"],
    }
    for module_name, names in modules.items():
        module = types.ModuleType(module_name)
        for name in names:
            setattr(module, name, _stand_in(name))
        monkeypatch.setitem(sys.modules, module_name, module)


def _launch_description() -> Recorded:
    require_built_workspace()
    assert LAUNCH_FILE.is_file(), f"{LAUNCH_FILE} is not installed"
    description = runpy.run_path(str(LAUNCH_FILE))["generate_launch_description"]()
    assert description.kind == "LaunchDescription"
    return description


def test_launch_file_starts_the_main_jobs_nodes_with_its_parameters(launch_stand_ins: None) -> None:
    actions = _launch_description().args[0]
    declared = {a.args[0]: a.kwargs for a in actions if a.kind == "DeclareLaunchArgument"}
    nodes = [a.kwargs for a in actions if a.kind == "Node"]
    assert set(declared) == {"scenario", "bag", "executor", "switching", "plant"}
    assert all(d["description"] for d in declared.values())
    configuration = {name: Recorded("LaunchConfiguration", (name,)) for name in declared}
    expected = suite_nodes(configuration["scenario"], configuration["bag"], configuration["executor"],
                           configuration["switching"], configuration["plant"])
    assert [(n["package"], n["executable"]) for n in nodes] == [(e.package, e.executable) for e in expected]
    for node, wanted in zip(nodes, expected):
        assert (INSTALL / wanted.package / "lib" / wanted.package / wanted.executable).is_file()
        params_file, overrides = node["parameters"]
        assert params_file == Recorded("PathJoinSubstitution", (
            [Recorded("FindPackageShare", (wanted.package,)), "config", wanted.params_file],))
        assert (INSTALL / wanted.package / "share" / wanted.package / "config" / wanted.params_file).is_file()
        assert overrides == wanted.overrides
        ends_the_launch = node["on_exit"] is not None
        assert ends_the_launch == (wanted.name == SIM)
        if ends_the_launch:
            assert node["on_exit"].kind == "Shutdown"


def test_suite_nodes_record_first_and_wait_for_the_recorder() -> None:
    nodes = suite_nodes("s.yaml", "runs/x/bag", "events", "abrupt")
    assert [n.name for n in nodes] == ["uvms_mission/recorder_node", "uvms_mission/mission_node",
                                       "uvms_guidance/guidance_node", "uvms_mission/scene_view_node", SIM]
    recorder, mission, guidance, view, sim = (n.overrides for n in nodes)
    assert recorder == {"output": "runs/x/bag", "use_sim_time": True}
    assert mission == {"scenario": "s.yaml", "executor": "events", "recorders": 1, "switching": "abrupt"}
    assert guidance == view == {"scenario": "s.yaml", "executor": "events", "recorders": 1}
    assert sim == {"scenario": "s.yaml", "executor": "events", "expected_subscribers": 4}
    assert "executor" not in suite_nodes("s.yaml", "b")[1].overrides
    assert suite_nodes("s.yaml", "b", plant="dynamic")[-1].overrides["plant"] == "dynamic"
