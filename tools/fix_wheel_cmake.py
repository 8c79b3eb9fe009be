"""Point the ROS wheels' exported CMake targets at this venv's Python and numpy headers.

The ros-jazzy-* wheels are built in a manylinux container, and the CMake export files of their
Python type support name that container's include directories (``/opt/python/cp311-cp311/...``).
CMake's generate step refuses imported targets whose include directories do not exist, so every
package that generates interfaces against them fails.  This rewrites those paths, inside the venv
prefix only, to the running interpreter's include directory and numpy's.  Running it again changes
nothing.
"""
from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy

BUILD_PYTHON = r'/opt/python/cp3\d+-cp3\d+t?'
NUMPY_INCLUDE = re.compile(BUILD_PYTHON + r'/lib/python3\.\d+t?/site-packages/numpy/(?:_core|core)/include')
PYTHON_INCLUDE = re.compile(BUILD_PYTHON + r'/include/python3\.\d+t?')


def fix_file(path: Path, python_include: str, numpy_include: str) -> bool:
    """Rewrite one CMake file; return whether it changed."""
    text = path.read_text()
    fixed = PYTHON_INCLUDE.sub(python_include, NUMPY_INCLUDE.sub(numpy_include, text))
    if fixed == text:
        return False
    path.write_text(fixed)
    return True


def main() -> int:
    prefix = Path(sys.argv[1] if len(sys.argv) > 1 else sys.prefix)
    python_include = sysconfig.get_paths()['include']
    if not Path(python_include, 'Python.h').is_file():
        print(f'omnibase: no Python.h in {python_include}; install the Python development headers '
              f'(Debian/Ubuntu: apt-get install python3-dev)', file=sys.stderr)
        return 1
    numpy_include = numpy.get_include()
    changed = [p for p in sorted(prefix.glob('share/*/cmake/*.cmake'))
               if fix_file(p, python_include, numpy_include)]
    if changed:
        print(f'omnibase: pointed {len(changed)} CMake export files at {python_include}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
