"""Loading a scenario: the :class:`Scenario` model, ``extends`` merging, ``package://`` resolution,
the limits of :mod:`.limits`, and the errors of a file located at the file and line that wrote the key."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import yaml
from pydantic import ValidationError

from .checks import _check_references
from .errors import KeyPath, ScenarioError, _Problem, _pydantic_problem
from .files import PACKAGE_PREFIX, FileLimitError, read_bounded, split_package_url
from .library import ResolvedChain, _resolve_chains, default_library_dirs
from .limits import MAX_EXTENDS_DEPTH, MAX_SCENARIO_BYTES, check_limits
from .schema import ScenarioSpec
from .yaml_lines import YamlLimitError, _line_index, load_bounded


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: the file's content and its chains resolved against the library."""

    spec: ScenarioSpec
    chains: list[ResolvedChain]
    file: str

    @property
    def order(self) -> int:
        """λ, the order of the screw system: 3 planar, 6 spatial."""
        return 3 if self.spec.screw_system == "planar" else 6

    def variables(self) -> list[str]:
        """Every chain variable, in composition order (the columns of N)."""
        return [v for chain in self.chains for v in chain.spec.variables]

    def hardware_variables(self) -> list[str]:
        """The variables of the vehicles and arms (not of virtual chains), in composition order: the
        joints a plant measures and takes references for."""
        return [v for chain in self.chains if not chain.virtual for v in chain.spec.variables]

    def initial_states(self) -> dict[str, str]:
        """The initial operating state of every system."""
        return {name: system.initial_state for name, system in self.spec.systems.items()}

    def partition(self, states: Mapping[str, str]) -> tuple[list[str], dict[str, float]]:
        """Primary variables (column order) and weights when each system is in ``states[system]``.

        The scenario's ``primary`` list plus each system's state's primary variables;
        the states' weights merged (systems do not share variables).
        """
        chosen = set(self.spec.primary)
        weights: dict[str, float] = {}
        for system, state in states.items():
            spec = self.spec.systems[system].states[state]
            chosen.update(spec.primary)
            weights.update(spec.weights)
        return [v for v in self.variables() if v in chosen], weights


# Where a key path of the merged document is written: (depth of the deepest
# prefix found, file, line). The deepest match wins; a file beats its base on ties.
Locator = Callable[[KeyPath], tuple[int, str, int | None]]


def _read_text(path: Path) -> str:
    """The text of a scenario file: a regular file of at most :data:`~.limits.MAX_SCENARIO_BYTES`."""
    try:
        return read_bounded(path, MAX_SCENARIO_BYTES, "MAX_SCENARIO_BYTES")
    except FileLimitError as error:
        raise ScenarioError(str(path), (), str(error)) from None


def _deepest_line(lines: dict[KeyPath, int], key_path: KeyPath) -> tuple[int, int | None]:
    """(depth, line) of the deepest prefix of ``key_path`` present in ``lines``."""
    for end in range(len(key_path), -1, -1):
        if key_path[:end] in lines:
            return end, lines[key_path[:end]]
    return -1, None


