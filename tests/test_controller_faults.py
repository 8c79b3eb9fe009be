"""Faults around the installed controller, beside the installed simulator running free at real time.

- the controller killed mid-run: the simulator falls back to zero torque and keeps publishing;
- the controller stopped (SIGSTOP) for 1.5 s of sim time and continued: it resumes without a torque spike
  (the base kept its velocity under the simulator's zero torque, so the tracking error is small);
- the cmd_vel publisher (a teleop) falls silent, then is killed: the controller brakes within
  cmd_vel_timeout plus one period of the last command's stamp (judged on the stamps of
  controller_state).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from ros_harness import Collector, NodeProcess, spin_until

geometry_msgs = pytest.importorskip('geometry_msgs.msg')
from omnibase_msgs.msg import ControllerState, WheelTorqueCommand  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

pytestmark = pytest.mark.slow
RATE = 200  # Hz: the simulator's state rate and the controller's expected rate
PERIOD = 1.0 / RATE
CMD_VEL_TIMEOUT = 0.5
VX = 0.3
SETTLED_RATE_ERROR = 0.05  # rad/s per wheel: accelerated to VX and settled (wheel rates 3.75, -7.5, 3.75 rad/s)
STALL = 1.5  # s of sim time the controller is stopped for
RESUMED = 'joint_states resumed after'  # the controller's line for a gap in the stamps of the states it takes

TELEOP = """
import sys, threading, rclpy
from geometry_msgs.msg import TwistStamped
rclpy.init(args=['--ros-args', '-p', 'use_sim_time:=true'])
node = rclpy.create_node('fault_teleop')
pub = node.create_publisher(TwistStamped, 'cmd_vel', 10)
silent = threading.Event()
threading.Thread(target=lambda: (sys.stdin.readline(), silent.set()), daemon=True).start()
def tick():
    now = node.get_clock().now()
    if now.nanoseconds == 0 or silent.is_set():  # a line on stdin: silent from now on
        return
    msg = TwistStamped()
    msg.header.stamp = now.to_msg()
    msg.twist.linear.x = %r
    pub.publish(msg)
    print(now.nanoseconds, flush=True)
