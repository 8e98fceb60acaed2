"""Scenario limits (uvms_core.scenario.limits): files, YAML expansion, ticks, counts and magnitudes are
refused with a one-line ScenarioError naming the file, the key and the limit."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest
import yaml

from uvms_core.kinematics import urdf as urdf_module
from uvms_core.scenario import ScenarioError, limits, load_scenario, resolve_scenario_file
from uvms_core.scenario.yaml_lines import YamlLimitError, load_bounded
from uvms_core.scene_builder import build_scene

PACKAGE = Path(__file__).resolve().parents[1]  # ros2_ws/src/uvms_core
SCENARIOS = PACKAGE / "scenarios"
LIBRARY = [PACKAGE / "chains"]
SHIPPED = sorted(SCENARIOS.glob("*.yaml")) + sorted((PACKAGE.parent / "uvms_bridge" / "scenarios").glob("*.yaml"))


def _base(name: str = "7.1.1.yaml") -> dict[str, Any]:
    data = yaml.safe_load((SCENARIOS / name).read_text())
    if "extends" in data:  # the copy is written elsewhere: its base stays the shipped one
        data["extends"] = str(SCENARIOS / data["extends"])
    return data


def _write(folder: Path, data: dict[str, Any] | str, name: str = "probe.yaml") -> Path:
    path = folder / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def _refused(path: Path, build: bool = False) -> ScenarioError:
    """The ScenarioError loading (and, with ``build``, building) ``path`` raises; checks it is one line."""
    with pytest.raises(ScenarioError) as caught:
        scenario = load_scenario(path, LIBRARY)
        if build:
            build_scene(scenario)
    message = str(caught.value)
    assert "\n" not in message and len(message) < 400, message
    return caught.value


def alias_bomb(levels: int = 9, width: int = 9) -> str:
    """``levels`` anchors, each a list of ``width`` aliases of the previous one: width**levels leaves."""
    lines = ["l0: &l0 [" + ", ".join(['"lol"'] * width) + "]"]
    for level in range(1, levels):
        lines.append(f"l{level}: &l{level} [" + ", ".join([f"*l{level - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_every_shipped_scenario_is_within_the_limits(path: Path) -> None:
    assert build_scene(load_scenario(path)).variables
    assert path.stat().st_size < limits.MAX_SCENARIO_BYTES


def test_the_node_count_counts_aliases_expanded() -> None:
    data, _ = load_bounded(alias_bomb(levels=5))          # 9**5 = 59 049 leaves: under the limit, loads
    assert len(data["l4"]) == 9 and data["l4"][0][0][0][0] == ["lol"] * 9
    with pytest.raises(YamlLimitError, match="MAX_YAML_NODES"):
        load_bounded(alias_bomb(levels=6))                # 9**6 = 531 441 leaves


def test_an_alias_bomb_scenario_is_refused_with_its_line(tmp_path: Path) -> None:
    text = (SCENARIOS / "7.1.1.yaml").read_text() + alias_bomb()
    assert len(text.encode()) - (SCENARIOS / "7.1.1.yaml").stat().st_size < 2300  # the issue's 2.2 KB bomb
    error = _refused(_write(tmp_path, text))
    assert "MAX_YAML_NODES" in error.reason and error.line is not None and error.line > 40, str(error)


def test_recursive_aliases_and_deep_nesting_are_refused() -> None:
    with pytest.raises(YamlLimitError, match="recursive"):
        load_bounded("a: &a [1, *a]\n")
    with pytest.raises(YamlLimitError, match="MAX_YAML_DEPTH"):
        load_bounded("a: " + "[" * (limits.MAX_YAML_DEPTH + 5) + "]" * (limits.MAX_YAML_DEPTH + 5) + "\n")


@pytest.mark.parametrize(("time", "key", "limit"), [
    ({"duration": 1.0e6}, ("time", "duration"), "MAX_DURATION"),
    ({"duration": 1.0e300}, ("time", "duration"), "MAX_DURATION"),
    ({"step": 1.0e-9}, ("time", "step"), "MAX_TICKS"),
    ({"step": 1.0e-5, "duration": 20_000.0}, ("time", "step"), "MAX_TICKS"),
])
def test_ticks_and_durations_are_bounded(tmp_path: Path, time: dict[str, float], key: tuple[str, ...],
                                         limit: str) -> None:
    data = _base()
    data["time"].update(time)
    error = _refused(_write(tmp_path, data))
    assert error.key_path == key and limit in error.reason, str(error)
    assert str(error).startswith(f"{tmp_path / 'probe.yaml'}:{error.line}: time."), str(error)


@pytest.mark.parametrize(("edit", "key", "limit"), [
    (lambda d: d["clik_gains"].update(q_t1=1e300), ("clik_gains", "q_t1"), "MAX_CLIK_GAIN"),
    (lambda d: d["chains"][1]["mount"].update(x=1e300), ("chains", 1, "mount", "x"), "MAX_COORDINATE"),
    (lambda d: d["task"]["q_t1"].update(positions=[0.0, 1e300, 0.0, 2.2, 0.0]), ("task", "q_t1", "positions", 1),
     "MAX_COORDINATE"),
    (lambda d: d["task"]["q_t1"].update(times=[0.0, 8.0, 16.0, 24.0, 1e300]), ("task", "q_t1", "times", 4),
     "MAX_DURATION"),
    (lambda d: d["chains"][0].update(initial=[0.0, -2e4, 0.0]), ("chains", 0, "initial", 1), "MAX_COORDINATE"),
    (lambda d: d["systems"]["uvms1"]["states"]["stationary"].update(weights={"q_m1": 1e-9}),
     ("systems", "uvms1", "states", "stationary", "weights", "q_m1"), "WEIGHT_RANGE"),
])
def test_absurd_magnitudes_are_refused_at_their_key(tmp_path: Path, edit, key: tuple[Any, ...], limit: str) -> None:
    data = _base()
    data["clik_gains"] = {"q_t1": 10.0}
    edit(data)
    error = _refused(_write(tmp_path, data))
    assert error.key_path == key and limit in error.reason, str(error)
    assert error.line is not None


def test_library_parameters_are_bounded_too(tmp_path: Path) -> None:
    data = _base()
    data["chains"][1]["params"] = {"lengths": [1e300, 1.0, 1.0]}   # over the library's rrr_thesis_arm lengths
    error = _refused(_write(tmp_path, data))
    assert error.key_path == ("chains", 1, "params", "lengths", 0) and "MAX_COORDINATE" in error.reason, str(error)


def test_counts_of_variables_chains_and_obstacles_are_bounded(tmp_path: Path) -> None:
    data = _base()
    data["chains"] += [{"name": f"a{i}", "type": "planar_serial", "params": {"lengths": [0.1] * 12},
                        "variables": [f"q_a{i}_{j}" for j in range(12)], "initial": [0.1] * 12} for i in range(11)]
    error = _refused(_write(tmp_path, data))
    assert error.key_path == ("chains",) and "141 variables" in error.reason and "MAX_VARIABLES" in error.reason

    data = _base("7.1.1-obstacle.yaml")
    first = data["obstacles"][0]
    data["obstacles"] = [{**first, "name": f"o{i}", "chain": False} for i in range(limits.MAX_OBSTACLES + 1)]
    error = _refused(_write(tmp_path, data))
    assert error.key_path == ("obstacles",) and "MAX_OBSTACLES" in error.reason, str(error)


def test_scenario_files_are_bounded_in_size(tmp_path: Path) -> None:
    text = (SCENARIOS / "7.1.1.yaml").read_text() + ("#" * 99 + "\n") * (limits.MAX_SCENARIO_BYTES // 100)
    error = _refused(_write(tmp_path, text))
    assert "MAX_SCENARIO_BYTES" in error.reason and error.file == str(tmp_path / "probe.yaml"), str(error)


@pytest.mark.parametrize(("target", "kind"), [("/dev/zero", "a character device"), ("/etc", "a directory"),
                                              ("fifo", "a pipe")])
def test_extends_names_a_regular_file(tmp_path: Path, target: str, kind: str) -> None:
    if target == "fifo":
        os.mkfifo(tmp_path / "fifo")   # opened without blocking: no writer needed
    error = _refused(_write(tmp_path, f"extends: {target}\nname: probe\n"))
    assert error.key_path == ("extends",) and f"not a regular file ({kind})" in error.reason, str(error)


def test_the_extends_chain_is_bounded(tmp_path: Path) -> None:
    _write(tmp_path, (SCENARIOS / "7.1.1.yaml").read_text(), "s0.yaml")
    for i in range(1, limits.MAX_EXTENDS_DEPTH + 1):
        _write(tmp_path, f"extends: s{i - 1}.yaml\n", f"s{i}.yaml")
    assert load_scenario(tmp_path / f"s{limits.MAX_EXTENDS_DEPTH - 1}.yaml", LIBRARY).spec.name
    error = _refused(tmp_path / f"s{limits.MAX_EXTENDS_DEPTH}.yaml")
    assert "MAX_EXTENDS_DEPTH" in error.reason, str(error)


def serial_urdf(joints: int) -> str:
    """A URDF of ``joints`` revolute joints in series, links l0 .. l<joints>."""
    links = "".join(f'<link name="l{i}"/>' for i in range(joints + 1))
    chain = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
                    f'<origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>'
                    f'<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>' for i in range(joints))
    return f'<?xml version="1.0"?><robot name="probe">{links}{chain}</robot>'


def _urdf_scenario(folder: Path, file: str) -> Path:
    data = _base("3d-ur5-stationary.yaml")
    arm = data["chains"][1]
    del arm["library"]
    arm.update(type="urdf", params={"file": file, "base_link": "l0", "tip_link": "l6"})
    return _write(folder, data)


def test_a_small_urdf_arm_builds(tmp_path: Path) -> None:
    (tmp_path / "arm.urdf").write_text(serial_urdf(6))
    assert len(build_scene(load_scenario(_urdf_scenario(tmp_path, "arm.urdf"), LIBRARY)).variables) == 18


@pytest.mark.parametrize(("file", "reason"), [
    ("big.urdf", "500 joints, beyond the limit of 128 (MAX_URDF_JOINTS)"),
    ("/dev/zero", "not a regular file (a character device)"),
    ("/etc", "not a regular file (a directory)"),
    ("package://example-robot-data/../../../../etc/passwd", "inside the package's share folder"),
    ("package://../../etc/passwd", "is not a package name"),
])
def test_urdf_files_are_checked_before_pinocchio_reads_them(tmp_path: Path, monkeypatch, file: str,
                                                            reason: str) -> None:
    (tmp_path / "big.urdf").write_text(serial_urdf(500))

    def no_build(*args: Any) -> None:
        raise AssertionError("Pinocchio was asked to build the model")

    monkeypatch.setattr(urdf_module.pin, "buildModelFromUrdf", no_build)
    error = _refused(_urdf_scenario(tmp_path, file), build=True)
    assert error.key_path == ("chains", 1, "params", "file") and reason in error.reason, str(error)


def test_package_urls_stay_in_the_package_share_folder() -> None:
    with pytest.raises(ScenarioError, match=r"inside the package's share folder \(relative, without '\.\.'\)"):
        resolve_scenario_file("package://uvms_guidance/../../../../etc/passwd")
    with pytest.raises(ScenarioError, match="inside the package's share folder"):
        resolve_scenario_file("package://uvms_core//etc/passwd")
