"""The README shows what the code does: its parameter tables are the nodes' declarations."""
from __future__ import annotations

import importlib.util

import pytest

from ros_harness import ROOT


def _generator():
    spec = importlib.util.spec_from_file_location('parameter_tables', ROOT / 'tools' / 'parameter_tables.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_parameter_tables_match_the_declarations() -> None:
    pytest.importorskip('rclpy')
    tables = _generator()
    assert tables.current_section(tables.README.read_text()) == tables.readme_section(), \
        'README parameter tables are stale: run tools/parameter_tables.py'


def test_readme_names_the_two_commands_and_ci_runs_the_test_one() -> None:
    readme = (ROOT / 'README.md').read_text()
    assert './omnibase.sh demo' in readme and './omnibase.sh test' in readme
    ci = [line for line in (ROOT / '.ci' / 'run').read_text().splitlines()
          if line.strip() and not line.lstrip().startswith('#')]
    assert ci[-1].strip() == './omnibase.sh test'
