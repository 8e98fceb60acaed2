"""Where a bridge parameter was set: the file and line of a ``--params-file``, or ``-p`` on the command line.

A :class:`BridgeConfigError` names that place (:meth:`ParameterSource.error`),
so a wrong value is reported where it was written.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import yaml

from uvms_core.errors import UvmsError

NODE_NAME = "uvms_bridge"


class BridgeConfigError(UvmsError, ValueError):
    """A bridge parameter is missing or wrong: says where (file, line), which parameter and why."""

    def __init__(self, where: str, key: str, reason: str, line: int | None = None) -> None:
        self.file, self.key, self.reason, self.line = where, key, reason, line
        location = f"{where}:{line}" if line is not None else where
        super().__init__(f"{location}: {key or '<parameters>'}: {reason}")


# --------------------------------------------------------------------------- in parameter files


@dataclass(frozen=True)
class ParamsFile:
    """The parameters a ``--params-file`` sets for this node: dotted name → value and line."""

    path: str
    values: dict[str, Any]
    lines: dict[str, int]


def _flatten(node: yaml.Node, prefix: str, values: dict[str, Any], lines: dict[str, int],
             loader: yaml.SafeLoader) -> None:
    for key_node, value_node in node.value:
        name = f"{prefix}.{key_node.value}" if prefix else str(key_node.value)
        lines[name] = key_node.start_mark.line + 1
        if isinstance(value_node, yaml.MappingNode):
            _flatten(value_node, name, values, lines, loader)
        else:
            values[name] = loader.construct_object(value_node, deep=True)


def _node_section_matches(key: str, node_name: str) -> bool:
    return key in ("/**", "**") or key.strip("/").split("/")[-1] == node_name


def read_params_file(path: str | Path, node_name: str = NODE_NAME) -> ParamsFile:
    """Read the ``ros__parameters`` of ``node_name`` (or ``/**``) from a ROS 2 parameter file (safe YAML)."""
    text = Path(path).read_text(encoding="utf-8")
    loader = yaml.SafeLoader(text)
    try:
        root = loader.get_single_node()
    except yaml.YAMLError as error:
        raise BridgeConfigError(str(path), "", f"not valid YAML: {error}") from None
    finally:
        loader.dispose()
    values: dict[str, Any] = {}
    lines: dict[str, int] = {}
    try:
        _sections(root, node_name, values, lines)
    except yaml.YAMLError as error:
        raise BridgeConfigError(str(path), "", f"not valid YAML: {error}") from None
    return ParamsFile(str(path), values, lines)


def _sections(root: yaml.Node | None, node_name: str, values: dict[str, Any], lines: dict[str, int]) -> None:
    if isinstance(root, yaml.MappingNode):
        for key_node, section in root.value:
            if not (_node_section_matches(str(key_node.value), node_name) and isinstance(section, yaml.MappingNode)):
                continue
            for inner_key, params in section.value:
                if inner_key.value == "ros__parameters" and isinstance(params, yaml.MappingNode):
                    _flatten(params, "", values, lines, yaml.SafeLoader(""))


class ParameterSource:
    """Locates a parameter in the parameter files it was read from (the last file setting it wins)."""

    def __init__(self, files: Sequence[ParamsFile] = (), fallback: str = "parameters of uvms_bridge") -> None:
        self.files = list(files)
        self.fallback = fallback

    def locate(self, key: str) -> tuple[str, int | None]:
        """File and line that set ``key``, else of its closest parent; else the last file (or ``fallback``)."""
        candidate = key
        while candidate:
            for params in reversed(self.files):
                if candidate in params.lines:
                    return params.path, params.lines[candidate]
            candidate = candidate.rpartition(".")[0]
        return (self.files[-1].path, None) if self.files else (self.fallback, None)

    def error(self, key: str, reason: str) -> BridgeConfigError:
        """A :class:`BridgeConfigError` for ``key``, located."""
        where, line = self.locate(key)
        return BridgeConfigError(where, key, reason, line)


# --------------------------------------------------------------------------- set on the command line


def parameter_sources(argv: Sequence[str]) -> tuple[list[str], set[str]]:
    """The ``--params-file`` paths and ``-p`` parameter names of a ROS command line, in order."""
    files, cli, ros_args = [], set(), False
    tokens = list(argv)
    for i, token in enumerate(tokens):
        if token == "--ros-args":
            ros_args = True
        elif token == "--":
            ros_args = False
        elif ros_args and token == "--params-file" and i + 1 < len(tokens):
            files.append(tokens[i + 1])
        elif ros_args and token in ("-p", "--param") and i + 1 < len(tokens):
            cli.add(tokens[i + 1].split(":=")[0].split(":")[-1])
    return files, cli


class CommandLineSource(ParameterSource):
    """A :class:`ParameterSource` that knows which parameters ``-p`` set (those win over files)."""

    def __init__(self, files: list, cli: set[str]) -> None:
        super().__init__(files)
        self.cli = cli

    def locate(self, key: str) -> tuple[str, int | None]:
        """``command line (-p key:=...)`` for a ``-p`` parameter, else the file and line."""
        if key in self.cli:
            return f"command line (-p {key}:=...)", None
        return super().locate(key)
