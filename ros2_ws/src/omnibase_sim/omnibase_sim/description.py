"""The base's URDF (``robot_description``), generated from the parameters the simulator integrates.

Geometry from the wheel layout that E of (1) is built from (:func:`omnibase_model.wheel_mounts`):
wheel i sits at the angle alpha_i (the paper's -30, 90, 210 degrees) at distance L from the
centre, and spins about the inward radial axis -s_i (cos alpha_i, sin alpha_i, 0), whose cross
product with the ground normal z is s_i d_i: a positive joint rate rolls the wheel along s_i d_i,
as row i of E says.  ``base_link`` lies on the ground under the centre (odom -> base_link has
z = 0), the wheel axles at height r.

Each wheel joint frame is the parent turned by alpha_i about z (its x axis points outwards), so
the joint axis is (-s_i, 0, 0) there.  Visuals: a chassis disc with a nose on +x, and per wheel a hub,
a coloured spoke and rollers on the rim, so that the wheel's rotation shows.  Links and joints
carry ``frame_prefix``, as the simulator's joint_states and frames do (robot_state_publisher then
runs with an empty frame_prefix).
"""
from __future__ import annotations

import math

from omnibase_model import BaseParameters, sin_cos, wheel_mounts
from omnibase_ros.contract import CHASSIS_FRAME, WHEEL_JOINTS, wheel_link
from omnibase_ros.transforms import Joint

__all__ = ['ROLLERS_PER_WHEEL', 'urdf', 'wheel_joints']

ROLLERS_PER_WHEEL = 10


def wheel_joints(params: BaseParameters, frame_prefix: str = '') -> tuple[Joint, ...]:
    """The three continuous wheel joints in the order of E, from the layout E is built from (1)."""
    r, L = params.wheel_radius, params.base_radius
    return tuple(Joint(frame_prefix + name, frame_prefix + CHASSIS_FRAME, frame_prefix + wheel_link(name),
                       (L * mount.cos, L * mount.sin, r), (0.0, 0.0, mount.angle),
                       (-1.0 * mount.axis_sign, 0.0, 0.0))  # the inward radial direction times s_i
                 for name, mount in zip(WHEEL_JOINTS, wheel_mounts(params)))


def _numbers(*values: float) -> str:
    """Numbers as URDF attribute text; repr, so that joints read back bit for bit."""
    return ' '.join(repr(float(value)) for value in values)


def _short(*values: float) -> str:
    """Numbers of the visuals, to micrometres."""
    return ' '.join(f'{value:.6g}' for value in values)


def _visual(shape: str, xyz: tuple[float, ...], rpy: tuple[float, ...], material: str) -> str:
    return (f'    <visual><origin xyz="{_short(*xyz)}" rpy="{_short(*rpy)}"/>'
            f'<geometry>{shape}</geometry><material name="{material}"/></visual>\n')


def _cylinder(radius: float, length: float) -> str:
    return f'<cylinder radius="{_short(radius)}" length="{_short(length)}"/>'


def _box(x: float, y: float, z: float) -> str:
    return f'<box size="{_short(x, y, z)}"/>'


def _wheel_visuals(r: float) -> str:
    """Hub, spoke and rollers in the wheel link (axle along x), rollers tangent to the rim."""
    width, roller = 0.6 * r, 0.2 * r
    across_x = (0.0, 0.5 * math.pi, 0.0)  # turns a cylinder's z axis onto the axle
    parts = [_visual(_cylinder(0.75 * r, 0.5 * width), (0, 0, 0), across_x, 'hub'),
             _visual(_box(0.55 * width, 0.15 * r, 0.75 * r), (0, 0, 0.375 * r), (0, 0, 0), 'spoke')]
    for k in range(ROLLERS_PER_WHEEL):
        beta = 2.0 * math.pi * k / ROLLERS_PER_WHEEL
        rim = r - roller
        sin, cos = sin_cos(beta)
        parts.append(_visual(_cylinder(roller, 2.2 * roller), (0.0, rim * cos, rim * sin),
                             (beta, 0.0, 0.0), 'roller'))
    return ''.join(parts)


def urdf(params: BaseParameters, frame_prefix: str = '') -> str:
    """URDF text of the base for ``robot_description``."""
    r, L = params.wheel_radius, params.base_radius
    chassis_radius, chassis_height = L - 0.4 * r, 1.2 * r
    lines = [
        '<?xml version="1.0"?>\n',
        '<robot name="omnibase">\n',
        '  <material name="chassis"><color rgba="0.25 0.45 0.75 1"/></material>\n',
        '  <material name="hub"><color rgba="0.2 0.2 0.2 1"/></material>\n',
        '  <material name="spoke"><color rgba="0.95 0.6 0.1 1"/></material>\n',
        '  <material name="roller"><color rgba="0.6 0.6 0.6 1"/></material>\n',
        f'  <link name="{frame_prefix}{CHASSIS_FRAME}">\n',
        _visual(_cylinder(chassis_radius, chassis_height), (0, 0, r), (0, 0, 0), 'chassis'),
        _visual(_box(0.3 * L, 0.15 * L, 0.2 * r), (chassis_radius - 0.15 * L, 0, r + 0.5 * chassis_height + 0.1 * r),
                (0, 0, 0), 'spoke'),
        '  </link>\n',
    ]
    wheel = _wheel_visuals(r)
    for joint in wheel_joints(params, frame_prefix):
        lines += [
            f'  <link name="{joint.child}">\n', wheel, '  </link>\n',
            f'  <joint name="{joint.name}" type="continuous">\n',
            f'    <parent link="{joint.parent}"/><child link="{joint.child}"/>\n',
            f'    <origin xyz="{_numbers(*joint.xyz)}" rpy="{_numbers(*joint.rpy)}"/>\n',
            f'    <axis xyz="{_numbers(*joint.axis)}"/>\n',
            '  </joint>\n',
        ]
    lines.append('</robot>\n')
    return ''.join(lines)
