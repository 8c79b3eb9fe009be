"""Scenario files: the shipped ones load and are short; bad files give one clear error."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from omnibase_control.scenario import ScenarioError, load_scenario, parse_scenario, resolve_scenario

SHIPPED = Path(__file__).resolve().parents[1] / 'config' / 'scenarios'


@pytest.mark.parametrize('name', ['square', 'strafe_spin', 'circle', 'identify'])
def test_shipped_scenarios_load_and_last_well_under_30_s(name) -> None:
    scenario = load_scenario(resolve_scenario(name, SHIPPED))
    assert scenario.name == name and scenario.description
    assert 5.0 < scenario.duration < 20.0
    assert scenario.segments[-1].velocity == (0.0, 0.0, 0.0)  # every scenario ends at rest


def test_square_closes_without_turning() -> None:
    scenario = load_scenario(SHIPPED / 'square.yaml')
    displacement = [sum(s.velocity[i] * s.duration for s in scenario.segments) for i in range(3)]
    assert displacement == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)
    assert scenario.uses_fixed_frame and all(s.velocity[2] == 0.0 for s in scenario.segments)


def test_circle_is_one_full_turn_of_radius_half_a_metre() -> None:
    moving = load_scenario(SHIPPED / 'circle.yaml').segments[0]
    vx, _, wz = moving.velocity
    assert vx / wz == pytest.approx(0.5)
    assert wz * moving.duration == pytest.approx(2.0 * math.pi, rel=1e-4)


def test_segment_lookup_is_half_open() -> None:
    scenario = parse_scenario({'segments': [{'duration': 1.0, 'linear': [0.1, 0.0]},
                                            {'duration': 2.0, 'angular': 0.5, 'frame': 'odom'}]}, 'two.yaml')
    assert scenario.segment_at(-0.1) is None
    assert scenario.segment_at(0.0).velocity == (0.1, 0.0, 0.0)
    assert scenario.segment_at(1.0).velocity == (0.0, 0.0, 0.5) and scenario.segment_at(1.0).frame == 'odom'
    assert scenario.segment_at(2.999).start == 1.0
    assert scenario.segment_at(3.0) is None and scenario.duration == 3.0


@pytest.mark.parametrize('data, words', [
    ([1, 2], 'expected a mapping'),
    ({'segments': []}, 'non-empty list'),
    ({'segments': [{'duration': 1.0}], 'speed': 2}, "unknown key 'speed'"),
    ({'segments': [{'linear': [0.1, 0.0]}]}, 'segments[0]: missing duration'),
    ({'segments': [{'duration': 1.0}, {'duration': -2.0}]}, 'segments[1].duration: -2.0 must be > 0'),
    ({'segments': [{'duration': 1.0, 'linear': [0.1]}]}, 'segments[0].linear'),
    ({'segments': [{'duration': 1.0, 'linear': [0.1, '.nan']}]}, 'not a finite number'),
    ({'segments': [{'duration': 1.0, 'angular': math.inf}]}, 'segments[0].angular'),
    ({'segments': [{'duration': 1.0, 'frame': 'map'}]}, "'map' is not one of base_link, odom"),
    ({'segments': [{'duration': 1.0, 'yaw': 1.0}]}, "unknown key 'yaw'"),
    ({'frame': 'world', 'segments': [{'duration': 1.0}]}, 'frame'),
], ids=['not-mapping', 'empty', 'unknown-top', 'no-duration', 'negative-duration', 'short-linear', 'string-number',
        'inf', 'bad-frame', 'unknown-segment-key', 'bad-default-frame'])
def test_bad_scenarios_give_one_clear_error(data, words) -> None:
    with pytest.raises(ScenarioError, match='bad.yaml') as error:
        parse_scenario(data, 'bad.yaml')
    assert words in str(error.value)


def test_unreadable_or_invalid_yaml_files(tmp_path) -> None:
    with pytest.raises(ScenarioError, match='cannot read'):
        load_scenario(tmp_path / 'missing.yaml')
    broken = tmp_path / 'broken.yaml'
    broken.write_text('segments: [duration: 1.0\n')
    with pytest.raises(ScenarioError, match='not valid YAML'):
        load_scenario(broken)


def test_resolve_by_name_or_path(tmp_path) -> None:
    own = tmp_path / 'mine.yaml'
    own.write_text('segments: [{duration: 1.0}]\n')
    assert resolve_scenario(str(own), SHIPPED) == own
    assert resolve_scenario('circle', SHIPPED) == SHIPPED / 'circle.yaml'
    with pytest.raises(ScenarioError, match='circle, identify, square, strafe_spin'):
        resolve_scenario('triangle', SHIPPED)
    with pytest.raises(ScenarioError, match='no scenario given'):
        resolve_scenario('', SHIPPED)