node.create_timer(0.05, tick)
rclpy.spin(node)
""" % VX


def stamp_of(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


@pytest.fixture
def start_base():
    """``start_base(cmd_vel_timeout, **physical)``: the simulator (free, real time) and the controller (on sim time)."""
    started = []

    def start(cmd_vel_timeout: float = CMD_VEL_TIMEOUT, **physical) -> tuple[NodeProcess, NodeProcess]:
        sim = NodeProcess('omnibase_sim', 'simulator', params={'publish_rate': RATE, **physical})
        control = NodeProcess('omnibase_control', 'controller', params={
            'use_sim_time': True, 'control_rate': float(RATE), 'cmd_vel_timeout': cmd_vel_timeout, **physical})
        started.extend((control, sim))
        return sim, control

    yield start
    for process in started:
        if process.running():
            os.killpg(process.process.pid, signal.SIGCONT)
            process.stop()


def drive(node) -> None:
    """Publish Twist(vx) at 20 Hz while the node spins."""
    publisher = node.create_publisher(geometry_msgs.Twist, 'cmd_vel', 10)
    msg = geometry_msgs.Twist(linear=geometry_msgs.Vector3(x=VX))
    node.create_timer(0.05, lambda: publisher.publish(msg))


def wait_for_loop(node, torques: Collector) -> None:
    assert spin_until(node, lambda: node.count_subscribers('cmd_vel') > 0 and len(torques) > 50, 30.0), \
        'the controller did not answer the simulator'


def settled(states: Collector, periods: int = 40) -> bool:
    """The last ``periods`` controller states track VX, each wheel within SETTLED_RATE_ERROR."""
    tail = states.messages[-periods:]
    return len(tail) == periods and all(abs(m.command.linear.x - VX) < 1e-9 and
                                        max(abs(e) for e in m.error) < SETTLED_RATE_ERROR for m in tail)


def test_controller_killed_the_simulator_falls_back_to_zero_torque(test_node, start_base) -> None:
    sim, control = start_base(wheel_friction=0.004)  # friction: a steady torque holds VX
    torques, joints = Collector(), Collector()
    test_node.create_subscription(WheelTorqueCommand, 'wheel_torque_cmd', torques, 1000)
    test_node.create_subscription(JointState, 'joint_states', joints, 1000)
    drive(test_node)
    wait_for_loop(test_node, torques)
    # applied torque in the newest states (a loaded controller may take a while to match cmd_vel)
    assert spin_until(test_node, lambda: any(abs(t) > 1e-3 for msg in joints.messages[-50:] for t in msg.effort),
                      10.0), 'no torque was applied'
    os.killpg(control.process.pid, signal.SIGKILL)
    control.wait(10)
    assert spin_until(test_node, lambda: 'zero torque' in sim.output(), 10.0), sim.output()
    count = len(joints)
    # the simulator keeps publishing, at zero torque (the newest states: the test may still be
    # reading states of before the fallback)
    assert spin_until(test_node, lambda: len(joints) > count + 100 and all(
        list(msg.effort) == [0.0, 0.0, 0.0] for msg in joints.messages[-50:]), 10.0), joints.messages[-1].effort
    assert sim.running()


def test_controller_stopped_and_continued_resumes_without_a_spike(test_node, start_base) -> None:
    # The command stays valid across the 1.5 s stop: what is under test is the step after the stall
    # (dt capped, the previous sample forgotten). With the usual timeout the last command is stale
    # when the controller goes on, and it brakes, rightly, until the Twists queued meanwhile are
    # taken; whether a state comes first is up to the delivery order (4 of 5 CI runs passed so).
    sim, control = start_base(cmd_vel_timeout=10.0)
    torques, states, joints = Collector(), Collector(), Collector()
    test_node.create_subscription(WheelTorqueCommand, 'wheel_torque_cmd', torques, 1000)
    test_node.create_subscription(ControllerState, 'controller_state', states, 1000)
    test_node.create_subscription(JointState, 'joint_states', joints, 1000)
    drive(test_node)
    wait_for_loop(test_node, torques)
    assert spin_until(test_node, lambda: settled(states) and len(joints) > 0, 10.0), \
        'the base did not settle at VX (or no joint_states came)'
    gaps = control.output().count(RESUMED)
    os.killpg(control.process.pid, signal.SIGSTOP)
    stopped_at = stamp_of(joints.messages[-1])  # the stall lasts STALL s of sim time from here
    assert spin_until(test_node, lambda: stamp_of(joints.messages[-1]) > stopped_at + STALL, 30.0)
    stopped = len(torques)
    os.killpg(control.process.pid, signal.SIGCONT)
    assert spin_until(test_node, lambda: len(torques) > stopped + 200, 10.0), 'the controller did not resume'
    # it was stopped: the controller saw the gap in the stamps of the states it took
    assert spin_until(test_node, lambda: control.output().count(RESUMED) > gaps, 10.0), control.output()
    resumed = np.array([msg.torque for msg in torques.messages[stopped:]])
    assert np.all(np.isfinite(resumed))
    assert np.max(np.abs(resumed)) < 0.25, f'torque spike on resume: {np.max(np.abs(resumed)):.3f} N m'
    assert control.running() and 'Traceback' not in control.output()


def test_teleop_killed_the_controller_brakes_within_the_timeout(test_node, start_base) -> None:
    sim, control = start_base()
    torques, states = Collector(), Collector()
    test_node.create_subscription(WheelTorqueCommand, 'wheel_torque_cmd', torques, 1000)
    test_node.create_subscription(ControllerState, 'controller_state', states, 10000)
    teleop = subprocess.Popen([sys.executable, '-c', TELEOP], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                              text=True, start_new_session=True)
    try:
        wait_for_loop(test_node, torques)
        assert spin_until(test_node, lambda: any(abs(m.command.linear.x - VX) < 1e-9 for m in states.messages), 10.0)
        spin_until(test_node, lambda: False, 1.0)
        # silent, alive, before it is killed: a writer killed (or stopped) at once can take its last
        # commands with it (DDS had not delivered them: the controller braked 0.15 s, once 0.35 s, early)
        teleop.stdin.write('silent\n')
        teleop.stdin.flush()
        silent = stamp_of(states.messages[-1])
        assert spin_until(test_node, lambda: stamp_of(states.messages[-1]) > silent + CMD_VEL_TIMEOUT + 0.1, 10.0)
    finally:
        os.killpg(teleop.pid, signal.SIGKILL)
        printed = teleop.communicate(timeout=10)[0].split()
    last = int(printed[-1]) * 1e-9  # the newest command stamp the teleop sent
    assert spin_until(test_node, lambda: states.messages and stamp_of(states.messages[-1]) > last + 1.5, 10.0)
    braking = next(m for m in states.messages if stamp_of(m) > last and m.command.linear.x < VX - 1e-9)
    assert stamp_of(braking) <= last + CMD_VEL_TIMEOUT + PERIOD + 1e-9, (stamp_of(braking), last)
    assert stamp_of(braking) > last + CMD_VEL_TIMEOUT - 0.05  # it held the command until its timeout
    assert states.messages[-1].command.linear.x == 0.0
    assert 'cmd_vel timed out' in control.output()
