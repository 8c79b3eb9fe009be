"""What ``ros2 run`` needs from an install space, checked for every package of the workspace."""
from __future__ import annotations

import ast
import os
from pathlib import Path


def declared_executables(setup_py: Path) -> list[str]:
    """Names of the console scripts that an ament_python ``setup.py`` declares."""
    names: list[str] = []
    for node in ast.walk(ast.parse(setup_py.read_text())):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    names += [elt.value.split('=')[0].strip() for elt in value.elts]
    return names


def layout_problems(install: Path, package_dir: Path) -> list[str]:
    """Everything missing for ``ros2 run`` to find this package's executables in ``install``."""
    package = package_dir.name
    prefix = install / package
    problems = []
    if not (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / package).is_file():
        problems.append(f'{package}: no ament resource index marker')
    if not (prefix / 'share' / package / 'package.xml').is_file():
        problems.append(f'{package}: no share/{package}/package.xml')
    setup_py = package_dir / 'setup.py'
    for name in declared_executables(setup_py) if setup_py.is_file() else []:
        exe = prefix / 'lib' / package / name
        if not (exe.is_file() and os.access(exe, os.X_OK)):
            problems.append(f'{package}: executable lib/{package}/{name} missing or not executable')
    return problems
