"""Files a scenario names, read within limits: regular files only, bounded sizes, ``package://``
paths confined to the package's share folder, URDF joints counted before any model is built.

The functions raise :class:`FileLimitError` (a ``ValueError``) with the reason only; the caller
names the file and key (:class:`~.errors.ScenarioError`).
"""

from __future__ import annotations

import os
import re
import stat
import xml.etree.ElementTree as ElementTree
from pathlib import Path, PurePosixPath

from .limits import MAX_URDF_BYTES, MAX_URDF_JOINTS

PACKAGE_PREFIX = "package://"
_PACKAGE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_FILE_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
               (stat.S_ISFIFO, "a pipe"), (stat.S_ISSOCK, "a socket"))


class FileLimitError(ValueError):
    """A file cannot be read within the limits (the message says why)."""


def read_bounded(path: Path, limit: int, limit_name: str) -> str:
    """The UTF-8 text of the regular file at ``path``, at most ``limit`` bytes (``limit_name`` is its
    constant, named in the error). The file is opened without blocking (a pipe), checked on the open
    descriptor, and read at most one byte past the limit."""
    try:
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as error:
        raise FileLimitError(f"cannot read the file: {error.strerror}") from None
    status = os.fstat(descriptor)
    if not stat.S_ISREG(status.st_mode):
        os.close(descriptor)
        kind = next((name for test, name in _FILE_KINDS if test(status.st_mode)), "not a file")
        raise FileLimitError(f"not a regular file ({kind})")
    with os.fdopen(descriptor, "rb") as file:
        if status.st_size > limit:
            raise FileLimitError(f"{status.st_size} bytes, beyond the limit of {limit} bytes ({limit_name})")
        data = file.read(limit + 1)
    if len(data) > limit:
        raise FileLimitError(f"more than {limit} bytes, beyond the limit ({limit_name})")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise FileLimitError(f"not UTF-8 text: {error.reason} at byte {error.start}") from None


def split_package_url(url: str) -> tuple[str, str]:
    """``package://<package>/<path>`` → ``(package, path)``; the path must stay inside the package's
    share folder: relative, without ``..``."""
    package, _, relative = url[len(PACKAGE_PREFIX):].partition("/")
    if not _PACKAGE_NAME.match(package):
        raise FileLimitError(f"{url}: {package!r} is not a package name")
    parts = PurePosixPath(relative).parts
    if not relative or relative.startswith("/") or ".." in parts:
        raise FileLimitError(f"{url}: a package:// path names a file inside the package's share folder "
                             "(relative, without '..')")
    return package, relative


def check_urdf(path: Path) -> None:
    """The URDF at ``path`` within :data:`MAX_URDF_BYTES` and :data:`MAX_URDF_JOINTS`, counted on its
    XML (``<joint>`` children of ``<robot>``) before Pinocchio reads it."""
    text = read_bounded(path, MAX_URDF_BYTES, "MAX_URDF_BYTES")
    try:
        root = ElementTree.fromstring(text)  # expat refuses entity expansion bombs
    except ElementTree.ParseError as error:
        raise FileLimitError(f"not valid XML: {error}") from None
    joints = len(root.findall("joint"))
    if joints > MAX_URDF_JOINTS:
        raise FileLimitError(f"{joints} joints, beyond the limit of {MAX_URDF_JOINTS} (MAX_URDF_JOINTS)")

