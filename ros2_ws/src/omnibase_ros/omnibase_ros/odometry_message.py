"""nav_msgs/Odometry as CDR bytes, for the simulator's ground truth and the controller's wheel odometry.

One :class:`OdometryWriter` per pair of frames (``odom`` -> ``base_link``, REP 105, after a
``frame_prefix``): the pose in the fixed frame with the yaw quaternion (0, 0, qz, qw), the twist
in the chassis frame, and the diagonal covariances the node's parameters give.
"""
from __future__ import annotations

from collections.abc import Sequence

from .cdr import ENCAPSULATION, CdrLayout

__all__ = ['OdometryWriter', 'covariance_matrix']


def covariance_matrix(diagonal: Sequence[float]) -> list[float]:
    """A row-major 6x6 covariance with ``diagonal`` (6 values) and zeros elsewhere."""
    matrix = [0.0] * 36
    for i, value in enumerate(diagonal):
        matrix[7 * i] = float(value)
    return matrix


class OdometryWriter:
    """Packs nav_msgs/Odometry from ``odom_frame`` to ``base_frame`` with the covariances held."""

    def __init__(self, odom_frame: str, base_frame: str, pose_covariance: Sequence[float],
                 twist_covariance: Sequence[float]) -> None:
        layout = CdrLayout().stamp()
        self._frames = (*layout.string(odom_frame), *layout.string(base_frame))
        self._struct = layout.values('d', 7 + 36 + 6 + 36).build()  # pose, covariance, twist, covariance
        self.set_covariances(pose_covariance, twist_covariance)

    def set_covariances(self, pose_covariance: Sequence[float], twist_covariance: Sequence[float]) -> None:
        """Diagonals (6 values each) of the pose and twist covariances."""
        self._pose_covariance = tuple(covariance_matrix(pose_covariance))
        self._twist_covariance = tuple(covariance_matrix(twist_covariance))

    def pack(self, sec: int, nanosec: int, x: float, y: float, qz: float, qw: float,
             vx: float, vy: float, wz: float) -> bytes:
        """The message at stamp (``sec``, ``nanosec``): pose (x, y) with yaw quaternion (0, 0, qz, qw),
        chassis twist (vx, vy, wz)."""
        return self._struct.pack(ENCAPSULATION, sec, nanosec, *self._frames, x, y, 0.0, 0.0, 0.0, qz, qw,
                                 *self._pose_covariance, vx, vy, 0.0, 0.0, 0.0, wz, *self._twist_covariance)
