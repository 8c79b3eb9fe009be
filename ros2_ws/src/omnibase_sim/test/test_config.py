"""config/simulator.yaml lists every declared parameter with its default, and nothing else."""
from __future__ import annotations

from pathlib import Path

import pytest

yaml = pytest.importorskip('yaml')
pytest.importorskip('rclpy')

from omnibase_sim.simulator_parameters import SIMULATOR_PARAMETERS  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'simulator.yaml'


def test_yaml_holds_every_parameter_with_its_default() -> None:
    values = yaml.safe_load(CONFIG.read_text())['/**/simulator']['ros__parameters']
    assert list(values) == [spec.name for spec in SIMULATOR_PARAMETERS]
    for spec in SIMULATOR_PARAMETERS:
        assert spec.coerce(values[spec.name]) == spec.default, spec.name


def test_every_parameter_has_a_description_and_the_physical_ones_are_read_only() -> None:
    physical = {'wheel_radius', 'base_radius', 'base_mass', 'base_inertia', 'wheel_inertia',
                'wheel_friction', 'physics_rate'}
    for spec in SIMULATOR_PARAMETERS:
        assert spec.description, spec.name
        if spec.name in physical:
            assert spec.read_only, spec.name
