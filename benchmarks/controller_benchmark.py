"""Controller node figures: latencies (median, p99) and CPU share at 200 Hz and 1 kHz.

    source env.sh && python benchmarks/controller_benchmark.py [--samples 300] [--seconds 10]

Transport: a same-run ping-pong of a JointState between this process and an echo process (raw
bytes both ways); half its median round trip is the one-way transport time the latency target adds.

Latency, both through two DDS hops between processes on this machine:

1. cmd_vel -> torque: joint states at 200 Hz (stamped with the wall clock) from this process, the
   controller stepping on each, acceleration limits off. Each sample publishes a Twist with a new
   vx and waits for the first controller_state whose command carries it (published right after
   the torque command of the same step: the latest step, redone with the command on its arrival).
   Target: half a period (2.5 ms) plus one one-way transport.
2. joint state -> torque: the controller in lockstep; each sample publishes a JointState stamped t
   and waits for the WheelTorqueCommand stamped t (round trip through DDS and the PID step).

CPU: for each rate the installed simulator runs free at real time with its state at that rate, the
controller (control_rate the same, both on sim time) steps on its states, and this process sends a
Twist at 20 Hz; the controller's user + system CPU time over the window (from /proc) divided by the
window is its share of one core; the achieved rate counts the controller_state stamps received
(the steps; a step redone with a cmd_vel that came after it repeats its stamp, counted apart).
Targets: 200 Hz at most 15 % of one core; 1 kHz at least 990 controller_state/s. The step cost is
WheelController.step alone, without ROS.

The machine has 2 cores shared with other work: the figures vary with the load (printed).
"""
from __future__ import annotations

import argparse
import os
import random
import statistics
import time
from pathlib import Path

import subprocess
import sys

import numpy as np
import rclpy
from geometry_msgs.msg import Twist, Vector3
from omnibase_msgs.msg import ControllerState, WheelTorqueCommand
from sensor_msgs.msg import JointState

from omnibase_control.velocity_commands import VelocityCommand
from omnibase_control.controller_parameters import CONTROLLER_PARAMETERS, command_limits, pid_gains
from omnibase_control.wheel_controller import WheelController
from omnibase_model import BaseParameters
from omnibase_ros.conversions import time_from_ns, time_to_ns
from omnibase_ros.processes import NodeProcess
from omnibase_sim.simulator_parameters import SIMULATOR_PARAMETERS
from omnibase_ros.spinning import spin_until

JOINTS = ['wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint']
TICKS_PER_SECOND = os.sysconf('SC_CLK_TCK')


def percentiles(samples: list[float]) -> str:
    ordered = sorted(samples)
    p99 = ordered[min(len(ordered) - 1, round(0.99 * (len(ordered) - 1)))]
    return f'median {1e3 * statistics.median(ordered):.2f} ms, p99 {1e3 * p99:.2f} ms (n = {len(ordered)})'


ECHO = """
import rclpy
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node('controller_benchmark_echo')
pong = node.create_publisher(JointState, 'pong', 10)
node.create_subscription(JointState, 'ping', pong.publish, 10, raw=True)
try:
    rclpy.spin(node)
except KeyboardInterrupt:
    pass
"""


def transport_round_trips(node, samples: int) -> list[float]:
    """Round trips (s) of a JointState to an echo process and back."""
    answers: list[float] = []
    node.create_subscription(JointState, 'pong', lambda data: answers.append(time.perf_counter()), 10, raw=True)
    ping = node.create_publisher(JointState, 'ping', 10)
    echo = subprocess.Popen([sys.executable, '-c', ECHO], start_new_session=True)
    try:
        assert spin_until(node, lambda: ping.get_subscription_count() > 0 and node.count_publishers('pong') > 0, 30.0)
        msg = JointState(name=JOINTS, position=[0.0] * 3, velocity=[0.1, -0.2, 0.1], effort=[0.0] * 3)
        trips = []
        for k in range(samples + 20):
            seen = len(answers)
            sent = time.perf_counter()
            ping.publish(msg)
            if spin_until(node, lambda: len(answers) > seen, 2.0) and k >= 20:
                trips.append(answers[seen] - sent)
        return trips
    finally:
        os.killpg(echo.pid, 2)
        echo.wait(10)


