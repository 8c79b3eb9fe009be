"""The demo as on a real base (``--hardware-like``): wheel odometry, array torques, quantised, noisy and
delayed joint states, against the same scenario run clean.

The figures the issue asks for: the odometry's drift against the simulator's truth, tracking within
20 % of the clean run, no sustained oscillation (torques and V bounded), and identify on such a bag.
"""
from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import pytest
import yaml

from ros_harness import executable

pytest.importorskip('rclpy')

pytestmark = pytest.mark.slow  # each run starts the nodes and drives a scenario in real time


def _demo(folder: Path, scenario: str, *options: str) -> dict:
    """Run the installed demo; its metrics.json, the run's parameters and what it printed."""
    result = subprocess.run([str(executable('omnibase_bringup', 'demo')), '--scenario', scenario, '--output',
                             str(folder), *options], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return {'metrics': json.loads((folder / 'analysis' / 'metrics.json').read_text()),
            'parameters': yaml.safe_load((folder / 'parameters.yaml').read_text()), 'stdout': result.stdout}


@pytest.fixture(scope='module')
def square_runs(tmp_path_factory) -> tuple[dict, dict, Path]:
    folder = tmp_path_factory.mktemp('square')
    clean = _demo(folder / 'clean', 'square', '--real-time')
    hardware = _demo(folder / 'hardware', 'square', '--hardware-like')
    return clean, hardware, folder / 'hardware' / 'bag'


def _yaw_rate_quantum(parameters: dict) -> float:
    """rad/s: the chassis yaw rate of one encoder count on one wheel over one joint-state period, r/(3L) of
    that wheel rate (wz = r/(3L) sum Omega_i for the paper's layout)."""
    simulator = parameters['/**/simulator']['ros__parameters']
    from omnibase_model import BaseParameters
    base = BaseParameters()
    wheel_rate = 2.0 * math.pi / simulator['encoder_resolution'] * simulator['publish_rate']
    return base.wheel_radius * wheel_rate / (3.0 * base.base_radius)


def test_the_odometry_drifts_less_than_a_centimetre_on_the_square(square_runs) -> None:
    _, hardware, _ = square_runs
    drift = hardware['metrics']['odometry_drift']
    assert drift['samples'] > 1000
    assert drift['max_position_error'] < 0.01 and drift['max_yaw_error'] < 0.01
    assert 'odometry drift against ground_truth/odom' in hardware['stdout']


def test_tracking_stays_within_twenty_percent_of_the_clean_run(square_runs) -> None:
    """vx, vy as clean within 20 %; the square does not turn (clean wz 0), so wz is held to the encoder's
    resolution: under 1.5 yaw-rate quanta (a ringing loop, as with 10 ms held commands, gave 6 quanta)."""
    clean, hardware, _ = square_runs
    clean_rms, rms = clean['metrics']['velocity_tracking'], hardware['metrics']['velocity_tracking']
    for axis in ('rms_vx', 'rms_vy'):
        assert abs(rms[axis] - clean_rms[axis]) <= 0.2 * clean_rms[axis], axis
    assert clean_rms['rms_wz'] < 1e-6
    assert rms['rms_wz'] < 1.5 * _yaw_rate_quantum(hardware['parameters'])


def test_torques_and_v_stay_bounded(square_runs) -> None:
    """No sustained oscillation: V never rises 20 % above the clean run's largest, the torques saturate in
    under 1 % of the steps, and the energy balance still closes."""
    from omnibase_bag.reader import BagReader
    from omnibase_bag.series import read_series
    clean, hardware, bag = square_runs
    state = read_series(BagReader(bag)).get('controller_state')
    clean_state = read_series(BagReader(bag.parent.parent / 'clean' / 'bag')).get('controller_state')
    limit = 1.0  # N m, the controller's default max_wheel_torque
    assert (abs(state['torque']) >= limit * (1 - 1e-9)).mean() < 0.01
    assert state['lyapunov'].max() <= 1.2 * clean_state['lyapunov'].max()
    assert hardware['metrics']['energy_balance']['max_abs_residual'] < 1e-9


def test_identify_on_a_hardware_like_run_is_within_five_percent(tmp_path: Path) -> None:
    """The identify scenario under the same sensors: m_b and I_b within 5 %.  J_r adds 3 J_r/(2 r^2) =
    0.28 kg to the 11.28 kg moved (2.5 %): its standard error here is about 7 % (3 runs: +4.8, -1.0,
    +0.6 %), so it is held to 3 standard errors."""
    from omnibase_bag.identify_bag import identify_bag
    from omnibase_model import BaseParameters
    _demo(tmp_path / 'identify', 'identify', '--hardware-like')
    simulated = BaseParameters()
    result = identify_bag(tmp_path / 'identify' / 'bag', simulated=simulated)
    m_b, i_b, j_r, _ = result.estimate.values.tolist()
    assert abs(m_b / simulated.base_mass - 1.0) < 0.05 and abs(i_b / simulated.base_inertia - 1.0) < 0.05
    assert abs(j_r / simulated.wheel_inertia - 1.0) < 0.20


def test_the_brake_watchdog_stops_the_base_as_the_damping_predicts(test_node) -> None:
    """The controller killed while driving at 0.3 m/s on the hardware wiring: the simulator holds the last
    torque for command_timeout, then brakes.  With b = 0 the brake is the only dissipation, so the first
    energy sample dissipating marks it; from there the planar speed decays as exp(-t / tau),
    tau = M11 r^2 / (1.5 c) with M11 = m_b + 3 J_r / (2 r^2) (E^T c E on a translation), and the path
    until rest is |v_b| tau."""
    from geometry_msgs.msg import Twist, Vector3
    from nav_msgs.msg import Odometry
    from omnibase_bringup.hardware import CONTROLLER_ON_HARDWARE, simulated_hardware
    from omnibase_model import BaseParameters
    from omnibase_msgs.msg import EnergyState
    from ros_harness import Collector, NodeProcess, spin_until
    import numpy as np
    import os
    import signal
    simulator_parameters = simulated_hardware()
    assert simulator_parameters['command_timeout_action'] == 'brake'
    c = simulator_parameters['brake_damping']
    base = BaseParameters()
    r = base.wheel_radius
    tau = (base.base_mass + 1.5 * base.wheel_inertia / r**2) * r**2 / (1.5 * c)
    truth, energy = Collector(), Collector()
    test_node.create_subscription(Odometry, 'ground_truth/odom', truth, 10000)
    test_node.create_subscription(EnergyState, 'energy', energy, 10000)
    publisher = test_node.create_publisher(Twist, 'cmd_vel', 10)
    test_node.create_timer(0.05, lambda: publisher.publish(Twist(linear=Vector3(x=0.3))))
    with NodeProcess('omnibase_sim', 'simulator', params={**simulator_parameters, 'publish_rate': 200}) as sim, \
            NodeProcess('omnibase_control', 'controller', params={
                'use_sim_time': True, 'control_rate': 200.0, **CONTROLLER_ON_HARDWARE}) as control:
        def cruising() -> bool:
            tail = truth.messages[-100:]
            return len(tail) == 100 and all(abs(m.twist.twist.linear.x - 0.3) < 0.01 for m in tail)
        assert spin_until(test_node, cruising, 60.0), 'the base did not reach 0.3 m/s'
        os.killpg(control.process.pid, signal.SIGKILL)
        control.wait(10)
        assert spin_until(test_node, lambda: 'braked' in sim.output(), 10.0), sim.output()

        def at_rest() -> bool:
            return bool(truth.messages) and math.hypot(truth.messages[-1].twist.twist.linear.x,
                                                       truth.messages[-1].twist.twist.linear.y) < 1e-5
        assert spin_until(test_node, at_rest, 20.0), 'the base did not stop'
    braked = next(m for m in energy.messages if m.dissipated_power > 0.0)
    start = braked.header.stamp.sec * 10**9 + braked.header.stamp.nanosec
    after = [m for m in truth.messages if m.header.stamp.sec * 10**9 + m.header.stamp.nanosec >= start]
    speed = math.hypot(after[0].twist.twist.linear.x, after[0].twist.twist.linear.y)
    points = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for m in after])
    path = float(np.sum(np.hypot(*np.diff(points, axis=0).T)))
    assert speed > 0.1  # moving when braked (the held last torque, its chatter included, acts for 0.1 s)
    assert abs(path / (speed * tau) - 1.0) < 0.05, (path, speed, tau)
