"""PNG figures of a recorded run (matplotlib, Agg backend: no display needed).

Each figure needs some series; :func:`write_figures` draws those whose series the bag has and
returns, per figure, its file or the series it lacks.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

from omnibase_ros.contract import (CMD_VEL_TOPIC, CONTROLLER_STATE_TOPIC, ENERGY_TOPIC,  # noqa: E402
                                   JOINT_STATES_TOPIC, ODOM_TOPIC, ROLLING_FORCES_TOPIC, WHEEL_TORQUE_CMD_TOPIC)

from .metrics import commanded_twist, energy_residual, net_supplied_energy  # noqa: E402
from .series import Array, RunSeries  # noqa: E402

__all__ = ['FIGURES', 'write_figures']

_WHEELS = ('wheel 1', 'wheel 2', 'wheel 3')
_AXES = ('v_x (m/s)', 'v_y (m/s)', 'omega_z (rad/s)')


def _path(run: RunSeries, t0: float, figure) -> None:
    odom = run.get(ODOM_TOPIC)
    axes = figure.subplots()
    axes.plot(odom['position'][:, 0], odom['position'][:, 1], label='odom')
    axes.plot(*odom['position'][0], 'go', label='start')
    axes.plot(*odom['position'][-1], 'rs', label='end')
    axes.set(xlabel='x (m)', ylabel='y (m)', title='Path in the odom frame', aspect='equal')
    axes.legend()


def _stacked(figure, title: str, ylabels: Sequence[str], curves: Sequence[tuple[Array, Array, str, bool]]) -> None:
    """Three axes over time, one per column of each curve (times, values (n, 3), label, as steps)."""
    for i, axes in enumerate(figure.subplots(3, 1, sharex=True)):
        for t, values, label, steps in curves:
            if steps:
                axes.step(t, values[:, i], where='post', label=label)
            else:
                axes.plot(t, values[:, i], label=label)
        axes.set_ylabel(ylabels[i])
    axes.set_xlabel('time (s)')
    figure.axes[0].set_title(title)
    figure.axes[0].legend()


def _velocity(run: RunSeries, t0: float, figure) -> None:
    odom, cmd = run.get(ODOM_TOPIC), run.get(CMD_VEL_TOPIC)
    curves = []
    if cmd is not None:
        valid, commanded = commanded_twist(odom, cmd)
        curves.append((odom.t[valid] - t0, commanded, 'commanded (cmd_vel, in base_link)', False))
    curves.append((odom.t - t0, odom['twist'], 'measured (odom)', False))
    _stacked(figure, 'Chassis velocity eta, base_link frame', _AXES, curves)


def _torques(run: RunSeries, t0: float, figure) -> None:
    command, joints = run.get(WHEEL_TORQUE_CMD_TOPIC), run.get(JOINT_STATES_TOPIC)
    curves = []
    if command is not None:
        curves.append((command.t - t0, command['torque'], 'commanded', True))
    if joints is not None and 'effort' in joints.values:
        curves.append((joints.t - t0, joints['effort'], 'applied (joint_states effort)', False))
    _stacked(figure, 'Wheel torques', [f'{wheel} (N m)' for wheel in _WHEELS], curves)


def _energy(run: RunSeries, t0: float, figure) -> None:
    energy = run.get(ENERGY_TOPIC)
    t = energy.t - t0
    net = net_supplied_energy(energy)
    top, bottom = figure.subplots(2, 1, sharex=True)
    top.plot(t, energy['hamiltonian'], label='H (kinetic energy)')
    top.plot(t, energy['supplied_energy'], '--', label='supplied energy')
    top.plot(t, energy['hamiltonian'][0] + net, ':', label='H(0) + supplied - dissipated')
    top.set(ylabel='energy (J)', title='Energy balance H(t) - H(0) = supplied - dissipated')
    top.legend()
    bottom.plot(t, energy_residual(energy))
    bottom.set(xlabel='time (s)', ylabel='residual (J)')


def _lyapunov(run: RunSeries, t0: float, figure) -> None:
    state = run.get(CONTROLLER_STATE_TOPIC)
    axes = figure.subplots()
    axes.plot(state.t - t0, state['lyapunov'])
    axes.set(xlabel='time (s)', ylabel='V (J)', title='Lyapunov function V of the velocity loop')


def _rolling_forces(run: RunSeries, t0: float, figure) -> None:
    forces = run.get(ROLLING_FORCES_TOPIC)
    axes = figure.subplots()
    for i, wheel in enumerate(_WHEELS):
        axes.plot(forces.t - t0, forces['traction_force'][:, i], label=wheel)
    axes.set(xlabel='time (s)', ylabel='F_r (N)', title='Rolling (traction) forces keeping the wheels from slipping')
    axes.legend()


FIGURES: dict[str, tuple[tuple[str, ...], Callable]] = {
    'path': ((ODOM_TOPIC,), _path),
    'velocity': ((ODOM_TOPIC,), _velocity),
    'torques': ((f'{WHEEL_TORQUE_CMD_TOPIC}|{JOINT_STATES_TOPIC}',), _torques),
    'energy': ((ENERGY_TOPIC,), _energy),
    'lyapunov': ((CONTROLLER_STATE_TOPIC,), _lyapunov),
    'rolling_forces': ((ROLLING_FORCES_TOPIC,), _rolling_forces),
}
"""Figure name -> (series it needs, ``a|b`` meaning either; drawing function)."""


def write_figures(run: RunSeries, directory: Path) -> dict[str, str]:
    """Draw every figure the series allow into ``directory``; name -> file, or 'missing: ...'."""
    starts = [series.t[0] for series in run.series.values() if len(series)]
    t0 = min(starts) if starts else 0.0
    written = {}
    for name, (needs, draw) in FIGURES.items():
        lacking = [need for need in needs if not any(run.get(option) for option in need.split('|'))]
        if lacking:
            written[name] = 'missing: ' + ', '.join(lacking)
            continue
        figure = plt.figure(figsize=(8, 6), layout='constrained')
        try:
            draw(run, t0, figure)
            path = directory / f'{name}.png'
            figure.savefig(path, dpi=100)
            written[name] = str(path)
        finally:
            plt.close(figure)
    return written