def command_latency(node, samples: int) -> list[float]:
    states: list[tuple[float, float]] = []
    node.create_subscription(ControllerState, 'controller_state',
                             lambda m: states.append((time.perf_counter(), m.command.linear.x)), 100)
    cmd = node.create_publisher(Twist, 'cmd_vel', 10)
    joints = node.create_publisher(JointState, 'joint_states', 10)

    def publish_state() -> None:
        rest = JointState(name=JOINTS, position=[0.0] * 3, velocity=[0.0] * 3)
        rest.header.stamp = node.get_clock().now().to_msg()
        joints.publish(rest)

    node.create_timer(0.005, publish_state)
    with NodeProcess('omnibase_control', 'controller', params={
            'cmd_vel_type': 'twist', 'max_linear_acceleration': 1e4, 'max_angular_acceleration': 1e5}):
        assert spin_until(node, lambda: node.count_subscribers('cmd_vel') > 0 and len(states) > 20, 30.0)
        latencies = []
        for i in range(samples):
            vx = 0.1 + 0.0001 * (i % 2000)
            seen = len(states)
            sent = time.perf_counter()
            cmd.publish(Twist(linear=Vector3(x=vx)))
            if spin_until(node, lambda: any(abs(v - vx) < 1e-12 for _, v in states[seen:]), 2.0):
                latencies.append(next(t for t, v in states[seen:] if abs(v - vx) < 1e-12) - sent)
            spin_until(node, lambda: False, random.uniform(0.0, 0.005))  # decorrelate from the timer
        return latencies


def joint_state_latency(node, samples: int) -> list[float]:
    answers: dict[int, float] = {}
    node.create_subscription(WheelTorqueCommand, 'wheel_torque_cmd',
                             lambda m: answers.__setitem__(time_to_ns(m.header.stamp), time.perf_counter()), 100)
    joints = node.create_publisher(JointState, 'joint_states', 10)
    with NodeProcess('omnibase_control', 'controller', params={'lockstep': True, 'cmd_vel_type': 'twist'}):
        assert spin_until(node, lambda: node.count_subscribers('joint_states') > 0
                          and node.count_publishers('wheel_torque_cmd') > 0, 30.0)
        latencies = []
        for k in range(samples + 20):
            stamp = (k + 1) * 5_000_000
            msg = JointState(name=JOINTS, position=[0.0] * 3, velocity=[0.1, -0.2, 0.1])
            msg.header.stamp = time_from_ns(stamp)
            sent = time.perf_counter()
            joints.publish(msg)
            if spin_until(node, lambda: stamp in answers, 2.0) and k >= 20:  # the first ones warm up
                latencies.append(answers[stamp] - sent)
        return latencies


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process (s), from /proc/<pid>/stat."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS_PER_SECOND


def node_share(rate: float, seconds: float, clock_period_steps: int = 1) -> tuple[float, float, float, float]:
    """(CPU share of one core, steps/s, steps redone/s, joint_states/s) at ``rate`` beside the free-running
    simulator, the steps counted by the controller_state stamps.

    ``clock_period_steps``: the simulator's /clock every that many physics steps (1: every step, its default).
    """
    node = rclpy.create_node(f'controller_cpu_benchmark_{int(rate)}')
    states, joints = [], []
    node.create_subscription(ControllerState, 'controller_state', lambda data: states.append(data[4:12]), 1000,
                             raw=True)  # the CDR of header.stamp: a step redone with a late cmd_vel repeats it
    node.create_subscription(JointState, 'joint_states', joints.append, 1000, raw=True)
    cmd = node.create_publisher(Twist, 'cmd_vel', 10)
    node.create_timer(0.05, lambda: cmd.publish(Twist(linear=Vector3(x=0.2), angular=Vector3(z=0.3))))
    try:
        with NodeProcess('omnibase_sim', 'simulator', params={'publish_rate': int(rate),
                                                              'clock_period_steps': clock_period_steps}), \
                NodeProcess('omnibase_control', 'controller', params={
                    'control_rate': rate, 'cmd_vel_type': 'twist', 'use_sim_time': True}) as proc:
            spin_until(node, lambda: len(states) >= 50, 30.0)
            spin_until(node, lambda: False, 1.0)  # warm up
            cpu0, wall0, count0, joints0 = cpu_seconds(proc.process.pid), time.monotonic(), len(states), len(joints)
            spin_until(node, lambda: False, seconds)
            cpu1, wall1, count1, joints1 = cpu_seconds(proc.process.pid), time.monotonic(), len(states), len(joints)
    finally:
        node.destroy_node()
    window, steps = wall1 - wall0, len(set(states[count0:count1]))
    return (cpu1 - cpu0) / window, steps / window, (count1 - count0 - steps) / window, (joints1 - joints0) / window


