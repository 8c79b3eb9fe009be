"""The estimator against an independent route: the continuous Newton model (5)-(7) integrated by scipy.

Records are sampled at 100 Hz from ``solve_ivp`` (DOP853, tight tolerances) on
:func:`omnibase_model.newton.newton_dynamics` under torques held over each sample interval, not
from the simulator's midpoint integrator that :func:`resimulate` uses.
"""
from __future__ import annotations

import numpy as np
import pytest
from omnibase_model import BaseParameters
from omnibase_model.kinematics import input_matrix, wheel_matrix, world_to_chassis
from omnibase_model.newton import newton_dynamics

from omnibase_bag.identify import PARAMETER_NAMES, IdentificationError, MotionRecord, identify, resimulate

scipy_integrate = pytest.importorskip('scipy.integrate')

PARAMS = BaseParameters(base_mass=9.0, base_inertia=0.15, wheel_inertia=5e-4, wheel_friction=1.5e-3)
RATE = 100.0


def _record(params: BaseParameters, torque_at, duration: float = 4.0) -> MotionRecord:
    """Sample the continuous model under ``torque_at(t)`` (held over each sample interval) from rest."""
    def rhs(_t, z, tau):
        q, qdot = z[:3], z[3:6]
        qddot = newton_dynamics(params, q, qdot, tau, np.zeros(3)).qddot  # (7)
        return np.concatenate([qdot, qddot, input_matrix(params, q[2]).T @ qdot])  # thetadot = G^T qdot (3)

    n = round(duration * RATE)
    t = np.arange(n + 1) / RATE
    z = np.zeros(9)
    states, torques = [z], [np.zeros(3)]
    for k in range(n):
        tau = torque_at(t[k])
        z = scipy_integrate.solve_ivp(rhs, (t[k], t[k + 1]), z, method='DOP853', rtol=1e-12, atol=1e-13,
                                      args=(tau,)).y[:, -1]
        states.append(z)
        torques.append(tau)
    states = np.array(states)
    twist = np.array([world_to_chassis(s[2], s[3:6]) for s in states])  # eta = R qdot (1)
    rates = np.array([input_matrix(params, s[2]).T @ s[3:6] for s in states])
    return MotionRecord(t, states[:, :3], twist, rates, states[:, 6:], np.array(torques))


def _rich(t: float) -> np.ndarray:
    """Sinusoids of different frequencies per wheel: translation and spin at changing rates together."""
    return 0.3 * np.sin(2 * np.pi * np.array([0.7, 1.1, 1.7]) * t + np.array([0.0, 2.0, 4.0])) + 0.05


@pytest.fixture(scope='module')
def rich_record() -> MotionRecord:
    return _record(PARAMS, _rich)


def test_continuous_model_is_identified(rich_record: MotionRecord) -> None:
    estimate = identify(rich_record, PARAMS)
    truth = np.array([getattr(PARAMS, name) for name in PARAMETER_NAMES])
    np.testing.assert_allclose(estimate.values, truth, rtol=1e-4)
    assert estimate.windows == 20 and estimate.condition_number < 50.0


def test_resimulation_follows_the_continuous_model(rich_record: MotionRecord) -> None:
    simulated = resimulate(rich_record, PARAMS, 10)
    np.testing.assert_allclose(simulated.twist, rich_record.twist, atol=1e-5)
    np.testing.assert_allclose(simulated.pose, rich_record.pose, atol=1e-5)


def test_wheel_rates_stand_in_for_missing_wheel_angles(rich_record: MotionRecord) -> None:
    without_angles = MotionRecord(rich_record.t, rich_record.pose, rich_record.twist, rich_record.wheel_rates,
                                  None, rich_record.torque)
    estimate = identify(without_angles, PARAMS)
    np.testing.assert_allclose(estimate.values[:3], [PARAMS.base_mass, PARAMS.base_inertia, PARAMS.wheel_inertia],
                               rtol=1e-3)


def test_translation_without_spin_is_refused() -> None:
    """Torques summing to zero never turn the base: m_b and k cannot be told apart."""
    record = _record(PARAMS, lambda t: 0.3 * np.sin(2 * np.pi * 0.8 * t) * np.array([1.0, -2.0, 1.0]), 2.5)
    with pytest.raises(IdentificationError, match=r'^no spin: .*spin while translating$'):
        identify(record, PARAMS)


def test_another_wheel_layout_is_identified_with_its_own_e() -> None:
    """Wheel 1 at 40 degrees, wheels 1 and 3 mounted reversed: the same parameters come out, and the
    paper's layout in their place gets them wrong."""
    layout = BaseParameters(base_mass=9.0, base_inertia=0.15, wheel_inertia=5e-4, wheel_friction=1.5e-3,
                            first_wheel_angle=np.radians(40.0), wheel_axis_directions=(-1, 1, -1))
    record = _record(layout, _rich)
    truth = np.array([getattr(layout, name) for name in PARAMETER_NAMES])
    np.testing.assert_allclose(identify(record, layout).values, truth, rtol=1e-4)
    assert not np.allclose(identify(record, PARAMS).values, truth, rtol=0.1)


def _encoder(record: MotionRecord, counts: int) -> MotionRecord:
    """The error of ``counts`` per revolution alone: floored angles, and rates off by the difference of
    the angles' errors over each interval (a driver's count difference, without its half-sample lag)."""
    step = 2.0 * np.pi / counts
    angles = np.floor(record.wheel_angles / step) * step
    rates = record.wheel_rates + np.vstack([np.zeros((1, 3)), np.diff(angles - record.wheel_angles, axis=0) * RATE])
    twist = np.linalg.solve(wheel_matrix(PARAMS), rates.T).T  # eta = E^-1 Omega_r (2)
    return MotionRecord(record.t, record.pose, twist, rates, angles, record.torque)


def test_smoothing_takes_the_encoder_quantisation_out_of_the_estimates(rich_record: MotionRecord) -> None:
    """256 counts per revolution at 100 Hz make rates 2.5 rad/s coarse: some parameter is off by more
    than 5 % without smoothing, every one within 2.5 % with 0.1 s (window 0.2 s)."""
    coarse = _encoder(rich_record, 256)
    truth = np.array([getattr(PARAMS, name) for name in PARAMETER_NAMES])
    raw = identify(coarse, PARAMS, window=0.2).values / truth - 1.0
    smoothed = identify(coarse, PARAMS, window=0.2, smoothing=0.1).values / truth - 1.0
    assert np.max(np.abs(raw)) > 0.05 and np.max(np.abs(smoothed)) < 0.025
