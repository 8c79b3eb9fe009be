"""The ROS-free simulation core: held inputs, sim time, timeouts, clipping, impulses, energy balance."""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_model import BaseParameters, MidpointIntegrator, world_to_wheel_rates
from omnibase_model.exceptions import StepRefusedError
from omnibase_sim.simulation import Simulation

FRICTION = BaseParameters(wheel_friction=0.003)


def _run(sim: Simulation, steps: int) -> list[bool]:
    return [sim.step() for _ in range(steps)]


def test_held_torque_follows_the_offline_integrator_bit_for_bit() -> None:
    sim = Simulation(FRICTION, 500, command_timeout=10.0, pose=(0.3, -0.2, 1.0))
    sim.command([0.05, -0.02, 0.04])
    sim.latch()
    _run(sim, 400)
    offline = MidpointIntegrator(FRICTION, 1.0 / 500)
    state = [0.3, -0.2, 1.0] + [0.0] * 6
    for _ in range(400):
        offline.step(state, [0.0, 0.0, 0.0, 0.05, -0.02, 0.04])
    assert sim.state == state


def test_pending_command_waits_for_latch() -> None:
    sim = Simulation(FRICTION, 1000)
    sim.command([0.1, 0.1, 0.1])
    _run(sim, 5)
    assert sim.snapshot().torque == [0.0, 0.0, 0.0] and sim.state == [0.0] * 9
    sim.latch()
    sim.step()
    assert sim.snapshot().torque == [0.1, 0.1, 0.1]


