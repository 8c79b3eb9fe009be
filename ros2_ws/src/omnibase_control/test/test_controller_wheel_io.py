"""The installed controller as a real base runs it: odometry from the wheels, array torques, the emergency stop.

The plant is the model's integrator played over ROS in lockstep (conftest's LockstepPlant), so every
figure is judged by stamp against the plant's exact state.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import TwistStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from omnibase_msgs.msg import ControllerState  # noqa: E402
from omnibase_msgs.srv import ResetState  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Bool, Float64MultiArray  # noqa: E402

from omnibase_ros.conversions import quaternion_to_yaw, time_from_ns, time_to_ns  # noqa: E402
from omnibase_ros.processes import NodeProcess  # noqa: E402
from ros_harness import Collector, call_until_answered, spin_until  # noqa: E402

pytestmark = pytest.mark.slow  # starts processes

SECOND = 1_000_000_000


def _stamped(t_ns: int, frame: str, velocity) -> TwistStamped:
    msg = TwistStamped()
    msg.header.stamp, msg.header.frame_id = time_from_ns(t_ns), frame
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.angular.z = (float(v) for v in velocity)
    return msg


def _schedule(t_ns: int) -> tuple[str, tuple[float, float, float]]:
    """A turn in the chassis frame, then a straight line in the fixed frame while spinning."""
    return ('base_link', (0.3, -0.1, 0.8)) if t_ns < SECOND else ('odom', (0.2, 0.15, 1.2))


@pytest.fixture
def wheel_io_controller():
    """The installed controller in lockstep with its odometry from the wheels on ``wheel_odom``."""
    started = []

    def start(**params) -> NodeProcess:
        process = NodeProcess('omnibase_control', 'controller', remaps={'odom': 'wheel_odom'},
                              params={'lockstep': True, 'publish_odom': True, **params})
        started.append(process)
        return process

    yield start
    for process in started:
        process.stop()


def test_wheel_odometry_follows_the_base_and_turns_its_fixed_frame_commands(
        test_node, wheel_io_controller, lockstep_plant, output_waiter) -> None:
    """From the wheel angles: within 1e-6 m and rad of the plant at every stamp over 2 s of a turn and a spin
    (a twist constant over each period but for the torque's own change), and the fixed-frame leg goes straight."""
    process = wheel_io_controller()
    odometry = Collector()
    test_node.create_subscription(Odometry, 'wheel_odom', odometry, QoSProfile(depth=1000))
    publisher = test_node.create_publisher(TwistStamped, 'cmd_vel', 10)
    assert output_waiter(process, 'odom from the wheel positions'), process.output()
    assert output_waiter(process, 'lockstep: 1 stamped cmd_vel publisher'), process.output()
    plant = lockstep_plant()
    plant.wait_for_controller()
    assert spin_until(test_node, lambda: test_node.count_publishers('wheel_odom') == 1, 20.0)
    plant.advance(400, on_clock=lambda t: publisher.publish(_stamped(t, *_schedule(t))))
    assert spin_until(test_node, lambda: any(time_to_ns(m.header.stamp) == plant.history[-1][0]
                                             for m in odometry.messages), 10.0)
    truth = {t: state for t, state, _ in plant.history}
    compared = 0
    for message in odometry.messages:
        state = truth.get(time_to_ns(message.header.stamp))
        if state is None:
            continue
        pose = message.pose.pose
        assert abs(pose.position.x - state[0]) < 1e-6 and abs(pose.position.y - state[1]) < 1e-6
        assert abs(math.remainder(quaternion_to_yaw(pose.orientation) - state[2], 2 * math.pi)) < 1e-6
        assert (message.header.frame_id, message.child_frame_id) == ('odom', 'base_link')
        compared += 1
    assert compared == len(plant.history) == 400
    late = [state for t, state, _ in plant.history if t >= 1.5 * SECOND]  # the fixed-frame leg, settled
    qdot = np.array([s[3:6] for s in late]) / plant.params.mass_matrix_diagonal
    np.testing.assert_allclose(qdot, np.tile([0.2, 0.15, 1.2], (len(late), 1)), atol=0.02)
    assert 'odom publisher' not in process.output()  # no subscription to odom: nothing to match


def test_reset_odometry_puts_the_pose_and_refuses_a_velocity(test_node, wheel_io_controller, lockstep_plant) -> None:
    wheel_io_controller()
    odometry = Collector()
    test_node.create_subscription(Odometry, 'wheel_odom', odometry, QoSProfile(depth=1000))
    client = test_node.create_client(ResetState, 'reset_odometry')
    assert client.wait_for_service(timeout_sec=20.0)
    plant = lockstep_plant()
    plant.wait_for_controller()
    plant.advance(10)
    request = ResetState.Request(x=2.0, y=-1.0, yaw=0.5)
    answer = call_until_answered(test_node, lambda: client.call_async(request))
    assert answer.success, answer.message
    assert spin_until(test_node, lambda: odometry.messages and odometry.messages[-1].pose.pose.position.x == 2.0, 5.0)
    last = odometry.messages[-1].pose.pose
    assert (last.position.y, quaternion_to_yaw(last.orientation)) == pytest.approx((-1.0, 0.5), abs=1e-15)
    bad = ResetState.Request(x=0.0, y=0.0, yaw=0.0)
    bad.twist.linear.x = 0.1
    assert not call_until_answered(test_node, lambda: client.call_async(bad)).success
    assert not call_until_answered(test_node, lambda: client.call_async(ResetState.Request(x=math.nan))).success


def test_the_emergency_stop_brakes_holds_and_needs_a_release_and_a_fresh_command(
        test_node, controller, lockstep_plant, output_waiter) -> None:
    """Over ROS, in lockstep: true brakes the base from 0.5 m/s to rest and then holds zero torque while the
    teleop goes on sending; /diagnostics says so; false alone moves nothing; a command after it drives."""
    process = controller(lockstep=True, cmd_vel_type='twist_stamped')
    stop = test_node.create_publisher(Bool, 'emergency_stop', 10)
    diagnostics = Collector()
    test_node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics, 50)
    publisher = test_node.create_publisher(TwistStamped, 'cmd_vel', 10)
    assert output_waiter(process, 'lockstep: 1 stamped cmd_vel publisher'), process.output()
    assert spin_until(test_node, lambda: stop.get_subscription_count() == 1, 20.0)
    plant = lockstep_plant()
    plant.wait_for_controller()
    drive = lambda t: publisher.publish(_stamped(t, 'base_link', (0.5, 0.0, 0.0)))  # noqa: E731
    plant.advance(200, on_clock=drive)
    assert plant.twist()[0] == pytest.approx(0.5, abs=0.01)
    stop.publish(Bool(data=True))
    assert output_waiter(process, 'emergency stop: braking'), process.output()
    plant.advance(300, on_clock=drive)  # 1.5 s: the teleop keeps driving
    torques = [torque for _, _, torque in plant.history[-100:]]
    assert all(t == [0.0, 0.0, 0.0] for t in torques)  # at rest, zero output
    assert abs(plant.twist()[0]) < 0.01
    assert spin_until(test_node, lambda: any(s.level == DiagnosticStatus.WARN and 'emergency stop' in s.name
                                             for m in diagnostics.messages for s in m.status), 5.0)
    stop.publish(Bool(data=False))
    assert output_waiter(process, 'emergency stop released'), process.output()
    plant.advance(40)  # no command: still stopped
    assert all(torque == [0.0, 0.0, 0.0] for _, _, torque in plant.history[-40:])
    plant.advance(200, on_clock=drive)
    assert plant.twist()[0] == pytest.approx(0.5, abs=0.01)


