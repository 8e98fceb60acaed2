"""Property-based tests of the scenario loader (hypothesis): random mutations of valid scenarios.

Every shipped scenario is a valid mapping; a random mutation at a random key
path (a wrong type, NaN or infinity, a negative number, a random string, a
deleted key or list item, an unknown key, an emptied list or mapping) or a
random edit of the YAML text either still loads or raises the documented
:class:`ScenarioError`, which names the file, a key path into the document
and a reason; nothing else ever escapes (no pydantic ``ValidationError``,
``KeyError``, ``TypeError``, YAML error...). A mutated scenario that loads is
also built (:func:`build_scene`), which may only fail with a
:class:`ScenarioError` too.

Examples are derandomised (fixed by the test source), so a CI run is the same
every time.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from uvms_core.scenario import ScenarioError, format_key_path, parse_scenario
from uvms_core.scene_builder import build_scene

PACKAGE = Path(__file__).resolve().parents[1]  # ros2_ws/src/uvms_core
SCENARIOS = PACKAGE / "scenarios"
LIBRARY = [PACKAGE / "chains"]
# A planar and a spatial scenario with events, faults, obstacles, joins and URDF-free chains between them.
BASES = ["7.1.1.yaml", "7.1.1-obstacle.yaml", "7.1.3.yaml", "7.2.1.yaml", "7.3.1-join.yaml", "3d-dual-arm.yaml"]
EXAMPLES = 300
PROFILE = settings(max_examples=EXAMPLES, derandomize=True, deadline=None, database=None,
                   suppress_health_check=[HealthCheck.too_slow])

_documents: dict[str, dict[str, Any]] = {}


def _document(name: str) -> dict[str, Any]:
    if name not in _documents:
        _documents[name] = yaml.safe_load((SCENARIOS / name).read_text())
    return copy.deepcopy(_documents[name])


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path of a YAML tree (mappings and lists), the root excluded."""
    out = []
    if isinstance(node, dict):
        for key, value in node.items():
            out.append((*prefix, key))
            out += _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out.append((*prefix, i))
            out += _paths(value, (*prefix, i))
    return out


