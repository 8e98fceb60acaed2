"""Full ``ros2msg`` message definitions, built from the installed .msg files as rosbag2 stores them."""

from __future__ import annotations

import re
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from uvms_mission.bag.errors import UnknownMessageTypeError

DEFINITION_SEPARATOR = "=" * 80
PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
})
# A field line of a .msg file: type (optionally pkg/ or pkg/msg/ qualified, bounded, array) then name;
# ``constant`` is set on a constant's line. ``array`` is ``[N]`` (fixed), ``[]`` or ``[<=N]`` (sequences).
FIELD_LINE = re.compile(r"^\s*(?:(?P<package>\w+)/(?:msg/)?)?(?P<type>\w+)(?:<=\d+)?(?P<array>\[[^\]]*\])?"
                        r"\s+(?P<name>\w+)\s*(?P<constant>=)?")


def _split_type_name(type_name: str) -> tuple[str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` → (pkg, Type)."""
    parts = type_name.split("/")
    if (len(parts) == 3 and parts[1] == "msg") or len(parts) == 2:
        package, name = parts[0], parts[-1]
        if package and name:
            return package, name
    raise UnknownMessageTypeError(f"'{type_name}' is not a message type name (pkg/msg/Type)")


def _msg_text(package: str, name: str) -> str:
    """The installed ``share/<package>/msg/<name>.msg`` text."""
    try:
        share = Path(get_package_share_directory(package))
    except PackageNotFoundError:
        raise UnknownMessageTypeError(f"package '{package}' of type {package}/msg/{name} is not installed") from None
    path = share / "msg" / f"{name}.msg"
    if not path.is_file():
        raise UnknownMessageTypeError(f"no definition of {package}/msg/{name}: {path} does not exist")
    return path.read_text(encoding="utf-8")


def _nested_types(package: str, text: str) -> list[tuple[str, str]]:
    """The non-primitive field types of a .msg text, in order, as (pkg, Type)."""
    nested = []
    for line in text.splitlines():
        match = FIELD_LINE.match(line.split("#", 1)[0])
        if match is None or match["constant"]:
            continue
        field_package, field_type = match["package"], match["type"]
        if field_package is None and field_type in PRIMITIVE_TYPES:
            continue
        nested.append((field_package or package, field_type))
    return nested


def message_definition(type_name: str) -> str:
    """The full ``ros2msg`` definition of ``type_name`` as rosbag2 stores it in a schema.

    The type's .msg text, then each nested type (recursively, each once, in
    depth-first order of appearance) after a separator line of 80 ``=`` and a
    ``MSG: pkg/Type`` line. Raises :class:`UnknownMessageTypeError` when a
    definition is not installed.
    """
    root = _split_type_name(type_name)
    root_text = _msg_text(*root)
    seen = {root}
    parts = [root_text]

    def add_dependencies(package: str, text: str) -> None:
        for dependency in _nested_types(package, text):
            if dependency in seen:
                continue
            seen.add(dependency)
            dependency_text = _msg_text(*dependency)
            parts.append(f"{DEFINITION_SEPARATOR}\nMSG: {dependency[0]}/{dependency[1]}\n{dependency_text}")
            add_dependencies(dependency[0], dependency_text)

    add_dependencies(root[0], root_text)
    return "\n".join(part if part.endswith("\n") else part + "\n" for part in parts)
