"""Scenario files: timed segments of constant velocity, loaded and checked once (no ROS).

A scenario is a YAML mapping::

    description: Drive a 0.5 m square in odom without turning.   # optional text
    frame: odom              # optional default frame of the segments: base_link (default) or odom
    segments:                # played one after the other
      - duration: 2.0        # s, > 0
        linear: [0.25, 0.0]  # m/s, [vx, vy] in the segment's frame (default [0, 0])
        angular: 0.0         # rad/s, yaw rate (default 0)
        frame: odom          # optional, overrides the default frame for this segment

``base_link`` segments are chassis-frame velocities (what ``cmd_vel`` means by REP 105);
``odom`` segments are fixed-frame velocities qdot*, which the controller turns into wheel rates
through G(q)^T (3). A bad file gives one :class:`ScenarioError` naming the file and the entry.
"""
from __future__ import annotations

import bisect
import dataclasses
import math
import numbers
from collections.abc import Mapping
from pathlib import Path

import yaml

from omnibase_ros.contract import CHASSIS_FRAME, FIXED_FRAME

__all__ = ['Scenario', 'ScenarioError', 'Segment', 'load_scenario', 'parse_scenario', 'resolve_scenario']

_TOP_KEYS = {'description', 'frame', 'segments'}
_SEGMENT_KEYS = {'duration', 'linear', 'angular', 'frame'}
_FRAMES = (CHASSIS_FRAME, FIXED_FRAME)


class ScenarioError(ValueError):
    """A scenario file that cannot be played; the message names the file and the bad entry."""


@dataclasses.dataclass(frozen=True)
class Segment:
    """A constant velocity held for ``duration`` seconds from ``start`` (s, scenario time)."""

    start: float
    duration: float
    frame: str
    velocity: tuple[float, float, float]
    """[vx (m/s), vy (m/s), wz (rad/s)] in ``frame``."""


@dataclasses.dataclass(frozen=True)
class Scenario:
    """Segments back to back from scenario time 0."""

    name: str
    description: str
    segments: tuple[Segment, ...]

    @property
    def duration(self) -> float:
        """Total length (s)."""
        last = self.segments[-1]
        return last.start + last.duration

    @property
    def uses_fixed_frame(self) -> bool:
        """Whether a segment is given in ``odom``."""
        return any(segment.frame == FIXED_FRAME for segment in self.segments)

    def segment_at(self, t: float) -> Segment | None:
        """The segment holding at scenario time ``t`` (s): [start, start + duration); None outside."""
        if t < 0.0 or t >= self.duration:
            return None
        index = bisect.bisect_right([segment.start for segment in self.segments], t) - 1
        return self.segments[index]


def _number(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ScenarioError(f'{where}: {value!r} is not a finite number')
    return float(value)


def _frame(value: object, where: str) -> str:
    if value not in _FRAMES:
        raise ScenarioError(f"{where}: {value!r} is not one of {', '.join(_FRAMES)}")
    return str(value)


def _segment(entry: object, start: float, default_frame: str, where: str) -> Segment:
    if not isinstance(entry, Mapping):
        raise ScenarioError(f'{where}: expected a mapping with duration, linear, angular, frame; got {entry!r}')
    unknown = sorted(set(entry) - _SEGMENT_KEYS)
    if unknown:
        raise ScenarioError(f"{where}: unknown key '{unknown[0]}' (known: {', '.join(sorted(_SEGMENT_KEYS))})")
    if 'duration' not in entry:
        raise ScenarioError(f'{where}: missing duration')
    duration = _number(entry['duration'], f'{where}.duration')
    if duration <= 0.0:
        raise ScenarioError(f'{where}.duration: {duration} must be > 0 s')
    linear = entry.get('linear', [0.0, 0.0])
    if not isinstance(linear, (list, tuple)) or len(linear) != 2:
        raise ScenarioError(f'{where}.linear: {linear!r} must be [vx, vy] (m/s)')
    vx, vy = (_number(v, f'{where}.linear') for v in linear)
    wz = _number(entry.get('angular', 0.0), f'{where}.angular')
    frame = _frame(entry['frame'], f'{where}.frame') if 'frame' in entry else default_frame
    return Segment(start, duration, frame, (vx, vy, wz))


def parse_scenario(data: object, source: str) -> Scenario:
    """Check the parsed YAML ``data`` of a scenario and build it; ``source`` names it in errors."""
    if not isinstance(data, Mapping):
        raise ScenarioError(f'{source}: expected a mapping with segments, got {type(data).__name__}')
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        raise ScenarioError(f"{source}: unknown key '{unknown[0]}' (known: {', '.join(sorted(_TOP_KEYS))})")
    default_frame = _frame(data['frame'], f'{source}: frame') if 'frame' in data else CHASSIS_FRAME
    entries = data.get('segments')
    if not isinstance(entries, list) or not entries:
        raise ScenarioError(f'{source}: segments must be a non-empty list')
    segments, start = [], 0.0
    for index, entry in enumerate(entries):
        segment = _segment(entry, start, default_frame, f'{source}: segments[{index}]')
        segments.append(segment)
        start += segment.duration
    description = data.get('description', '')
    if not isinstance(description, str):
        raise ScenarioError(f'{source}: description must be text')
    return Scenario(Path(source).stem, description, tuple(segments))


def load_scenario(path: str | Path) -> Scenario:
    """Read and check a scenario file."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise ScenarioError(f'{path}: cannot read ({error.strerror})') from None
    except yaml.YAMLError as error:
        mark = getattr(error, 'problem_mark', None)
        where = f'line {mark.line + 1}, column {mark.column + 1}: ' if mark is not None else ''
        raise ScenarioError(f"{path}: not valid YAML ({where}{getattr(error, 'problem', None) or error})") from None
    return parse_scenario(data, str(path))


def resolve_scenario(spec: str, directory: Path) -> Path:
    """The file a ``scenario`` parameter names: a path, or the name of a file in ``directory``."""
    if not spec:
        raise ScenarioError('no scenario given (parameter scenario: a file or one of the shipped names)')
    path = Path(spec).expanduser()
    if path.suffix in ('.yaml', '.yml') or path.is_file():
        return path
    shipped = directory / f'{spec}.yaml'
    if shipped.is_file():
        return shipped
    names = sorted(p.stem for p in directory.glob('*.yaml'))
    raise ScenarioError(f"scenario '{spec}' is neither a file nor a shipped name ({', '.join(names) or 'none'})")
