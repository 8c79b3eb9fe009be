"""Figures of merit of a recorded run, computed from its series (plain numpy, no ROS).

- velocity tracking: RMS of measured chassis velocity (odom twist, eta) minus the command held
  from the latest ``cmd_vel`` at or before each odometry sample (fixed-frame commands rotated
  into the chassis frame with the measured yaw);
- energy balance (Sec. III-D): largest ``|(H - H_0) - (E_supplied - E_dissipated)|`` over the
  run, from the simulator's energy counters (differences from the first sample);
- Lyapunov function V (Sec. IV): largest increase between consecutive controller samples (of a step
  redone with a late command, the redone one);
- per topic: message count, median period, largest gap between log times.

Each comes back as a named result; :class:`RunMetrics` gathers them, and is what ``analyze``
writes to ``metrics.json`` (:meth:`RunMetrics.to_json`) and a reader gets back
(:meth:`RunMetrics.read`).
"""
from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from omnibase_model import world_to_chassis

from .series import Series

__all__ = ['EnergyBalance', 'LyapunovIncrease', 'OdometryDrift', 'RunMetrics', 'TopicTiming', 'VelocityTracking',
           'commanded_twist', 'odometry_drift',
           'energy_balance', 'energy_residual', 'held_values', 'lyapunov_increase', 'net_supplied_energy',
           'topic_timing', 'velocity_tracking']

Array = NDArray[np.float64]


@dataclass(frozen=True)
class VelocityTracking:
    """RMS of measured minus commanded chassis twist per axis (None without samples)."""

    rms_vx: float | None
    """m/s."""
    rms_vy: float | None
    """m/s."""
    rms_wz: float | None
    """rad/s."""
    samples: int
    """Odometry samples that have a command."""


@dataclass(frozen=True)
class EnergyBalance:
    """The passivity balance of Sec. III-D over the run (J), differences from the first sample."""

    max_abs_residual: float
    """Largest |(H - H_0) - (E_supplied - E_dissipated)| from the counters."""
    max_abs_reported_residual: float
    """Largest residual the simulator reported itself."""
    hamiltonian_final: float
    supplied_energy: float
    dissipated_energy: float


ROUND_OFF = 1e-12
"""Relative size of a rise of V that is round-off, not a rise (V's last bits move with any change of the
order of operations; a rise of one ulp is not counted)."""


@dataclass(frozen=True)
class LyapunovIncrease:
    """Rises of V between consecutive controller samples (Sec. IV)."""

    max_increase: float
    """Largest rise (J); 0 when V never rises."""
    at_time: float | None
    """Stamp (s) of the sample after the largest rise; None when V never rises."""
    increases: int
    """How many steps rise beyond round-off (:data:`ROUND_OFF` times the largest |V|)."""
    max_increase_zero_command: float | None = None
    """Largest rise while the command held is zero (J); None without commands or such steps."""


@dataclass(frozen=True)
class OdometryDrift:
    """The published odometry (the controller's, from the wheels) against the simulator's exact one, at
    the stamps both have."""

    samples: int
    max_position_error: float
    """Largest |(x, y) - (x, y)_true| (m)."""
    final_position_error: float
    max_yaw_error: float
    """Largest |yaw - yaw_true| (rad, wrapped to [-pi, pi])."""
    final_yaw_error: float


@dataclass(frozen=True)
class TopicTiming:
    """Message count, median period and largest gap (s) between log times (None for < 2)."""

    count: int
    median_period: float | None
    largest_gap: float | None


@dataclass(frozen=True)
class RunMetrics:
    """The figures of merit of one run, each None when its series are missing."""

    velocity_tracking: VelocityTracking | None
    energy_balance: EnergyBalance | None
    lyapunov: LyapunovIncrease | None
    topics: Mapping[str, TopicTiming]
    missing_topics: tuple[str, ...]
    bag: str = ''
    """The bag they come from."""
    figures: Mapping[str, str] = dataclasses.field(default_factory=dict)
    """Figure name -> its PNG file, or what it misses."""
    odometry_drift: OdometryDrift | None = None
    """With the simulator's ground truth beside a wheel odometry, the drift of the odometry."""

    def to_json(self) -> dict[str, Any]:
        """The JSON document of ``metrics.json``; NaN and infinities become null."""
        return _finite(dataclasses.asdict(self))

    @classmethod
    def from_json(cls, document: Mapping[str, Any]) -> RunMetrics:
        """From the document :meth:`to_json` gives."""
        def named(kind: type, values: Mapping[str, Any] | None) -> Any:
            return None if values is None else kind(**values)
        return cls(velocity_tracking=named(VelocityTracking, document['velocity_tracking']),
                   energy_balance=named(EnergyBalance, document['energy_balance']),
                   lyapunov=named(LyapunovIncrease, document['lyapunov']),
                   topics={topic: TopicTiming(**timing) for topic, timing in document['topics'].items()},
                   missing_topics=tuple(document['missing_topics']), bag=document['bag'],
                   figures=dict(document['figures']),
                   odometry_drift=named(OdometryDrift, document.get('odometry_drift')))

    @classmethod
    def read(cls, path: str | Path) -> RunMetrics:
        """From a ``metrics.json`` file."""
        return cls.from_json(json.loads(Path(path).read_text()))


