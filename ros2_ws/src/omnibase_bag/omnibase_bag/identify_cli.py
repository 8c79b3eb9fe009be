"""``ros2 run omnibase_bag identify BAG``: m_b, I_b, J_r and b of a base from a recorded run.

Reads ``odom`` (pose and chassis twist), ``joint_states`` (wheel angles and rates, and the applied
torques as efforts; without efforts the torques of ``wheel_torque_cmd``, each held from its stamp
to the next sample), estimates the parameters with :func:`omnibase_bag.identify.identify`, and
re-simulates the recorded torques with the estimates (:func:`omnibase_bag.identify.resimulate`) to
show the fit.  r and L come from the bag's ``run_parameters.yaml`` when it has one (with the
simulator's true parameters, which the table then compares), else from ``--wheel-radius`` and
``--base-radius``.  ``--json`` prints the result for machines; ``--params-file OUT.yaml`` writes a
parameter file the simulator takes with ``--ros-args --params-file``.  A bag that cannot identify
the base ends the command with one line and exit status 1.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import yaml
from omnibase_model import BaseParameters
from omnibase_model.exceptions import ParameterError
from omnibase_model.kinematics import chassis_to_wheel_rates, wheel_rates_to_chassis

from .errors import BagError
from .identify import PARAMETER_NAMES, Estimate, IdentificationError, MotionRecord, identify, resimulate
from .reader import BagReader
from .run_parameters import RUN_PARAMETERS_FILE, read_run_parameters
from .series import RunSeries, read_series

__all__ = ['Fit', 'IdentificationResult', 'format_summary', 'format_table', 'identify_bag', 'main',
           'parameter_file_text']

DEFAULT_WINDOW = 0.2
"""s: momentum-balance window."""
DEFAULT_SUBSTEPS = 10
"""Integrator steps per sample interval in the re-simulation when the bag does not give the simulator's rates."""
ABSURD = 1e6
"""Recorded magnitudes above this (m, m/s, rad, rad/s, N m) are refused as corrupt."""
MAX_GEOMETRY = 100.0
"""m: r and L above this are refused (no wheeled base is that large; the arithmetic would be meaningless)."""
_SYMBOLS = {'base_mass': ('m_b', 'kg'), 'base_inertia': ('I_b', 'kg m^2'), 'wheel_inertia': ('J_r', 'kg m^2'),
            'wheel_friction': ('b', 'N m s/rad')}


class Fit(NamedTuple):
    """Recorded chassis twist against the open-loop re-simulation with the estimates."""

    rms: tuple[float, float, float]
    """RMS of the twist difference, vx, vy, wz (m/s, m/s, rad/s)."""
    percent: tuple[float, float, float]
    """100 (1 - |recorded - simulated| / |recorded - mean|) per component."""
    max_position_error: float
    """Largest distance between recorded and re-simulated position (m)."""


@dataclasses.dataclass(frozen=True)
class IdentificationResult:
    """What ``identify`` found in one bag."""

    bag: str
    wheel_radius: float
    base_radius: float
    torque_source: str
    duration: float
    estimate: Estimate
    true_values: dict[str, float] | None
    """The simulator's parameters from run_parameters.yaml, or None."""
    identified: BaseParameters | None
    """The estimates as model parameters (b clipped at 0); None when m_b, I_b or J_r came out <= 0."""
    fit: Fit | None

    def relative_errors(self) -> dict[str, float | None]:
        """(estimate - true) / true per parameter; None where the true value is 0 or unknown."""
        truth = self.true_values or {}
        return {name: (value - truth[name]) / truth[name] if truth.get(name) else None
                for name, value in zip(PARAMETER_NAMES, self.estimate.values.tolist())}


def _check_values(name: str, values: np.ndarray, t: np.ndarray) -> None:
    bad = ~np.isfinite(values) | (np.abs(values) > ABSURD)
    if bad.any():
        row = int(np.argwhere(bad)[0][0])
        raise IdentificationError(f'{name} is {float(values[bad][0])!r} at t = {t[row]:.3f} s (not finite or above '
                                  f'{ABSURD:g}); the recording is corrupt there')


def _interpolate(t: np.ndarray, t_samples: np.ndarray, values: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(t, t_samples, column) for column in values.T])


