"""Figures of merit of a recorded run, computed from its series (plain numpy, no ROS).

- velocity tracking: RMS of measured chassis velocity (odom twist, eta) minus the command held
  from the latest ``cmd_vel`` at or before each odometry sample (fixed-frame commands rotated
  into the chassis frame with the measured yaw);
- energy balance (Sec. III-D): largest ``|(H - H_0) - (E_supplied - E_dissipated)|`` over the
  run, from the simulator's energy counters (differences from the first sample);
- Lyapunov function V (Sec. IV): largest increase between consecutive controller samples;
- per topic: message count, median period, largest gap between log times.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from omnibase_model import world_to_chassis

from .series import Series

__all__ = ['commanded_twist', 'energy_balance', 'energy_residual', 'held_values', 'lyapunov_increase',
           'net_supplied_energy', 'topic_timing', 'velocity_tracking']

Array = NDArray[np.float64]
AXES = ('vx', 'vy', 'wz')


def held_values(sample_times: Array, times: Array, values: Array) -> tuple[Array, Array]:
    """``values`` held from the latest of ``times`` <= each sample time (zero-order hold).

    Returns the mask of samples that have such a value, and the held values of those samples.
    """
    index = np.searchsorted(times, sample_times, side='right') - 1
    valid = index >= 0
    return valid, values[index[valid]]


def commanded_twist(odom: Series, cmd_vel: Series) -> tuple[Array, Array]:
    """The commanded chassis twist eta* at the odometry samples that have a command.

    The command held from the latest ``cmd_vel`` at or before each sample (stamps for stamped
    commands, log times otherwise); a fixed-frame command qdot* becomes eta* = R(q) qdot* with the
    measured yaw (1).  Returns the mask of those samples and eta* there, shape (n, 3).
    """
    t = odom.t if bool(cmd_vel['stamped']) else odom.log_t
    valid, command = held_values(t, cmd_vel.t, cmd_vel['twist'])
    _, fixed = held_values(t, cmd_vel.t, cmd_vel['fixed_frame'])
    rotated = world_to_chassis(odom['yaw'][valid], command)  # (1)
    return valid, np.where(fixed[:, None], rotated, command)


def velocity_tracking(odom: Series, cmd_vel: Series) -> dict[str, float | None]:
    """RMS of measured minus commanded chassis twist per axis (m/s, m/s, rad/s), and its sample count."""
    valid, command = commanded_twist(odom, cmd_vel)
    error = odom['twist'][valid] - command
    result = {f'rms_{axis}': float(np.sqrt(np.mean(error[:, i] ** 2))) if len(error) else None
              for i, axis in enumerate(AXES)}
    result['samples'] = int(valid.sum())
    return result


def net_supplied_energy(energy: Series) -> Array:
    """Supplied minus dissipated energy (J) since the first sample."""
    return (energy['supplied_energy'] - energy['supplied_energy'][0]
            - (energy['dissipated_energy'] - energy['dissipated_energy'][0]))


def energy_residual(energy: Series) -> Array:
    """(H - H_0) - (E_supplied - E_dissipated) (J) per sample, from the first sample on."""
    return energy['hamiltonian'] - energy['hamiltonian'][0] - net_supplied_energy(energy)


def energy_balance(energy: Series) -> dict[str, float]:
    """Largest energy-balance residual (J) from the counters, and the simulator's own."""
    supplied = energy['supplied_energy'] - energy['supplied_energy'][0]
    dissipated = energy['dissipated_energy'] - energy['dissipated_energy'][0]
    return {
        'max_abs_residual': float(np.max(np.abs(energy_residual(energy)))),
        'max_abs_reported_residual': float(np.max(np.abs(energy['balance_residual']))),
        'hamiltonian_final': float(energy['hamiltonian'][-1]),
        'supplied_energy': float(supplied[-1]),
        'dissipated_energy': float(dissipated[-1]),
    }


def lyapunov_increase(controller_state: Series, cmd_vel: Series | None = None) -> dict[str, float | None]:
    """Largest increase of V between consecutive samples (J; 0 when V never rises), and when.

    With the commands, also the largest increase while the command held is zero: Sec. IV's
    Omega_r* = 0, where V may rise only by discretisation effects.
    """
    v, t = controller_state['lyapunov'], controller_state.t
    steps = np.diff(v)
    rising = steps > 0.0
    result: dict[str, float | None] = {'max_increase': 0.0, 'at_time': None, 'increases': int(np.sum(rising))}
    if rising.any():
        k = int(np.argmax(steps))
        result.update(max_increase=float(steps[k]), at_time=float(t[k + 1]))
    if cmd_vel is not None:
        valid, command = held_values(controller_state.t if bool(cmd_vel['stamped']) else controller_state.log_t,
                                     cmd_vel.t, cmd_vel['twist'])
        at_rest = np.zeros(len(v), dtype=bool)
        at_rest[valid] = ~np.any(command != 0.0, axis=1)
        both = at_rest[1:] & at_rest[:-1]
        result['max_increase_zero_command'] = float(max(0.0, np.max(steps[both]))) if both.any() else None
    return result


def topic_timing(log_times: Mapping[str, Sequence[int]]) -> dict[str, dict[str, float | None]]:
    """Per topic: message count, median period and largest gap (s) between log times (None for < 2)."""
    timing = {}
    for topic, times in sorted(log_times.items()):
        gaps = np.diff(np.asarray(times, dtype=np.int64)) * 1e-9
        timing[topic] = {
            'count': len(times),
            'median_period': float(np.median(gaps)) if len(gaps) else None,
            'largest_gap': float(np.max(gaps)) if len(gaps) else None,
        }
    return timing
