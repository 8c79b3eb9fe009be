"""The generated URDF, read by an independent URDF library (yourdfpy), is the base of E (1).

Wheel positions and axes are checked against E by another route than the one the generator
takes: the rim velocity that rigid-body motion of the parsed geometry gives each wheel equals
r E eta; the wheel transforms on /tf equal yourdfpy's forward kinematics, and their CDR bytes
equal rosbags' serialisation of the same TFMessage.
"""
from __future__ import annotations

import io
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

yourdfpy = pytest.importorskip('yourdfpy')

from omnibase_model import BaseParameters, wheel_matrix  # noqa: E402
from omnibase_ros.transforms import TransformMessage, parse_joints  # noqa: E402
from omnibase_sim.description import urdf, wheel_joints  # noqa: E402
from omnibase_ros.contract import WHEEL_JOINTS  # noqa: E402
from omnibase_sim.messages import StateMessages  # noqa: E402
from omnibase_sim.simulation import Simulation  # noqa: E402

CASES = [
    pytest.param(BaseParameters(), '', id='defaults'),
    pytest.param(BaseParameters(wheel_radius=0.05, base_radius=0.21, base_mass=20.0), 'robot1/', id='robot1'),
    pytest.param(BaseParameters(first_wheel_angle=0.4, wheel_axis_directions=(-1, 1, -1)), 'other/', id='other-layout'),
]
Z = np.array([0.0, 0.0, 1.0])


def _load(params: BaseParameters, prefix: str):
    return yourdfpy.URDF.load(io.StringIO(urdf(params, prefix)), load_meshes=False, load_collision_meshes=False)


@pytest.mark.parametrize(('params', 'prefix'), CASES)
def test_joints_are_the_wheels_of_joint_states(params: BaseParameters, prefix: str) -> None:
    robot = _load(params, prefix)
    assert robot.validate()
    assert robot.base_link == prefix + 'base_link'
    assert robot.actuated_joint_names == [prefix + name for name in WHEEL_JOINTS]
    for name in robot.actuated_joint_names:
        joint = robot.joint_map[name]
        assert joint.type == 'continuous'
        assert joint.parent == prefix + 'base_link'
        assert joint.child == name.replace('_joint', '_link')
        assert len(robot.link_map[joint.child].visuals) > 2  # hub, spoke, rollers: the turning shows


@pytest.mark.parametrize(('params', 'prefix'), CASES)
def test_wheel_positions_and_axes_are_those_of_e(params: BaseParameters, prefix: str) -> None:
    robot = _load(params, prefix)
    r, L = params.wheel_radius, params.base_radius
    E = wheel_matrix(params)
    for i, name in enumerate(robot.actuated_joint_names):
        joint = robot.joint_map[name]
        position = joint.origin[:3, 3]
        axis = joint.origin[:3, :3] @ joint.axis
        assert position[2] == pytest.approx(r)  # axle at wheel height over base_link on the ground
        assert math.hypot(position[0], position[1]) == pytest.approx(L)
        angle = math.degrees(params.first_wheel_angle) + 120.0 * i  # -30, 90, 210 degrees in the paper
        assert math.degrees(math.atan2(position[1], position[0])) == pytest.approx((angle + 180.0) % 360.0 - 180.0)
        # a positive spin about the axis rolls the wheel centre along a x z: the drive direction d_i
        np.testing.assert_allclose(np.cross(axis, Z)[:2], r * E[i, :2], atol=1e-15)
        assert axis[2] == 0.0

    rng = np.random.default_rng(3)
    for eta in rng.uniform(-2.0, 2.0, (20, 3)):
        rates = []
        for name in robot.actuated_joint_names:
            joint = robot.joint_map[name]
            p, axis = joint.origin[:3, 3], joint.origin[:3, :3] @ joint.axis
            centre_velocity = np.array([eta[0], eta[1], 0.0]) + np.cross([0.0, 0.0, eta[2]], p)
            rates.append(centre_velocity @ np.cross(axis, Z) / r)  # rolling without slip along d_i
        np.testing.assert_allclose(rates, E @ eta, rtol=1e-12, atol=1e-12)  # Omega_r = E eta (1)