def motion_record(run: RunSeries, wheel_radius: float, base_radius: float) -> tuple[MotionRecord, str]:
    """The samples of ``run`` at the joint_states stamps inside the odometry's span, and where the torques came from.

    The torque over (t_{k-1}, t_k] is the effort stamped t_k, or else the newest wheel_torque_cmd
    stamped at or before t_{k-1}.  When the odometry has other stamps than the joint states (another
    node's clock or rate), the twist comes from the wheel rates, eta = E^-1 Omega_r (2), the yaw
    from the wheel angles, phi = phi_0 + r/(3L) sum(theta_r - theta_r0) (third row of E^-1), and
    x, y by linear interpolation of the odometry.
    """
    odom, joints, commands = run.get('odom'), run.get('joint_states'), run.get('wheel_torque_cmd')
    if odom is None or joints is None:
        raise IdentificationError('the bag needs odom and joint_states (found: '
                                  f"{', '.join(sorted(run.series)) or 'none'})")
    geometry = BaseParameters(wheel_radius=wheel_radius, base_radius=base_radius)
    inside = (joints.stamp_ns >= odom.stamp_ns.min()) & (joints.stamp_ns <= odom.stamp_ns.max())
    stamps = joints.stamp_ns[inside]
    t = (stamps - stamps[0]) * 1e-9 if len(stamps) else np.zeros(0)
    angles = joints['position'][inside] if 'position' in joints.values else None
    rates = joints['velocity'][inside] if 'velocity' in joints.values else None
    pose = np.column_stack([odom['position'], np.unwrap(odom['yaw'])])
    twist = odom['twist']
    row = {int(stamp): k for k, stamp in enumerate(odom.stamp_ns)}
    if all(int(stamp) in row for stamp in stamps):
        rows = [row[int(stamp)] for stamp in stamps]
        pose, twist = pose[rows], twist[rows]
    else:
        t_odom = (odom.stamp_ns - stamps[0]) * 1e-9
        pose, twist = _interpolate(t, t_odom, pose), _interpolate(t, t_odom, twist)
        if rates is not None:
            twist = wheel_rates_to_chassis(geometry, rates)  # (2), one row per sample
        if angles is not None:
            pose[:, 2] = pose[0, 2] + wheel_radius / (3.0 * base_radius) * (angles - angles[0]).sum(axis=1)
    if rates is None:
        rates = chassis_to_wheel_rates(geometry, twist)  # Omega_r = E eta (1)
    if 'effort' in joints.values:
        torque, source = joints['effort'][inside], 'joint_states effort'
    elif commands is not None:
        held = np.searchsorted(commands.stamp_ns, stamps[:-1], side='right') - 1  # newest at or before t_{k-1}
        torque = np.vstack([np.zeros((1, 3)), np.where((held >= 0)[:, None], commands['torque'][held], 0.0)])
        source = 'wheel_torque_cmd'
    else:
        raise IdentificationError('no torque: joint_states has no efforts and the bag has no wheel_torque_cmd')
    for name, values in (('odom pose', pose), ('odom twist', twist), (source, torque), ('joint_states velocity', rates),
                         *((('joint_states position', angles),) if angles is not None else ())):
        _check_values(name, values, t)
    return MotionRecord(t, pose, twist, rates, angles, torque), source


def _recorded_parameters(bag_path: Path) -> dict[str, Any]:
    """The simulator's (else the controller's) parameters from run_parameters.yaml; {} without one."""
    directory = bag_path if bag_path.is_dir() else bag_path.parent
    if not (directory / RUN_PARAMETERS_FILE).is_file():
        return {}
    nodes = read_run_parameters(directory)
    return dict(nodes.get('simulator') or nodes.get('controller') or {})


def _fit(record: MotionRecord, params: BaseParameters, substeps: int) -> Fit:
    simulated = resimulate(record, params, substeps)
    difference = simulated.twist - record.twist
    spread = np.linalg.norm(record.twist - record.twist.mean(axis=0), axis=0)
    percent = 100.0 * (1.0 - np.linalg.norm(difference, axis=0) / np.where(spread > 0.0, spread, math.inf))
    position = np.hypot(*(simulated.pose[:, :2] - record.pose[:, :2]).T)
    return Fit(tuple(np.sqrt(np.mean(difference**2, axis=0)).tolist()), tuple(percent.tolist()),
               float(position.max()))