def test_array_torques_go_out_in_joint_order(test_node, controller, output_waiter) -> None:
    """torque_output float64_array, free running: every joint state's torque as a Float64MultiArray on
    effort_controller/commands, the same three values controller_state reports for it."""
    process = controller(torque_output='float64_array')
    arrays, states = Collector(), Collector()
    test_node.create_subscription(Float64MultiArray, 'effort_controller/commands', arrays, 100)
    test_node.create_subscription(ControllerState, 'controller_state', states, 100)
    joints = test_node.create_publisher(JointState, 'joint_states', 10)
    publisher = test_node.create_publisher(TwistStamped, 'cmd_vel', 10)
    assert output_waiter(process, 'torques as float64_array on /effort_controller/commands'), process.output()
    assert spin_until(test_node, lambda: joints.get_subscription_count() == 1 and publisher.get_subscription_count()
                      and test_node.count_publishers('effort_controller/commands') == 1, 20.0)
    now = test_node.get_clock().now().nanoseconds
    publisher.publish(_stamped(now, 'base_link', (0.2, 0.0, 0.0)))
    for k in range(20):
        state = JointState(name=['wheel_1_joint', 'wheel_2_joint', 'wheel_3_joint'], position=[0.0] * 3,
                           velocity=[0.1 * k, -0.05 * k, 0.0])
        state.header.stamp = time_from_ns(now + k * 5_000_000)
        joints.publish(state)
        assert spin_until(test_node, lambda: len(states.messages) > k and len(arrays.messages) > k, 5.0)
    assert [list(a.data) for a in arrays.messages[-5:]] == [list(s.torque) for s in states.messages[-5:]]


def test_lockstep_with_array_torques_is_refused_at_start() -> None:
    with NodeProcess('omnibase_control', 'controller', params={'lockstep': True, 'torque_output': 'float64_array'}) \
            as process:
        assert process.wait(20.0) == 2
        assert 'float64_array carries no stamp' in process.output()
