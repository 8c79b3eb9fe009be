"""What machine and libraries a process runs on: recorded into each bag, printed when a replay differs.

The values are the ones that decide floating-point results elsewhere (omnibase's recorded path
does not depend on them, and a replay that differs names both platforms so that one can see
why): the CPU model and its flags, the architecture, the OS and C library, Python, numpy with the
SIMD targets it dispatches to, the OpenBLAS core type and build numpy loaded, and the environment
variables that force other kernels (``OPENBLAS_CORETYPE``, ``NPY_DISABLE_CPU_FEATURES``, ...).  Read from
``/proc/cpuinfo`` and from the loaded OpenBLAS library itself (``openblas_get_corename``);
a value that cannot be read is ``unknown``.
"""
from __future__ import annotations

import ctypes
import os
import platform
import sys
from collections.abc import Mapping
from pathlib import Path

__all__ = ['PLATFORM_RECORD', 'describe_platform', 'platform_line']

PLATFORM_RECORD = 'omnibase_platform'
"""Name of the MCAP metadata record (and prefix of metadata.yaml's ``custom_data`` keys) that holds it."""

_UNKNOWN = 'unknown'
_SETTINGS = ('OPENBLAS_CORETYPE', 'NPY_DISABLE_CPU_FEATURES', 'NPY_ENABLE_CPU_FEATURES', 'GLIBC_TUNABLES')
"""Environment variables that change which kernels the libraries pick."""
_OPENBLAS_SYMBOLS = ('corename', 'config')
_OPENBLAS_PREFIXES = ('scipy_openblas_get_{}64_', 'openblas_get_{}64_', 'openblas_get_{}', 'scipy_openblas_get_{}')


def _cpuinfo() -> dict[str, str]:
    """The first processor's entries of /proc/cpuinfo (empty elsewhere)."""
    try:
        text = Path('/proc/cpuinfo').read_text()
    except OSError:
        return {}
    entries: dict[str, str] = {}
    for line in text.split('\n\n', 1)[0].splitlines():
        key, _, value = line.partition(':')
        entries.setdefault(key.strip(), value.strip())
    return entries


def _openblas() -> tuple[str, str]:
    """(core type, build configuration) of the OpenBLAS library numpy loaded in this process."""
    import numpy  # noqa: F401  (loads the BLAS library)
    try:
        maps = Path('/proc/self/maps').read_text()
    except OSError:
        return _UNKNOWN, _UNKNOWN
    paths = sorted({line.split()[-1] for line in maps.splitlines() if 'openblas' in line.lower() and '/' in line})
    for path in paths:
        try:
            library = ctypes.CDLL(path)
        except OSError:
            continue
        found = []
        for symbol in _OPENBLAS_SYMBOLS:
            function = next((getattr(library, prefix.format(symbol)) for prefix in _OPENBLAS_PREFIXES
                             if hasattr(library, prefix.format(symbol))), None)
            if function is None:
                break
            function.restype = ctypes.c_char_p
            found.append(function().decode(errors='replace').strip())
        if len(found) == len(_OPENBLAS_SYMBOLS):
            return found[0], found[1]
    return _UNKNOWN, _UNKNOWN


def _numpy_dispatch() -> str:
    """numpy's version and the SIMD targets it can dispatch to on this CPU."""
    import numpy
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__  # numpy 2
    except ImportError:
        try:
            from numpy.core._multiarray_umath import __cpu_dispatch__, __cpu_features__  # numpy 1
        except ImportError:
            return numpy.__version__
    used = [target for target in __cpu_dispatch__ if __cpu_features__.get(target)]
    return f"{numpy.__version__} (dispatch: {' '.join(used) or 'baseline only'})"


def describe_platform() -> dict[str, str]:
    """The platform of this process, as text values (see the module docstring)."""
    cpu = _cpuinfo()
    core, config = _openblas()
    libc = ' '.join(part for part in platform.libc_ver() if part) or _UNKNOWN
    return {
        'cpu': cpu.get('model name') or platform.processor() or _UNKNOWN,
        'cpu_flags': cpu.get('flags') or cpu.get('Features') or _UNKNOWN,
        'machine': platform.machine() or _UNKNOWN,
        'os': platform.platform(),
        'libc': libc,
        'python': sys.version.split()[0],
        'numpy': _numpy_dispatch(),
        'openblas_core': core,
        'openblas': config,
        'settings': ' '.join(f'{name}={os.environ[name]!r}' for name in _SETTINGS if name in os.environ) or 'none',
    }


def platform_line(description: Mapping[str, str]) -> str:
    """One line of a platform description, without the flags (a failure message shows two)."""
    return '; '.join(f'{key} {value}' for key, value in description.items() if key != 'cpu_flags')
