#!/usr/bin/env python3
"""Point the ROS wheels' exported CMake targets at this venv's Python and numpy headers.

The `ros-jazzy-*` wheels were built on a machine whose Python lives in
`/opt/python/cp311-cp311`; their `share/*/cmake/*Export.cmake` files name that
machine's include folders in INTERFACE_INCLUDE_DIRECTORIES, so CMake's generate
step fails for any interface package that depends on them. This rewrites those
paths, in the environment only, to the local interpreter's include folder and the
installed numpy's include folder. Idempotent; prints how many files it changed.

Usage: python fix_wheel_cmake_paths.py   (run with the venv's python)
"""

import pathlib
import re
import sys
import sysconfig

import numpy


def main() -> int:
    prefix = pathlib.Path(sys.prefix)
    py_include = sysconfig.get_paths()["include"]
    np_include = numpy.get_include()
    for needed in (py_include, np_include):
        if not pathlib.Path(needed).is_dir():
            print(f"error: include folder {needed} does not exist", file=sys.stderr)
            return 1
    # Order matters: the numpy path also starts with the foreign prefix.
    rules = [
        (re.compile(r"/opt/python/[^;\"]*?/site-packages/numpy/[^;\"]*include"), np_include),
        (re.compile(r"/opt/python/[^;\"]*?/include/python3\.[0-9]+"), py_include),
    ]
    changed = 0
    leftovers = []
    for path in sorted(prefix.glob("share/*/cmake/*Export.cmake")):
        text = path.read_text(encoding="utf-8")
        new = text
        for pattern, replacement in rules:
            new = pattern.sub(lambda _m, r=replacement: r, new)
        if new != text:
            path.write_text(new, encoding="utf-8")
            changed += 1
        if "/opt/python/" in new:
            leftovers.append(str(path))
    print(f"fixed foreign include paths in {changed} CMake export file(s)")
    if leftovers:
        print("error: paths under /opt/python remain in:", *leftovers, sep="\n  ", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
