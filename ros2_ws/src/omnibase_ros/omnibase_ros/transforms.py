"""Frames of a base on ``/tf``: URDF joints, their transforms, and the TFMessage as CDR bytes.

A :class:`Joint` is a URDF joint (origin ``xyz``/``rpy`` in the parent link, rotation ``axis`` in
the joint frame).  :func:`parse_joints` reads them from URDF text, as robot_state_publisher does,
and :class:`TransformMessage` packs one tf2_msgs/TFMessage holding the planar transform of the
base (``odom`` -> ``base_link``: x, y and yaw) followed by each joint's transform at its angle:

.. math:: T_j(\\theta) = T(\\mathit{xyz}, \\mathit{rpy})\\, \\mathrm{Rot}(\\mathit{axis}, \\theta)

The quaternion of each joint is the constant origin rotation times the axis-angle rotation,
multiplied out in scalar form (it runs for every state message), its sines and cosines from
:func:`omnibase_model.trigonometry.sin_cos` (the same bits on every machine).
"""
from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ElementTree
from collections.abc import Sequence
from dataclasses import dataclass

from omnibase_model.trigonometry import sin_cos

from .cdr import ENCAPSULATION, CdrLayout

__all__ = ['Joint', 'Quaternion', 'TransformMessage', 'parse_joints', 'quaternion_from_rpy']

Quaternion = tuple[float, float, float, float]
"""(x, y, z, w)."""

Vector = tuple[float, float, float]

MOVING_JOINT_TYPES = ('continuous', 'revolute')


@dataclass(frozen=True)
class Joint:
    """A rotating URDF joint: ``child`` turns about ``axis`` (a unit vector in the joint frame)."""

    name: str
    parent: str
    child: str
    xyz: Vector
    rpy: Vector
    axis: Vector

    @functools.cached_property
    def origin_rotation(self) -> Quaternion:
        """Quaternion of the joint frame in the parent link (``rpy``)."""
        return quaternion_from_rpy(self.rpy)

    def rotation(self, angle: float) -> Quaternion:
        """Quaternion of the child link in the parent link at ``angle`` (rad)."""
        return _product(self.origin_rotation, _axis_angle(self.axis, angle))


def quaternion_from_rpy(rpy: Vector) -> Quaternion:
    """URDF's fixed-axis roll, pitch, yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) as a quaternion."""
    sr, cr = sin_cos(0.5 * rpy[0])
    sp, cp = sin_cos(0.5 * rpy[1])
    sy, cy = sin_cos(0.5 * rpy[2])
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def _axis_angle(axis: Vector, angle: float) -> Quaternion:
    s, c = sin_cos(0.5 * angle)
    return (axis[0] * s, axis[1] * s, axis[2] * s, c)


def _product(a: Quaternion, b: Quaternion) -> Quaternion:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def parse_joints(urdf: str) -> tuple[Joint, ...]:
    """The continuous and revolute joints of URDF text, in document order.

    ValueError (one line, naming the joint) for text that is not XML or a joint without parent,
    child or a usable axis.
    """
    try:
        robot = ElementTree.fromstring(urdf)
    except ElementTree.ParseError as error:
        raise ValueError(f'robot_description is not XML: {error}') from None
    joints = []
    for element in robot.iter('joint'):
        if element.get('type') not in MOVING_JOINT_TYPES:
            continue
        name = element.get('name', '')
        parent, child = element.find('parent'), element.find('child')
        if parent is None or child is None:
            raise ValueError(f'joint {name!r} has no parent or child link')
        origin = element.find('origin')
        axis = _vector(element.find('axis'), 'xyz', '1 0 0', name)
        norm = math.sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2])
        if not math.isfinite(norm) or norm == 0.0:
            raise ValueError(f'joint {name!r} has no usable axis {axis}')
        joints.append(Joint(name, parent.get('link', ''), child.get('link', ''),
                            _vector(origin, 'xyz', '0 0 0', name), _vector(origin, 'rpy', '0 0 0', name),
                            (axis[0] / norm, axis[1] / norm, axis[2] / norm)))
    return tuple(joints)


def _vector(element: ElementTree.Element | None, key: str, default: str, joint: str) -> Vector:
    text = default if element is None else element.get(key, default)
    try:
        x, y, z = (float(value) for value in text.split())
    except ValueError:
        raise ValueError(f"joint {joint!r}: {key}='{text}' is not three numbers") from None
    if not all(math.isfinite(v) for v in (x, y, z)):
        raise ValueError(f"joint {joint!r}: {key}='{text}' is not finite")
    return x, y, z


class TransformMessage:
    """tf2_msgs/TFMessage of ``odom_frame`` -> ``base_frame`` and then each of ``joints``, as CDR."""

    def __init__(self, odom_frame: str, base_frame: str, joints: Sequence[Joint] = ()) -> None:
        self.joints = tuple(joints)
        layout = CdrLayout()
        self._count = layout.count(1 + len(self.joints))
        layout.stamp()
        self._base_frames = (*layout.string(odom_frame), *layout.string(base_frame))
        layout.values('d', 3 + 4)
        self._joint_frames = []
        for joint in self.joints:  # each a TransformStamped: header, child_frame_id, transform
            layout.stamp()
            self._joint_frames.append((*layout.string(joint.parent), *layout.string(joint.child)))
            layout.values('d', 3 + 4)
        self._struct = layout.build()

    def pack(self, sec: int, nanosec: int, x: float, y: float, qz: float, qw: float,
             angles: Sequence[float] = ()) -> bytes:
        """The message at stamp (``sec``, ``nanosec``): the base at (x, y) with yaw quaternion
        (0, 0, ``qz``, ``qw``), and joint i at ``angles[i]`` (angles beyond the joints are ignored)."""
        values = [ENCAPSULATION, *self._count, sec, nanosec, *self._base_frames, x, y, 0.0, 0.0, 0.0, qz, qw]
        for joint, frames, angle in zip(self.joints, self._joint_frames, angles):
            values += (sec, nanosec, *frames, *joint.xyz, *joint.rotation(angle))
        return self._struct.pack(*values)