def identify_bag(path: str | Path, *, wheel_radius: float | None = None, base_radius: float | None = None,
                 window: float = DEFAULT_WINDOW, namespace: str | None = None,
                 simulated: BaseParameters | None = None) -> IdentificationResult:
    """Identify the base recorded in the bag at ``path`` (see the module docstring).

    ``simulated``: the parameters the recording was simulated with (a caller that ran the
    simulator, such as the demo): the true values to compare with, and r, L unless given;
    without it they come from the bag's run_parameters.yaml.

    Raises
    ------
    BagError
        Not a readable bag, no geometry, or (:class:`IdentificationError`) a recording that
        cannot identify a parameter; the message is one line.
    """
    bag = BagReader(path)
    recorded = dataclasses.asdict(simulated) if simulated is not None else _recorded_parameters(Path(path))
    r = wheel_radius if wheel_radius is not None else recorded.get('wheel_radius')
    L = base_radius if base_radius is not None else recorded.get('base_radius')
    if r is None or L is None:
        raise BagError(f'{path}: no {RUN_PARAMETERS_FILE} with the geometry; give --wheel-radius and --base-radius')
    try:
        geometry = BaseParameters(wheel_radius=r, base_radius=L)
    except ParameterError as error:
        raise BagError(f'geometry: {error}') from None
    if max(geometry.wheel_radius, geometry.base_radius) > MAX_GEOMETRY:
        raise BagError(f'geometry: r = {geometry.wheel_radius:g} m, L = {geometry.base_radius:g} m; each must be '
                       f'<= {MAX_GEOMETRY:g} m')
    if not (isinstance(window, (int, float)) and math.isfinite(window) and 0.0 < window <= 60.0):
        raise BagError(f'window {window!r} must be a number of seconds in (0, 60]')
    record, source = motion_record(read_series(bag, namespace), geometry.wheel_radius, geometry.base_radius)
    estimate = identify(record, geometry.wheel_radius, geometry.base_radius, window)
    m_b, i_b, j_r, b = estimate.values.tolist()
    identified = fit = None
    if min(m_b, i_b, j_r) > 0.0:
        identified = dataclasses.replace(geometry, base_mass=m_b, base_inertia=i_b, wheel_inertia=j_r,
                                         wheel_friction=max(b, 0.0))
        rates = (recorded.get('physics_rate'), recorded.get('publish_rate'))
        substeps = rates[0] // rates[1] if all(isinstance(rate, int) and rate > 0 for rate in rates) else DEFAULT_SUBSTEPS
        fit = _fit(record, identified, substeps)
    truth = {name: float(recorded[name]) for name in PARAMETER_NAMES if name in recorded}
    return IdentificationResult(str(path), geometry.wheel_radius, geometry.base_radius, source, record.duration,
                                estimate, truth if len(truth) == len(PARAMETER_NAMES) else None, identified, fit)


def _percent(value: float | None) -> str:
    return '' if value is None else f'{100.0 * value:+.3f} %'


def format_table(result: IdentificationResult) -> str:
    """The full report: one row per parameter, condition number and fit."""
    e = result.estimate
    lines = [f'identify: {result.bag}: {result.duration:.2f} s, {e.windows} windows of {e.window:g} s, torques '
             f'from {result.torque_source}, r = {result.wheel_radius:g} m, L = {result.base_radius:g} m',
             f"{'parameter':<20} {'estimate':>12} {'std. error':>11} {'95 % interval':>27} {'true':>10} "
             f"{'rel. error':>11}"]
    errors = result.relative_errors()
    for k, name in enumerate(PARAMETER_NAMES):
        symbol, unit = _SYMBOLS[name]
        value, se = e.values[k], e.standard_errors[k]
        true = '' if result.true_values is None else f'{result.true_values[name]:.6g}'
        interval = f'[{value - 1.96 * se:.6g}, {value + 1.96 * se:.6g}]'
        lines.append(f'{symbol + " (" + unit + ")":<20} {value:>12.6g} {se:>11.3g} {interval:>27} {true:>10} '
                     f'{_percent(errors[name]):>11}')
    lines.append(f'condition number {e.condition_number:.3g} (columns scaled), residual RMS {e.residual_rms:.3g} N m s')
    lines.extend(_fit_lines(result))
    return '\n'.join(lines)