PHYSICS_RATE = next(spec.default for spec in SIMULATOR_PARAMETERS if spec.name == 'physics_rate')  # Hz


def step_cost(steps: int = 5000) -> float:
    """Mean wall time of one WheelController.submit + step with the default parameters (s)."""
    values = {spec.name: spec.default for spec in CONTROLLER_PARAMETERS}
    controller = WheelController(BaseParameters(), pid_gains(values), limits=command_limits(values),
                                 torque_limit=values['max_wheel_torque'],
                                 derivative_time_constant=values['derivative_time_constant'])
    rates = np.array([0.1, -0.2, 0.1])
    start = time.perf_counter()
    for k in range(steps):
        now = k * 5_000_000
        controller.submit(VelocityCommand(now, 'base_link', (0.2, 0.0, 0.3)), now)
        controller.step(rates, now, 0.0, 0.005)
    return (time.perf_counter() - start) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--samples', type=int, default=300, help='latency samples of each kind')
    parser.add_argument('--seconds', type=float, default=10.0, help='CPU window at each rate (s)')
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(101 + os.getpid() % 100))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_LOG_DIR', str(Path(__file__).resolve().parents[1] / 'ros2_ws' / 'log' / 'benchmarks'))
    print(f'one control step (WheelController, no ROS): {1e6 * step_cost():.0f} us')
    rclpy.init()
    try:
        node = rclpy.create_node('controller_benchmark_transport')
        trips = transport_round_trips(node, args.samples)
        print(f'transport ping-pong (JointState, round trip):           {percentiles(trips)}; '
              f'one way {1e3 * statistics.median(trips) / 2:.2f} ms')
        node.destroy_node()
        node = rclpy.create_node('controller_benchmark_command')
        latency = command_latency(node, args.samples)
        target = 2.5e-3 + statistics.median(trips) / 2
        print(f'cmd_vel -> first torque command reflecting it (200 Hz):   {percentiles(latency)}; target median '
              f'<= {1e3 * target:.2f} ms: {"met" if statistics.median(latency) <= target else "NOT met"}')
        node.destroy_node()
        node = rclpy.create_node('controller_benchmark_lockstep')
        print(f'joint state -> its torque command (lockstep):                 {percentiles(joint_state_latency(node, args.samples))}')
        node.destroy_node()
        for rate, clock_steps in ((200.0, 1), (200.0, PHYSICS_RATE // 200), (1000.0, 1)):
            share, achieved, redone, fed = node_share(rate, args.seconds, clock_steps)
            print(f'controller node at {rate:6.0f} Hz beside the simulator (/clock every {clock_steps} physics '
                  f'steps): {100 * share:5.1f} % of one core, {achieved:6.1f} controller_state/s received for '
                  f'{fed:6.1f} joint_states/s, and {redone:4.1f}/s of steps redone with a cmd_vel '
                  f'(load average {os.getloadavg()[0]:.1f})')
    finally:
        rclpy.try_shutdown()
    print(f'load average: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores')


if __name__ == '__main__':
    main()
