"""Where a scenario is wrong: key paths, :class:`ScenarioError`, and the problems found at a key path.

A key path is the tuple of mapping keys and list indices from the document's
root to a value, e.g. ``('chains', 1, 'params')``.
"""

from __future__ import annotations

from typing import Any, Union

from pydantic_core import ErrorDetails

from uvms_core.errors import UvmsError

KeyPath = tuple[Union[str, int], ...]


class ScenarioError(UvmsError, ValueError):
    """A scenario file is malformed; says where (file, key path, line) and why."""

    def __init__(self, file: str, key_path: KeyPath, reason: str, line: int | None = None) -> None:
        self.file = file
        self.key_path = key_path
        self.reason = reason
        self.line = line
        where = f"{file}:{line}" if line is not None else file
        super().__init__(f"{where}: {format_key_path(key_path) or '<document>'}: {reason}")


def format_key_path(key_path: KeyPath) -> str:
    """``('chains', 1, 'params')`` → ``chains[1].params``."""
    text = ""
    for key in key_path:
        text += f"[{key}]" if isinstance(key, int) else (f".{key}" if text else str(key))
    return text


class _Problem(Exception):
    """One cross-reference problem at a key path (turned into a ScenarioError)."""

    def __init__(self, key_path: KeyPath, reason: str) -> None:
        super().__init__(reason)
        self.key_path = key_path
        self.reason = reason


def _pydantic_problem(error: ErrorDetails, data: Any) -> tuple[KeyPath, str]:
    """Key path (only keys that exist in the document) and reason of one pydantic error."""
    path: list[str | int] = []
    node = data
    for key in error["loc"]:
        if isinstance(node, dict) and key in node:
            node = node[key]
            path.append(key)
        elif isinstance(node, list) and isinstance(key, int) and 0 <= key < len(node):
            node = node[key]
            path.append(key)
        elif error["type"] == "missing" and key == error["loc"][-1]:
            path.append(key)
            break
        # other loc entries are union tags or validator names, not document keys
    reason = error["msg"].removeprefix("Value error, ")
    if error["type"] == "missing":
        reason = f"missing required key {error['loc'][-1]!r}"
    elif error["type"] == "extra_forbidden":
        reason = f"unknown key {error['loc'][-1]!r}"
    elif "input" in error and error["type"] not in ("model_type", "dict_type"):
        reason = f"{reason} (got {error['input']!r})"
    return tuple(path), reason