def _containers(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Key paths of every mapping of the tree, the root included."""
    out = [prefix] if isinstance(node, dict) else []
    if isinstance(node, dict):
        for key, value in node.items():
            out += _containers(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out += _containers(value, (*prefix, i))
    return out


def _at(node: Any, path: tuple) -> Any:
    for key in path:
        node = node[key]
    return node


scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=20), st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 0.0, -0.01, 1e308, "", "world",
                                           "q_v1", "v1", "package://nowhere/x.yaml", "../../etc/passwd"]))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.text(max_size=8), inner, max_size=3)),
                      max_leaves=8)


@st.composite
def mutated_documents(draw) -> tuple[str, dict[str, Any], str]:
    """(base file, mutated mapping, what was done) — one to three mutations of a shipped scenario."""
    name = draw(st.sampled_from(BASES))
    data = _document(name)
    done = []
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        kind = draw(st.sampled_from(["replace", "non-finite", "negate", "string", "delete", "unknown key",
                                     "empty", "wrap in list"]))
        if kind == "unknown key":
            where = draw(st.sampled_from(_containers(data)))
            key = draw(st.text(min_size=1, max_size=10))
            _at(data, where)[key] = draw(values)
            done.append(f"{kind} {format_key_path(where)}.{key!r}")
            continue
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _at(data, path[:-1]), path[-1]
        old = parent[key]
        if kind == "replace":
            parent[key] = draw(values)
        elif kind == "non-finite":
            parent[key] = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        elif kind == "negate":
            parent[key] = -old if isinstance(old, (int, float)) and not isinstance(old, bool) else -1.0
        elif kind == "string":
            parent[key] = draw(st.text(max_size=30))
        elif kind == "delete":
            del parent[key]
        elif kind == "empty":
            parent[key] = {} if isinstance(old, dict) else [] if isinstance(old, list) else None
        else:
            parent[key] = [old]
        done.append(f"{kind} {format_key_path(path)}")
    return name, data, "; ".join(done)


def _check_error(error: ScenarioError, file: str) -> None:
    """The documented shape of a loader error: file, key path (tuple of keys and indices), reason."""
    assert isinstance(error.key_path, tuple) and all(isinstance(k, (str, int)) for k in error.key_path)
    assert error.reason and isinstance(error.reason, str)
    message = str(error)
    assert message.startswith(error.file), message
    assert error.file == file or error.file.startswith(str(SCENARIOS)), message  # the file or a base it extends
    assert (format_key_path(error.key_path) or "<document>") in message, message


def _load(text: str, name: str):
    file = str(SCENARIOS / f"mutated-{name}")  # a relative `extends` or `urdf` resolves beside the shipped ones
    return parse_scenario(text, file, LIBRARY), file


@pytest.mark.parametrize("name", BASES)
def test_every_base_scenario_loads_and_builds(name: str) -> None:
    scenario, _ = _load(yaml.safe_dump(_document(name)), name)
    assert build_scene(scenario).variables


def _load_and_build(text: str, name: str) -> tuple[str, ScenarioError | None]:
    """Load ``text`` and build its scene: ``(outcome, error)``, the error (checked: file, key path,
    reason) of the step that refused it, if any; any other exception fails the test."""
    try:
        scenario, file = _load(text, name)
    except ScenarioError as error:
        _check_error(error, str(SCENARIOS / f"mutated-{name}"))
        return "refused", error
    try:
        build_scene(scenario)
    except ScenarioError as error:
        _check_error(error, file)
        return "loaded, build refused", error
    return "loaded and built", None


@PROFILE
@given(mutated_documents())
def test_a_mutated_scenario_loads_or_raises_scenario_error_with_a_key_path(case) -> None:
    name, data, done = case
    outcome, error = _load_and_build(yaml.safe_dump(data, allow_unicode=True), name)
    if outcome == "refused":
        # A mutation inside the document is reported at a key of the document, not at its root.
        assert error.key_path, (done, str(error))
    event(outcome)


@PROFILE
@given(st.sampled_from(BASES), st.data())
def test_a_randomly_edited_scenario_text_loads_or_raises_scenario_error(name, data) -> None:
    text = (SCENARIOS / name).read_text()
    for _ in range(data.draw(st.integers(1, 3))):
        start = data.draw(st.integers(0, len(text)))
        end = data.draw(st.integers(start, min(len(text), start + 20)))
        text = text[:start] + data.draw(st.text(max_size=12)) + text[end:]
    event(_load_and_build(text, name)[0])


@PROFILE
@given(st.sampled_from(["step", "duration"]), st.one_of(
    st.floats(max_value=0.0), st.sampled_from([math.nan, math.inf, -math.inf]), st.text(max_size=5), st.none()))
def test_a_bad_step_or_duration_is_refused_at_its_key(key, value) -> None:
    data = _document("7.1.1.yaml")
    data["time"][key] = value
    with pytest.raises(ScenarioError) as caught:
        _load(yaml.safe_dump(data), "7.1.1.yaml")
    assert caught.value.key_path == ("time", key), str(caught.value)
    assert caught.value.line is not None


@PROFILE
@given(st.sampled_from([b for b in BASES if "extends" not in _document(b)]), st.data())
def test_a_missing_required_key_is_named(name, data) -> None:
    """A scenario that extends another inherits the keys it lacks: those bases are left out here."""
    document = _document(name)
    key = data.draw(st.sampled_from([k for k in ("version", "name", "screw_system", "time", "chains", "systems")
                                     if k in document]))
    del document[key]
    with pytest.raises(ScenarioError) as caught:
        _load(yaml.safe_dump(document), name)
    assert caught.value.key_path == (key,) and f"missing required key {key!r}" in caught.value.reason
