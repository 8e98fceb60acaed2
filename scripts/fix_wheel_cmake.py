"""Point the ROS wheels' CMake export files at this virtual environment.

The ``ros-jazzy-*`` wheels on PyPI were built in a manylinux container whose
Python lived in ``/opt/python/cp311-cp311``. Their ``*Export.cmake`` files
keep that builder's Python include directory and numpy include directory in
``INTERFACE_INCLUDE_DIRECTORIES``; CMake refuses imported targets with
non-existent include paths, so ``rosidl_generate_interfaces`` fails until the
paths name this interpreter's own directories. The rewrite is idempotent.

Usage: ``python scripts/fix_wheel_cmake.py`` with the venv's interpreter.
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

import numpy

WHEEL_BUILDER_PYTHON_INCLUDE = "/opt/python/cp311-cp311/include/python3.11"
WHEEL_BUILDER_NUMPY_INCLUDE = (
    "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"
)


def replacements() -> dict[str, str]:
    """Map each wheel-builder path to the matching path of this interpreter."""
    python_include = Path(sysconfig.get_paths()["include"])
    numpy_include = Path(numpy.get_include())
    for needed in (python_include / "Python.h", numpy_include / "numpy"):
        if not needed.exists():
            raise SystemExit(f"fix_wheel_cmake: {needed} is missing; install the Python headers")
    # The numpy path is replaced first: it does not contain the include path,
    # but ordering keeps the rewrite independent of that detail.
    return {
        WHEEL_BUILDER_NUMPY_INCLUDE: str(numpy_include),
        WHEEL_BUILDER_PYTHON_INCLUDE: str(python_include),
    }


def rewrite(prefix: Path) -> tuple[int, int]:
    """Rewrite every CMake file under ``prefix/share``; return (scanned, changed)."""
    mapping = replacements()
    scanned = changed = 0
    for cmake_file in sorted((prefix / "share").glob("*/cmake/*.cmake")):
        scanned += 1
        text = cmake_file.read_text(encoding="utf-8")
        new_text = text
        for old, new in mapping.items():
            new_text = new_text.replace(old, new)
        if new_text != text:
            cmake_file.write_text(new_text, encoding="utf-8")
            changed += 1
    return scanned, changed


def main() -> int:
    """Rewrite the CMake files under ``sys.prefix``; 1 if wheel-builder paths remain, else 0."""
    prefix = Path(sys.prefix)
    scanned, changed = rewrite(prefix)
    leftover = [
        str(path)
        for path in (prefix / "share").glob("*/cmake/*.cmake")
        if "/opt/python/cp311-cp311" in path.read_text(encoding="utf-8")
    ]
    if leftover:
        print("fix_wheel_cmake: wheel-builder paths remain in:", *leftover, sep="\n  ", file=sys.stderr)
        return 1
    print(f"fix_wheel_cmake: {changed} of {scanned} CMake files rewritten under {prefix}/share")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