def _finite(value: Any) -> Any:
    """``value`` with every NaN or infinity replaced by None, so that the JSON stays standard."""
    if isinstance(value, dict):
        return {key: _finite(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(item) for item in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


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


def velocity_tracking(odom: Series, cmd_vel: Series) -> VelocityTracking:
    """RMS of measured minus commanded chassis twist per axis (m/s, m/s, rad/s), and its sample count."""
    valid, command = commanded_twist(odom, cmd_vel)
    error = odom['twist'][valid] - command
    vx, vy, wz = (float(np.sqrt(np.mean(error[:, i] ** 2))) if len(error) else None for i in range(3))
    return VelocityTracking(rms_vx=vx, rms_vy=vy, rms_wz=wz, samples=int(valid.sum()))


def net_supplied_energy(energy: Series) -> Array:
    """Supplied minus dissipated energy (J) since the first sample."""
    return (energy['supplied_energy'] - energy['supplied_energy'][0]
            - (energy['dissipated_energy'] - energy['dissipated_energy'][0]))


def energy_residual(energy: Series) -> Array:
    """(H - H_0) - (E_supplied - E_dissipated) (J) per sample, from the first sample on."""
    return energy['hamiltonian'] - energy['hamiltonian'][0] - net_supplied_energy(energy)


def energy_balance(energy: Series) -> EnergyBalance:
    """Largest energy-balance residual (J) from the counters, and the simulator's own."""
    supplied = energy['supplied_energy'] - energy['supplied_energy'][0]
    dissipated = energy['dissipated_energy'] - energy['dissipated_energy'][0]
    return EnergyBalance(max_abs_residual=float(np.max(np.abs(energy_residual(energy)))),
                         max_abs_reported_residual=float(np.max(np.abs(energy['balance_residual']))),
                         hamiltonian_final=float(energy['hamiltonian'][-1]),
                         supplied_energy=float(supplied[-1]), dissipated_energy=float(dissipated[-1]))


def lyapunov_increase(controller_state: Series, cmd_vel: Series | None = None) -> LyapunovIncrease:
    """Largest increase of V between consecutive samples (J; 0 when V never rises), when, and how many rise
    beyond round-off.

    With the commands, also the largest increase while the command held is zero: Sec. IV's
    Omega_r* = 0, where V may rise only by discretisation effects.
    """
    stamps = controller_state.stamp_ns
    last = np.append(stamps[1:] != stamps[:-1], True)  # a step redone with a late command: the redone one
    v, t, log_t = controller_state['lyapunov'][last], controller_state.t[last], controller_state.log_t[last]
    steps = np.diff(v)
    rising = steps > ROUND_OFF * float(np.max(np.abs(v), initial=0.0))
    largest, at_time, at_rest_largest = 0.0, None, None
    if rising.any():
        k = int(np.argmax(steps))
        largest, at_time = float(steps[k]), float(t[k + 1])
    if cmd_vel is not None:
        valid, command = held_values(t if bool(cmd_vel['stamped']) else log_t, cmd_vel.t, cmd_vel['twist'])
        at_rest = np.zeros(len(v), dtype=bool)
        at_rest[valid] = ~np.any(command != 0.0, axis=1)
        both = at_rest[1:] & at_rest[:-1]
        at_rest_largest = float(max(0.0, np.max(steps[both]))) if both.any() else None
    return LyapunovIncrease(max_increase=largest, at_time=at_time, increases=int(np.sum(rising)),
                            max_increase_zero_command=at_rest_largest)


def odometry_drift(odom: Series, truth: Series) -> OdometryDrift | None:
    """The drift of ``odom`` from ``truth`` at the stamps both have (None when they share none)."""
    common, mine, theirs = np.intersect1d(odom.stamp_ns, truth.stamp_ns, return_indices=True)
    if not len(common):
        return None
    position = np.hypot(*(odom['position'][mine] - truth['position'][theirs]).T)
    difference = odom['yaw'][mine] - truth['yaw'][theirs]
    yaw = np.abs(np.arctan2(np.sin(difference), np.cos(difference)))
    return OdometryDrift(samples=len(common), max_position_error=float(np.max(position)),
                         final_position_error=float(position[-1]), max_yaw_error=float(np.max(yaw)),
                         final_yaw_error=float(yaw[-1]))


def topic_timing(log_times: Mapping[str, Sequence[int]]) -> dict[str, TopicTiming]:
    """Per topic: message count, median period and largest gap (s) between log times (None for < 2)."""
    timing = {}
    for topic, times in sorted(log_times.items()):
        gaps = np.diff(np.asarray(times, dtype=np.int64)) * 1e-9
        timing[topic] = TopicTiming(count=len(times), median_period=float(np.median(gaps)) if len(gaps) else None,
                                    largest_gap=float(np.max(gaps)) if len(gaps) else None)
    return timing
