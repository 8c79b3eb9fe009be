"""How ``identify`` shows an :class:`~omnibase_bag.identify_bag.IdentificationResult`: table, summary, JSON, parameter file."""
from __future__ import annotations

from typing import Any

import yaml

from .identify import PARAMETER_NAMES, IdentificationError
from .identify_bag import IdentificationResult

__all__ = ['format_summary', 'format_table', 'parameter_file_text', 'result_json']

_SYMBOLS = {'base_mass': ('m_b', 'kg'), 'base_inertia': ('I_b', 'kg m^2'), 'wheel_inertia': ('J_r', 'kg m^2'),
            'wheel_friction': ('b', 'N m s/rad')}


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
    values['first_wheel_angle'] = result.identified.first_wheel_angle
    values['wheel_axis_directions'] = [float(d) for d in result.identified.wheel_axis_directions]
    header = [f'# Identified by omnibase_bag identify from {result.bag}',
              '#   ros2 run omnibase_sim simulator --ros-args --params-file THIS_FILE']
    if result.estimate.values[3] < 0.0:
        header.append(f'# wheel_friction estimated {result.estimate.values[3]:.3g}, written as 0 (it must be >= 0)')
    return '\n'.join(header) + '\n' + yaml.safe_dump({'/**/simulator': {'ros__parameters': values}}, sort_keys=False)
