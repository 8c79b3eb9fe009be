"""The covariances of a published odometry, declared once for the simulator and the controller."""
from __future__ import annotations

from .parameters import ParameterSpec

__all__ = ['ODOMETRY_PARAMETERS']


def _six_values(values: list[float]) -> str | None:
    return None if len(values) == 6 else f'needs 6 values (x, y, z, roll, pitch, yaw), got {len(values)}'


ODOMETRY_PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec('pose_covariance_diagonal', list, [0.001, 0.001, 0.001, 0.001, 0.001, 0.01],
                  'odom pose covariance diagonal (x, y, z, roll, pitch, yaw)',
                  minimum=0.0, maximum=1e12, check=_six_values),
    ParameterSpec('twist_covariance_diagonal', list, [0.001, 0.001, 0.001, 0.001, 0.001, 0.01],
                  'odom twist covariance diagonal (vx, vy, vz, wx, wy, wz)',
                  minimum=0.0, maximum=1e12, check=_six_values),
)
"""The diagonals of nav_msgs/Odometry's pose and twist covariances (they may change at run time)."""
