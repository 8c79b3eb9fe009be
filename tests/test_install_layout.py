"""Every executable the packages declare is where ``ros2 run`` looks for it."""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from install_layout import declared_executables, layout_problems
from ros_harness import INSTALL, ROOT

PACKAGES = sorted(p for p in (ROOT / 'ros2_ws' / 'src').iterdir() if (p / 'package.xml').is_file())


@pytest.mark.parametrize('package_dir', PACKAGES, ids=[p.name for p in PACKAGES])
def test_install_space_has_what_ros2_run_needs(package_dir: Path) -> None:
    assert layout_problems(INSTALL, package_dir) == []


def test_the_node_packages_declare_their_executables() -> None:
    declared = {p.name: declared_executables(p / 'setup.py') for p in PACKAGES if (p / 'setup.py').is_file()}
    assert {'simulator'} <= set(declared['omnibase_sim'])
    assert {'controller', 'scenario_player'} <= set(declared['omnibase_control'])
    assert {'recorder', 'replay', 'analyze'} <= set(declared['omnibase_bag'])
    assert {'demo', 'suite'} <= set(declared['omnibase_bringup'])


def test_a_missing_executable_is_reported(tmp_path: Path) -> None:
    package_dir = ROOT / 'ros2_ws' / 'src' / 'omnibase_sim'
    copy = tmp_path / 'install'
    shutil.copytree(INSTALL / 'omnibase_sim', copy / 'omnibase_sim', symlinks=True)
    assert layout_problems(copy, package_dir) == []
    (copy / 'omnibase_sim' / 'lib' / 'omnibase_sim' / 'simulator').unlink()
    (copy / 'omnibase_sim' / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'omnibase_sim').unlink()
    problems = layout_problems(copy, package_dir)
    assert any('lib/omnibase_sim/simulator' in p for p in problems)
    assert any('resource index' in p for p in problems)
