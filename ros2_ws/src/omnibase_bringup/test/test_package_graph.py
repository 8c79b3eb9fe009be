"""The package graph: model <- ros plumbing <- {sim, control, bag} <- bringup, every import declared."""
from __future__ import annotations

import ast
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[2]
PACKAGES = sorted(p.name for p in SOURCE.iterdir() if (p / 'package.xml').is_file() and p.name.startswith('omnibase_'))
LAYERS = {'omnibase_model': 0, 'omnibase_msgs': 0, 'omnibase_ros': 1,
          'omnibase_sim': 2, 'omnibase_control': 2, 'omnibase_bag': 2, 'omnibase_bringup': 3}
"""A package may depend on packages of lower layers only."""


def _declared(package: str) -> set[str]:
    root = ElementTree.parse(SOURCE / package / 'package.xml').getroot()
    return {element.text.strip() for tag in ('depend', 'exec_depend', 'test_depend', 'build_depend')
            for element in root.iter(tag) if element.text and element.text.startswith('omnibase_')}


def _imported(package: str) -> dict[str, str]:
    """Each omnibase package the package's Python files import, with one file that does."""
    found: dict[str, str] = {}
    for path in (SOURCE / package).rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = [alias.name for alias in node.names] if isinstance(node, ast.Import) else \
                [node.module] if isinstance(node, ast.ImportFrom) and node.module and not node.level else []
            for name in names:
                top = name.split('.')[0]
                if top.startswith('omnibase_') and top != package:
                    found.setdefault(top, str(path.relative_to(SOURCE)))
    return found


def test_every_package_has_a_layer() -> None:
    assert set(PACKAGES) == set(LAYERS)


@pytest.mark.parametrize('package', PACKAGES)
def test_imports_are_declared_and_point_down(package: str) -> None:
    declared = _declared(package)
    undeclared = {name: where for name, where in _imported(package).items() if name not in declared}
    assert not undeclared, f'{package} imports without declaring: {undeclared}'
    upward = sorted(name for name in declared if LAYERS[name] >= LAYERS[package])
    assert not upward, f'{package} depends on {upward}, which are not below it'
