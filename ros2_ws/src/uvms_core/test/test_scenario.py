"""Scenario files: every shipped scenario loads; every malformed one gets a specific error."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from uvms_core.scenario import ScenarioError, load_scenario, parse_scenario

PACKAGE = Path(__file__).resolve().parents[1]  # ros2_ws/src/uvms_core
SCENARIO_DIR = PACKAGE / "scenarios"
SCENARIOS = sorted(SCENARIO_DIR.glob("*.yaml"))
LIBRARY = [PACKAGE / "chains"]
BAD = sorted((Path(__file__).parent / "bad_scenarios").glob("*.yaml"))


def _expectation(path: Path) -> tuple[str, str]:
    header = dict(
        re.match(r"# expect-(key|reason): ?(.*)", line).groups()  # type: ignore[union-attr]
        for line in path.read_text().splitlines()[:2]
    )
    return header["key"], header["reason"]


def test_there_are_enough_malformed_fixtures() -> None:
    assert len(BAD) >= 25


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenario_loads(path: Path) -> None:
    scenario = load_scenario(path)
    assert scenario.variables(), path
    for system in scenario.spec.systems.values():
        assert system.initial_state in system.states


@pytest.mark.parametrize("path", BAD, ids=lambda p: p.stem)
def test_malformed_scenario_gets_a_specific_error(path: Path) -> None:
    key, reason = _expectation(path)
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path, LIBRARY)
    error = caught.value
    message = str(error)
    assert message.startswith(str(path)), message
    assert reason in message, message
    if key:
        assert f": {key}: " in message, message
    assert error.line is not None, f"no line number in {message}"


def test_line_number_points_at_the_offending_key() -> None:
    text = "version: 1\nname: x\nscrew_system: planar\ntime:\n  step: -1.0\n  duration: 1.0\n"
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(text, "inline.yaml")
    assert caught.value.line == 5
    assert caught.value.key_path == ("time", "step")
    assert str(caught.value).startswith("inline.yaml:5: time.step: ")


def test_missing_file_is_reported_with_its_path(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ScenarioError, match="nope.yaml: <document>: cannot read the file"):
        load_scenario(missing)


def test_non_utf8_file_is_reported(tmp_path: Path) -> None:
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: caf\xe9\n".encode("latin-1"))
    with pytest.raises(ScenarioError, match="not UTF-8 text"):
        load_scenario(path)


def test_library_chain_supplies_type_params_and_is_overridable() -> None:
    scenario = load_scenario(SCENARIO_DIR / "7.1.1.yaml")
    arm = next(chain for chain in scenario.chains if chain.name == "m1")
    assert arm.type == "planar_serial"
    assert arm.params.lengths == [2.0, 2.0, 2.15]
    text = (SCENARIO_DIR / "7.1.1.yaml").read_text().replace(
        "    library: rrr_thesis_arm\n", "    library: rrr_thesis_arm\n    params: {lengths: [1.0, 1.0, 1.0]}\n"
    )
    overridden = parse_scenario(text, "override.yaml", LIBRARY)
    assert next(c for c in overridden.chains if c.name == "m1").params.lengths == [1.0, 1.0, 1.0]


def test_a_scenario_kept_anywhere_uses_the_suites_chain_bank(tmp_path: Path) -> None:
    """A user's scenario outside the repository (no chains/ folder near it) extends a shipped one."""
    mine = tmp_path / "mine.yaml"
    mine.write_text(f"extends: {SCENARIO_DIR / '7.1.1.yaml'}\nname: mine\n")
    scenario = load_scenario(mine)
    assert scenario.spec.name == "mine"
    assert next(c for c in scenario.chains if c.name == "m1").params.lengths == [2.0, 2.0, 2.15]


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


def test_extends_merges_mappings_and_replaces_lists(tmp_path: Path) -> None:
    base = (SCENARIO_DIR / "7.1.1.yaml").read_text()
    _write(tmp_path, "base.yaml", base)
    child = _write(tmp_path, "child.yaml", "extends: base.yaml\nname: child\n"
                   "systems:\n  uvms1:\n    states:\n      stationary: {primary: [q_v3]}\n")
    scenario = load_scenario(child, LIBRARY)
    assert scenario.spec.name == "child"
    system = scenario.spec.systems["uvms1"]
    assert system.states["stationary"].primary == ["q_v3"]
    assert system.vehicle == "v1" and system.initial_state == "stationary"  # kept from the base
    assert scenario.spec.clik_gains == {"q_t1": 100.0, "q_t2": 100.0, "q_t3": 10.0}


def test_error_in_a_base_key_names_the_base_file_and_line(tmp_path: Path) -> None:
    base = (SCENARIO_DIR / "7.1.1.yaml").read_text().replace("q_t3: 10.0}", "q_t3: -1.0}")
    base_path = _write(tmp_path, "base.yaml", base)
    child = _write(tmp_path, "child.yaml", "extends: base.yaml\nname: child\n")
    with pytest.raises(ScenarioError) as caught:
        load_scenario(child, LIBRARY)
    assert caught.value.file == str(base_path.resolve())
    assert caught.value.key_path == ("clik_gains", "q_t3")
    assert caught.value.line == base.splitlines().index(
        next(line for line in base.splitlines() if line.startswith("clik_gains"))) + 1


def test_error_in_an_overriding_key_names_the_child(tmp_path: Path) -> None:
    _write(tmp_path, "base.yaml", (SCENARIO_DIR / "7.1.1.yaml").read_text())
    child = _write(tmp_path, "child.yaml", "extends: base.yaml\nname: child\ntime: {step: -0.5, duration: 1.0}\n")
    with pytest.raises(ScenarioError) as caught:
        load_scenario(child, LIBRARY)
    assert (caught.value.file, caught.value.line) == (str(child), 3)


def test_extends_cycle_is_refused(tmp_path: Path) -> None:
    a = _write(tmp_path, "a.yaml", "extends: b.yaml\n")
    _write(tmp_path, "b.yaml", "extends: a.yaml\n")
    with pytest.raises(ScenarioError, match="a cycle"):
        load_scenario(a, LIBRARY)


def test_extends_missing_base_is_reported(tmp_path: Path) -> None:
    child = _write(tmp_path, "child.yaml", "extends: nowhere.yaml\n")
    with pytest.raises(ScenarioError, match=r"child.yaml:1: extends: base scenario nowhere.yaml: cannot read the file"):
        load_scenario(child, LIBRARY)


def test_extends_takes_a_scenario_installed_with_a_package(tmp_path: Path) -> None:
    child = _write(tmp_path, "child.yaml", "extends: package://uvms_core/scenarios/7.1.1.yaml\nname: child\n"
                   "clik_gains: {q_t1: 20.0, q_t2: 20.0, q_t3: 20.0}\n")
    scenario = load_scenario(child, LIBRARY)
    assert scenario.spec.clik_gains == {"q_t1": 20.0, "q_t2": 20.0, "q_t3": 20.0}
    assert scenario.spec.time.step == 0.01 and [c.name for c in scenario.chains] == ["v1", "m1", "t"]   # the base's


def test_extends_names_a_package_url_inside_the_share_folder(tmp_path: Path) -> None:
    child = _write(tmp_path, "child.yaml", "extends: package://uvms_core/../etc/passwd\n")
    with pytest.raises(ScenarioError, match=r"child.yaml:1: extends: .*inside the package's share folder"):
        load_scenario(child, LIBRARY)