def _fit_lines(result: IdentificationResult) -> list[str]:
    if result.fit is None:
        return ['no re-simulation: an inertia came out <= 0 (the motion does not determine it)']
    fit = result.fit
    return [f're-simulation of the recorded torques with the estimates: twist RMS vx {fit.rms[0]:.3g} m/s, '
            f'vy {fit.rms[1]:.3g} m/s, wz {fit.rms[2]:.3g} rad/s; fit {fit.percent[0]:.2f} / {fit.percent[1]:.2f} / '
            f'{fit.percent[2]:.2f} %; largest position error {1e3 * fit.max_position_error:.3g} mm']


def format_summary(result: IdentificationResult) -> str:
    """Two indented lines for the demo's summary: estimates against the simulated values, and the fit."""
    errors = result.relative_errors()
    parts = []
    for k, name in enumerate(PARAMETER_NAMES):
        symbol, unit = _SYMBOLS[name]
        true = '' if result.true_values is None else f' (simulated {result.true_values[name]:.6g}' + (
            f', {_percent(errors[name])})' if errors[name] is not None else ')')
        parts.append(f'{symbol} {result.estimate.values[k]:.6g} {unit}{true}')
    return '\n'.join([f"  identified: {', '.join(parts)}", *(f'  {line}' for line in _fit_lines(result))])


def result_json(result: IdentificationResult) -> dict[str, Any]:
    """The result as plain JSON values."""
    e, errors = result.estimate, result.relative_errors()
    return {
        'bag': result.bag, 'duration': result.duration, 'torque_source': result.torque_source,
        'wheel_radius': result.wheel_radius, 'base_radius': result.base_radius,
        'windows': e.windows, 'window': e.window, 'condition_number': e.condition_number,
        'residual_rms': e.residual_rms,
        'parameters': {name: {'estimate': float(e.values[k]), 'standard_error': float(e.standard_errors[k]),
                              'ci95': [float(e.values[k] - 1.96 * e.standard_errors[k]),
                                       float(e.values[k] + 1.96 * e.standard_errors[k])],
                              'true': None if result.true_values is None else result.true_values[name],
                              'relative_error': errors[name]}
                       for k, name in enumerate(PARAMETER_NAMES)},
        'fit': None if result.fit is None else result.fit._asdict(),
    }


def parameter_file_text(result: IdentificationResult) -> str:
    """A ROS 2 parameter file for the simulator (``/**/simulator``, keys of config/simulator.yaml)."""
    if result.identified is None:
        raise IdentificationError('no parameter file: an inertia came out <= 0 (the motion does not determine it)')
    values = {name: getattr(result.identified, name) for name in ('wheel_radius', 'base_radius', *PARAMETER_NAMES)}
    header = [f'# Identified by omnibase_bag identify from {result.bag}',
              '#   ros2 run omnibase_sim simulator --ros-args --params-file THIS_FILE']
    if result.estimate.values[3] < 0.0:
        header.append(f'# wheel_friction estimated {result.estimate.values[3]:.3g}, written as 0 (it must be >= 0)')
    return '\n'.join(header) + '\n' + yaml.safe_dump({'/**/simulator': {'ros__parameters': values}}, sort_keys=False)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``ros2 run omnibase_bag identify``."""
    parser = argparse.ArgumentParser(prog='identify', description=__doc__.splitlines()[0])
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('--wheel-radius', type=float, help='r (m); default: from run_parameters.yaml')
    parser.add_argument('--base-radius', type=float, help='L (m); default: from run_parameters.yaml')
    parser.add_argument('--window', type=float, default=DEFAULT_WINDOW,
                        help=f'momentum-balance window (s, default {DEFAULT_WINDOW})')
    parser.add_argument('--namespace', help='namespace of the robot when the bag has several')
    parser.add_argument('--json', action='store_true', help='print the result as JSON')
    parser.add_argument('--params-file', metavar='OUT.yaml', help='write a simulator parameter file')
    args = parser.parse_args(argv)
    try:
        result = identify_bag(args.bag, wheel_radius=args.wheel_radius, base_radius=args.base_radius,
                              window=args.window, namespace=args.namespace)
        if args.params_file:
            Path(args.params_file).write_text(parameter_file_text(result))
    except BagError as error:
        print(f'identify: {error}', file=sys.stderr)
        return 1
    except OSError as error:
        print(f'identify: {args.params_file}: cannot write: {error.strerror or error}', file=sys.stderr)
        return 1
    print(json.dumps(result_json(result), indent=2, allow_nan=False) if args.json else format_table(result))
    return 0