@pytest.mark.parametrize(('params', 'prefix'), CASES)
def test_wheel_transforms_equal_the_forward_kinematics(params: BaseParameters, prefix: str) -> None:
    robot = _load(params, prefix)
    joints = wheel_joints(params, prefix)
    assert parse_joints(urdf(params, prefix)) == joints  # what robot_description carries, bit for bit
    rng = np.random.default_rng(5)
    for angles in rng.uniform(-20.0, 20.0, (10, 3)):
        robot.update_cfg(dict(zip(robot.actuated_joint_names, angles)))
        for joint, angle in zip(joints, angles):
            expected = robot.get_transform(joint.child, joint.parent)
            np.testing.assert_allclose(joint.xyz, expected[:3, 3], atol=1e-15)
            q = joint.rotation(angle)
            assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)  # from_quat would normalise it
            np.testing.assert_allclose(Rotation.from_quat(q).as_matrix(), expected[:3, :3], atol=1e-14)


def test_tf_message_with_wheels_equals_rosbags_serialisation() -> None:
    """tf2_msgs is not in the PyPI wheels: rosbags' own CDR serialiser is the reference."""
    typesys = pytest.importorskip('rosbags.typesys')
    typestore = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    t = typestore.types
    params = BaseParameters()
    joints = wheel_joints(params, 'robot/')
    messages = StateMessages('robot/', [0.0] * 6, [0.0] * 6, joints)
    sim = Simulation(params, 1000, pose=(0.5, -1.5, 2.0), twist=(0.3, -0.2, 1.0))
    for _ in range(300):
        sim.step()
    snap = sim.snapshot()
    sec, nanosec = divmod(snap.time_ns, 1_000_000_000)

    def stamped(parent: str, child: str, xyz, q):
        return t['geometry_msgs/msg/TransformStamped'](
            header=t['std_msgs/msg/Header'](stamp=t['builtin_interfaces/msg/Time'](sec=sec, nanosec=nanosec),
                                            frame_id=parent),
            child_frame_id=child,
            transform=t['geometry_msgs/msg/Transform'](
                translation=t['geometry_msgs/msg/Vector3'](x=xyz[0], y=xyz[1], z=xyz[2]),
                rotation=t['geometry_msgs/msg/Quaternion'](x=q[0], y=q[1], z=q[2], w=q[3])))

    x, y, yaw = snap.pose
    yaw_quaternion = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    transforms = [stamped('robot/odom', 'robot/base_link', (x, y, 0.0), yaw_quaternion)]
    transforms += [stamped(j.parent, j.child, j.xyz, j.rotation(a)) for j, a in zip(joints, snap.wheel_angles)]
    expected = typestore.serialize_cdr(t['tf2_msgs/msg/TFMessage'](transforms=transforms), 'tf2_msgs/msg/TFMessage')
    assert messages.serialize(snap).transform == bytes(expected)
    assert TransformMessage('robot/odom', 'robot/base_link', joints).pack(
        sec, nanosec, x, y, math.sin(yaw / 2), math.cos(yaw / 2), snap.wheel_angles) == bytes(expected)


@pytest.mark.parametrize(('text', 'reason'), [
    pytest.param('<robot', 'not XML', id='truncated'),
    pytest.param('<robot><joint name="j" type="continuous"><parent link="a"/></joint></robot>',
                 "joint 'j' has no parent or child", id='no-child'),
    pytest.param('<robot><joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
                 '<axis xyz="0 0 0"/></joint></robot>', 'no usable axis', id='zero-axis'),
    pytest.param('<robot><joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                 '<origin xyz="nan 0 0"/></joint></robot>', 'not finite', id='nan-origin'),
    pytest.param('<robot><joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
                 '<origin rpy="1 2"/></joint></robot>', 'not three numbers', id='short-rpy'),
])
def test_bad_descriptions_are_refused_in_one_line(text: str, reason: str) -> None:
    with pytest.raises(ValueError, match=reason) as error:
        parse_joints(text)
    assert '\n' not in str(error.value)