@pytest.mark.parametrize('rate', [1000, 3000, 7], ids=['1kHz', '3kHz', '7Hz'])
def test_sim_time_is_steps_times_dt_to_the_nanosecond(rate: int) -> None:
    sim = Simulation(BaseParameters(), rate)
    times = [sim.time_ns]
    for _ in range(rate):
        sim.step()
        times.append(sim.time_ns)
    increments = set(np.diff(times))
    assert times[-1] == 1_000_000_000  # one second after `rate` steps, exactly
    assert increments <= {1_000_000_000 // rate, 1_000_000_000 // rate + 1}


def test_command_older_than_timeout_falls_back_to_zero_once() -> None:
    sim = Simulation(BaseParameters(), 1000, command_timeout=0.01)
    sim.command([0.2, -0.1, 0.3])
    sim.latch()
    torques, expired = [], []
    for _ in range(30):
        expired.append(sim.step())
        torques.append(sim.snapshot().torque)
    # A step starting at age <= 10 ms still has the command: ages 0, 1, ..., 10 ms are 11 steps.
    assert torques[:11] == [[0.2, -0.1, 0.3]] * 11
    assert torques[11:] == [[0.0, 0.0, 0.0]] * 19
    assert expired == [False] * 11 + [True] + [False] * 18


def test_new_command_restarts_the_timeout() -> None:
    sim = Simulation(BaseParameters(), 100, command_timeout=0.05)
    sim.command([0.1, 0.0, 0.0])
    sim.latch()
    _run(sim, 4)
    sim.command([0.2, 0.0, 0.0])
    sim.latch()
    assert not any(_run(sim, 6)) and sim.snapshot().torque == [0.2, 0.0, 0.0]
    assert sim.step()


def test_torques_beyond_the_limit_are_clipped_and_a_lower_limit_clips_the_held_one() -> None:
    sim = Simulation(BaseParameters(), 1000, torque_limit=1.0)
    assert sim.command([2.5, -0.5, -7.0])
    sim.latch()
    sim.step()
    assert sim.snapshot().torque == [1.0, -0.5, -1.0]
    assert not sim.command([0.9, -0.9, 0.0])
    sim.latch()
    sim.torque_limit = 0.4
    sim.step()
    assert sim.snapshot().torque == [0.4, -0.4, 0.0]


@pytest.mark.parametrize('wrench, index, impulse', [
    ([2.0, -1.0, 0.0], [3, 4], [2.0 * 0.05, -1.0 * 0.05]),
    ([0.0, 0.0, 0.5], [5], [0.5 * 0.05]),
], ids=['force', 'yaw-torque'])
def test_disturbance_gives_the_impulse_of_its_duration(wrench, index, impulse) -> None:
    # At rest, without friction or torque, the momentum changes by h_e * duration (16)-(21):
    # C vanishes while phidot = 0, and the yaw row is decoupled from the planar rows.
    sim = Simulation(BaseParameters(), 1000, pose=(0.0, 0.0, 0.7))
    _run(sim, 3)
    sim.push(wrench, 0.05)
    sim.latch()
    _run(sim, 80)
    assert_allclose([sim.state[i] for i in index], impulse, rtol=1e-12, atol=1e-15)
    before = list(sim.state[3:6])
    _run(sim, 10)
    assert sim.state[3:6] == before and sim.snapshot().wrench == [0.0, 0.0, 0.0]


def test_energy_balance_holds_to_round_off_and_powers_match_the_ports() -> None:
    rng = np.random.default_rng(7)
    sim = Simulation(FRICTION, 1000, pose=(0.0, 0.0, 0.3), twist=(0.2, -0.1, 0.5))
    for _ in range(20):
        sim.command(rng.uniform(-0.2, 0.2, 3).tolist())
        sim.push(rng.uniform(-1.0, 1.0, 3).tolist(), 0.02)
        sim.latch()
        _run(sim, 50)
    snap = sim.snapshot()
    assert snap.supplied_energy != 0.0 and snap.dissipated_energy > 0.0
    assert abs(snap.balance_residual) < 1e-12 * max(1.0, snap.observed.hamiltonian)
    # u^T y and b |Omega_r|^2 from the kinematics, independently of the port-Hamiltonian functions.
    x = np.array(sim.state[:6])
    qdot = x[3:] / np.array(FRICTION.mass_matrix_diagonal)
    omega = world_to_wheel_rates(FRICTION, x[2], qdot)
    u = np.array(snap.wrench + snap.torque)
    assert_allclose(snap.observed.supplied_power, u[:3] @ qdot + u[3:] @ omega, rtol=1e-12)
    assert_allclose(snap.observed.dissipated_power, FRICTION.wheel_friction * omega @ omega, rtol=1e-12)
    assert_allclose(snap.observed.wheel_rates, omega, rtol=1e-12)


def test_reset_sets_pose_and_twist_keeps_time_and_restarts_energy() -> None:
    sim = Simulation(FRICTION, 1000)
    sim.command([0.1, 0.2, 0.3])
    sim.latch()
    _run(sim, 100)
    sim.reset((1.0, -2.0, 0.5), (0.3, -0.1, 0.2))
    snap = sim.snapshot()
    assert snap.time_ns == 100_000_000 and sim.steps_since_reset == 0
    assert snap.pose == (1.0, -2.0, 0.5) and snap.wheel_angles == [0.0, 0.0, 0.0]
    assert_allclose(snap.observed.twist, [0.3, -0.1, 0.2], rtol=1e-14, atol=1e-16)
    assert snap.torque == [0.0, 0.0, 0.0]
    assert (snap.supplied_energy, snap.dissipated_energy, snap.balance_residual) == (0.0, 0.0, 0.0)
    m = FRICTION.mass_matrix_diagonal
    kinetic = 0.5 * (m[0] * (0.3**2 + 0.1**2) + m[2] * 0.2**2)  # eta^T M eta / 2, M diagonal, |R eta| = |eta|
    assert_allclose(snap.observed.hamiltonian, kinetic, rtol=1e-14)


def test_reset_refuses_non_finite_values_and_keeps_the_state() -> None:
    sim = Simulation(BaseParameters(), 1000, pose=(1.0, 2.0, 0.0))
    with pytest.raises(ValueError, match='pose'):
        sim.reset((math.nan, 0.0, 0.0))
    assert sim.state[:3] == [1.0, 2.0, 0.0]


@pytest.mark.parametrize('poison', ['nan', 'overflow'])
def test_a_step_that_would_poison_the_state_is_refused_and_the_last_good_state_kept(poison) -> None:
    # Inputs are bounded at the node's boundary; here one slips past it straight into the
    # simulation (as a bug upstream could), and the step must not take the state with it.
    sim = Simulation(BaseParameters(), 1000, twist=(0.2, 0.0, 0.1))
    sim.command([0.1, 0.2, 0.3])
    sim.latch()
    sim.step()
    good, energies, steps = list(sim.state), (sim.supplied_energy, sim.dissipated_energy), sim.steps
    sim.push([math.nan if poison == 'nan' else 1e308, 0.0, 0.0], 1.0)
    sim.latch()
    with pytest.raises(StepRefusedError, match='refused'):
        sim.step()
    assert sim.state == good and (sim.supplied_energy, sim.dissipated_energy) == energies
    assert sim.steps == steps + 1  # sim time goes on
    snap = sim.snapshot()
    assert snap.torque == [0.0, 0.0, 0.0] and snap.wrench == [0.0, 0.0, 0.0]  # the inputs are dropped
    assert all(math.isfinite(v) for v in [*snap.observed.twist, snap.observed.hamiltonian, snap.balance_residual])
    sim.step()  # and the next step runs from the good state: free motion, as offline
    offline = MidpointIntegrator(BaseParameters(), 1e-3)
    offline.step(good, [0.0] * 6)
    assert sim.state == good


def test_the_step_refuses_exactly_what_within_bound_refuses() -> None:
    """The bound check Simulation.step writes out against the model's within_bound, on states of every value
    class (NaN, Inf, beyond and within the bound, tiny): refused exactly when within_bound says no."""
    from omnibase_model.validation import STATE_BOUND, within_bound
    rng = np.random.default_rng(16)
    classes = [math.nan, math.inf, -1e308, 1e60, STATE_BOUND / 2, 1e19, 5e-324, -0.0, 0.3, -2.0]
    sim, offline = Simulation(BaseParameters(), 1000), MidpointIntegrator(BaseParameters(), 1e-3)
    refused = 0
    for _ in range(500):
        state = rng.choice(classes, size=9, p=[0.01, 0.01, 0.01, 0.01, 0.06, 0.1, 0.1, 0.1, 0.3, 0.3]).tolist()
        after = list(state)
        supplied, dissipated = offline.step(after, [0.0] * 6)
        sim.state = list(state)
        try:
            sim.step()
            kept = True
        except StepRefusedError:
            kept = False
        assert kept == within_bound(after, supplied, dissipated), state
        refused += not kept
    assert 20 < refused < 480  # both outcomes tested


@pytest.mark.parametrize('explicit', [False, True], ids=['unspecified', 'explicit-defaults'])
def test_with_the_new_parameters_at_their_defaults_the_run_is_the_models_bit_for_bit(explicit) -> None:
    """Coasting (the default watchdog) is today's zero torque: a run through a command, its expiry and a
    reset is the model's integrator and readout with friction b alone, step for step, to the bit."""
    from omnibase_model import StateReadout
    kwargs = dict(timeout_action='coast', brake_damping=0.05) if explicit else {}
    sim = Simulation(FRICTION, 1000, command_timeout=0.05, pose=(0.1, 0.2, 0.3), twist=(0.2, -0.1, 0.4), **kwargs)
    offline, readout = MidpointIntegrator(FRICTION, 1e-3), StateReadout(FRICTION)
    state, u = list(sim.state), [0.0] * 6
    assert not sim.braking
    sim.command([0.1, -0.2, 0.05])
    sim.latch()
    u = [0.0, 0.0, 0.0, 0.1, -0.2, 0.05]
    for k in range(300):
        if k == 200:
            sim.reset((0.0, 0.0, 0.0), (0.3, 0.0, 0.0))
            state = list(sim.state)
        expired = sim.step()
        assert expired == (k == 51)  # the step starting at age 51 ms > command_timeout
        if expired:
            u = [0.0] * 6
        energies = offline.step(state, u)
        assert sim.state == state and not sim.braking
        snap = sim.snapshot()
        assert snap.observed == readout.observe(state, u) and snap.torque == u[3:]
        assert energies[1] == 0.0 or snap.dissipated_energy > 0.0
