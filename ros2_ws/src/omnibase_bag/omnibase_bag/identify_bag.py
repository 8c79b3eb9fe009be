"""A recorded run to an identified base: the bag's samples, the estimate, the fit (no printing).

:func:`identify_bag` reads ``odom`` (pose and chassis twist) and ``joint_states`` (wheel angles
and rates, and the applied torques as efforts; without efforts the torques of
``wheel_torque_cmd``, each held from its stamp to the next sample), estimates the parameters with
:func:`omnibase_bag.identify.identify`, and re-simulates the recorded torques with the estimates
(:func:`omnibase_bag.identify.resimulate`) for the fit.  r and L come from the caller, else from
the bag's ``run_parameters.yaml`` (which also gives the simulator's true parameters).
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from omnibase_model import BaseParameters
from omnibase_model.exceptions import ParameterError
from omnibase_model.kinematics import chassis_to_wheel_rates, wheel_rates_to_chassis
from omnibase_ros.contract import JOINT_STATES_TOPIC, ODOM_TOPIC, WHEEL_TORQUE_CMD_TOPIC

from .errors import BagError
from .identify import PARAMETER_NAMES, Estimate, IdentificationError, MotionRecord, identify, resimulate
from .reader import BagReader
from .run_parameters import RUN_PARAMETERS_FILE, read_run_parameters
from .series import RunSeries, read_series

__all__ = ['DEFAULT_SMOOTHING', 'DEFAULT_WINDOW', 'Fit', 'IdentificationResult', 'identify_bag', 'motion_record']

DEFAULT_WINDOW = 0.2
"""s: momentum-balance window."""
DEFAULT_SMOOTHING = 0.1
"""s: box filter of the balances (:func:`omnibase_bag.identify.regression`): velocities from encoder
counts of a 4096-count wheel at 200 Hz are 0.31 rad/s coarse; over 0.1 s, 20 times finer."""
DEFAULT_SUBSTEPS = 10
"""Integrator steps per sample interval in the re-simulation when the bag does not give the simulator's rates."""
ABSURD = 1e6
"""Recorded magnitudes above this (m, m/s, rad, rad/s, N m) are refused as corrupt."""
MAX_GEOMETRY = 100.0
"""m: r and L above this are refused (no wheeled base is that large; the arithmetic would be meaningless)."""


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


def motion_record(run: RunSeries, geometry: BaseParameters) -> tuple[MotionRecord, str]:
    """The samples of ``run`` at the joint_states stamps inside the odometry's span, and where the torques came from.

    The torque over (t_{k-1}, t_k] is the effort stamped t_k, or else the newest wheel_torque_cmd
    stamped at or before t_{k-1}.  When the odometry has other stamps than the joint states (another
    node's clock or rate), the twist comes from the wheel rates, eta = E^-1 Omega_r (2), the yaw
    from the wheel angles, phi = phi_0 + (E^-1 (theta_r - theta_r0))_3 (r/(3L) times their sum in the
    paper's layout), and
    x, y by linear interpolation of the odometry.
    """
    odom, joints, commands = run.get(ODOM_TOPIC), run.get(JOINT_STATES_TOPIC), run.get(WHEEL_TORQUE_CMD_TOPIC)
    if odom is None or joints is None:
        raise IdentificationError('the bag needs odom and joint_states (found: '
                                  f"{', '.join(sorted(run.series)) or 'none'})")
    inside = (joints.stamp_ns >= odom.stamp_ns.min()) & (joints.stamp_ns <= odom.stamp_ns.max())
    stamps = joints.stamp_ns[inside]
    t = (stamps - stamps[0]) * 1e-9 if len(stamps) else np.zeros(0)
    angles = np.unwrap(joints['position'][inside], axis=0) if 'position' in joints.values else None  # encoders may wrap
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
            pose[:, 2] = pose[0, 2] + wheel_rates_to_chassis(geometry, angles - angles[0])[:, 2]  # (2)
    if rates is None:
        rates = chassis_to_wheel_rates(geometry, twist)  # Omega_r = E eta (1)
    if 'effort' in joints.values:
        torque, source = joints['effort'][inside], 'joint_states effort'
    elif commands is not None:
        held = np.searchsorted(commands.stamp_ns, stamps[:-1], side='right') - 1  # newest at or before t_{k-1}
        torque = np.vstack([np.zeros((1, 3)), np.where((held >= 0)[:, None], commands['torque'][held], 0.0)])
        source = WHEEL_TORQUE_CMD_TOPIC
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
                 window: float = DEFAULT_WINDOW, smoothing: float = DEFAULT_SMOOTHING, namespace: str | None = None,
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
        layout = {name: recorded[name] for name in ('first_wheel_angle', 'wheel_axis_directions') if name in recorded}
        geometry = BaseParameters(wheel_radius=r, base_radius=L, **layout)
    except ParameterError as error:
        raise BagError(f'geometry: {error}') from None
    if max(geometry.wheel_radius, geometry.base_radius) > MAX_GEOMETRY:
        raise BagError(f'geometry: r = {geometry.wheel_radius:g} m, L = {geometry.base_radius:g} m; each must be '
                       f'<= {MAX_GEOMETRY:g} m')
    if not (isinstance(window, (int, float)) and math.isfinite(window) and 0.0 < window <= 60.0):
        raise BagError(f'window {window!r} must be a number of seconds in (0, 60]')
    if not (isinstance(smoothing, (int, float)) and math.isfinite(smoothing) and 0.0 <= smoothing <= window):
        raise BagError(f'smoothing {smoothing!r} must be a number of seconds in [0, window = {window!r}]')
    record, source = motion_record(read_series(bag, namespace), geometry)
    estimate = identify(record, geometry, window, smoothing)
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