def _deep_merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """Mappings merge key by key; lists and scalars of ``override`` replace the base's."""
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = _deep_merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def _document(text: str, file: str, ancestors: frozenset[Path]) -> tuple[dict[str, Any], Locator]:
    """The data of a scenario file with its ``extends`` chain applied, and where each key came from.

    ``extends: <path>`` (relative to the file's folder) names a base scenario;
    the file's keys are merged over the base's (:func:`_deep_merge`).
    """
    try:
        data, node = load_bounded(text)
    except YamlLimitError as error:
        line = None if error.problem_mark is None else error.problem_mark.line + 1
        raise ScenarioError(file, (), f"YAML beyond the limits: {error.problem}", line) from None
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        line = None if mark is None else mark.line + 1
        raise ScenarioError(file, (), f"not valid YAML: {error.problem or error}", line) from None
    except yaml.YAMLError as error:
        raise ScenarioError(file, (), f"not valid YAML: {error}") from None
    if not isinstance(data, dict):
        raise ScenarioError(file, (), f"a scenario is a mapping of keys, got {type(data).__name__}")
    lines = _line_index(node) if node is not None else {}

    def own(key_path: KeyPath) -> tuple[int, str, int | None]:
        depth, line = _deepest_line(lines, key_path)
        return depth, file, line

    parent = data.pop("extends", None)
    if parent is None:
        return data, own
    if not isinstance(parent, str) or not parent:
        raise ScenarioError(file, ("extends",), "extends names a scenario file path", lines.get(("extends",)))
    # A package:// parent is a scenario installed with a package; any other path is relative to this file.
    try:
        parent_path = (resolve_scenario_file(parent) if parent.startswith(PACKAGE_PREFIX)
                       else Path(file).parent / parent).resolve()
    except ScenarioError as error:
        raise ScenarioError(file, ("extends",), error.reason, lines.get(("extends",))) from None
    if parent_path in ancestors:
        raise ScenarioError(file, ("extends",), f"{parent} extends this file again (a cycle)", lines.get(("extends",)))
    if len(ancestors) >= MAX_EXTENDS_DEPTH:
        raise ScenarioError(file, ("extends",), f"{parent}: more than {MAX_EXTENDS_DEPTH} files in the extends "
                            "chain (MAX_EXTENDS_DEPTH)", lines.get(("extends",)))
    try:
        parent_text = _read_text(parent_path)
    except ScenarioError as error:
        raise ScenarioError(file, ("extends",), f"base scenario {parent}: {error.reason}",
                            lines.get(("extends",))) from None
    base, base_locate = _document(parent_text, str(parent_path), ancestors | {parent_path})

    def locate(key_path: KeyPath) -> tuple[int, str, int | None]:
        mine, inherited = own(key_path), base_locate(key_path)
        return mine if mine[0] >= inherited[0] else inherited

    return _deep_merge(base, data), locate


def parse_scenario(text: str, file: str = "<string>", library_dirs: list[Path] | None = None) -> Scenario:
    """Parse and validate scenario YAML ``text``.

    ``file`` names it in errors and anchors a relative ``extends``;
    ``library_dirs`` are searched for ``library:`` chains.
    """
    data, locate = _document(text, file, frozenset({Path(file).resolve()}))
    try:
        spec = ScenarioSpec.model_validate(data)
    except ValidationError as error:
        key_path, reason = _pydantic_problem(error.errors()[0], data)
        _, where, line = locate(key_path)
        raise ScenarioError(where, key_path, reason, line) from None
    try:
        chains = _resolve_chains(spec, library_dirs or [])
        _check_references(spec)
        check_limits(spec, chains)
    except _Problem as problem:
        _, where, line = locate(problem.key_path)
        raise ScenarioError(where, problem.key_path, problem.reason, line) from None
    return Scenario(spec, chains, file)


DEFAULT_SCENARIO = "package://uvms_core/scenarios/7.1.1.yaml"


def resolve_scenario_file(spec: str) -> Path:
    """The file a node's ``scenario`` parameter names: ``package://<package>/<path>`` under the
    package's installed share folder (``uvms_core`` installs its ``scenarios/`` and ``chains/``
    there; the path relative, without ``..``), or a path (relative to the working directory)."""
    if not spec.startswith(PACKAGE_PREFIX):
        return Path(spec)
    try:
        package, relative = split_package_url(spec)
    except FileLimitError as error:
        raise ScenarioError(spec, (), str(error)) from None
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        return Path(get_package_share_directory(package)) / relative
    except PackageNotFoundError:
        raise ScenarioError(spec, (), f"package {package!r} is not installed (source the workspace)") from None


def load_scenario(path: str | Path, library_dirs: list[Path] | None = None) -> Scenario:
    """Read and validate the scenario file at ``path`` (library: :func:`default_library_dirs`)."""
    path = Path(path)
    dirs = default_library_dirs(path) if library_dirs is None else library_dirs
    return parse_scenario(_read_text(path), str(path), dirs)
