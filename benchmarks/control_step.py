"""Cost of one control step (``WheelController.submit`` + ``step``, no ROS) against the numpy reference.

Prints microseconds of CPU time (and wall time) per step for the float form (:class:`WheelController`) and for the readable numpy
form (:class:`ReferenceWheelController`, the model's functions composed as written, which is what
``WheelController`` was before) run in the same process, the ratio, the median of several repeats and
the load average. Default gains and limits of the controller node; three cases:

- ``chassis, held``: a chassis-frame command re-sent every period, after its ramp (the usual teleop);
- ``chassis, ramp``: a new command every period, so the acceleration limiter always acts;
- ``odom, spinning``: a fixed-frame command while the chassis turns (G(q)^T with a new yaw each step);
- ``wheel odometry``: the same, the pose from the controller's own odometry (``publish_odom``: one
  :class:`WheelOdometry` update from the wheel angles per step, its heading for G(q)^T).

The two forms' torques are compared first (within 1e-9 relative: the same law, rounded in other orders), so
the figures are for the same computation.

Run: ``source env.sh && python3 benchmarks/control_step.py [--repeats N]``.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable

import numpy as np

from omnibase_bag.platform_info import describe_platform
from omnibase_control.velocity_commands import VelocityCommand
from omnibase_control.controller_parameters import CONTROLLER_PARAMETERS, command_limits, pid_gains
from omnibase_control.wheel_controller import ReferenceWheelController, WheelController
from omnibase_control.wheel_odometry import WheelOdometry
from omnibase_model.base_parameters import BaseParameters
from omnibase_model.trigonometry import heading

PERIOD_NS = 5_000_000  # 200 Hz, the node's default control rate
Case = Callable[[int], tuple[VelocityCommand, float]]


def _held(k: int) -> tuple[VelocityCommand, float]:
    return VelocityCommand(k * PERIOD_NS, 'base_link', (0.2, 0.0, 0.3)), 0.0


def _ramp(k: int) -> tuple[VelocityCommand, float]:
    return VelocityCommand(k * PERIOD_NS, 'base_link', (0.5 * (-1) ** (k // 200), 0.3, 0.0)), 0.0


def _spinning(k: int) -> tuple[VelocityCommand, float]:
    return VelocityCommand(k * PERIOD_NS, 'odom', (0.3, 0.0, 1.5)), 0.0075 * k


CASES: dict[str, Case] = {'chassis, held': _held, 'chassis, ramp': _ramp, 'odom, spinning': _spinning,
                          'wheel odometry': _spinning}
WITH_ODOMETRY = {'wheel odometry'}


def _controller(cls: type) -> WheelController:
    values = {spec.name: spec.default for spec in CONTROLLER_PARAMETERS}
    return cls(BaseParameters(), pid_gains(values), limits=command_limits(values),
               torque_limit=values['max_wheel_torque'], anti_windup=values['anti_windup'],
               derivative_time_constant=values['derivative_time_constant'],
               command_timeout=values['cmd_vel_timeout'], reject_linear_velocity=values['reject_linear_velocity'],
               reject_angular_velocity=values['reject_angular_velocity'])


def _run(controller: WheelController, case: Case, start: int, steps: int,
         odometry: WheelOdometry | None = None) -> list:
    rates = (0.1, -0.2, 0.1)
    torques = []
    for k in range(start, start + steps):
        command, phi = case(k)
        controller.submit(command, command.stamp_ns)
        if odometry is None:
            pose = heading(phi)
        else:  # the wheel angles of these rates, integrated
            odometry.update(command.stamp_ns, (0.0005 * k, -0.001 * k, 0.0005 * k), rates)
            pose = odometry.pose.heading
        torques.append(controller.step(rates, command.stamp_ns, pose, 0.005).pid.torque)
    return torques


def _odometry(name: str) -> WheelOdometry | None:
    return WheelOdometry(BaseParameters(), True, 200.0) if name in WITH_ODOMETRY else None


def seconds_per_step(cls: type, name: str, steps: int, repeats: int) -> tuple[float, float]:
    """Medians over ``repeats`` of the mean CPU time and wall time of one submit + step (s), after 300
    warm-up steps. The CPU time (this process's) is the one other processes on the machine disturb less."""
    controller, case, odometry = _controller(cls), CASES[name], _odometry(name)
    _run(controller, case, 0, 300, odometry)
    cpu, wall, start = [], [], 300
    for _ in range(repeats):
        cpu0, wall0 = time.process_time(), time.perf_counter()
        _run(controller, case, start, steps, odometry)
        cpu.append((time.process_time() - cpu0) / steps)
        wall.append((time.perf_counter() - wall0) / steps)
        start += steps
    return statistics.median(cpu), statistics.median(wall)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--repeats', type=int, default=7, help='timed repeats per form and case (median)')
    args = parser.parse_args()
    print(f'one control step (submit + step, no ROS), median of {args.repeats}; CPU {describe_platform()["cpu"]}, '
          f'load average {" ".join(f"{x:.2f}" for x in os.getloadavg())} on {os.cpu_count()} cores')
    for name, case in CASES.items():
        fast = _run(_controller(WheelController), case, 0, 1000, _odometry(name))
        reference = _run(_controller(ReferenceWheelController), case, 0, 1000, _odometry(name))
        np.testing.assert_allclose(np.array(fast), np.array(reference), rtol=1e-9, atol=1e-12,
                                   err_msg=f'{name}: the two forms differ')
        (cpu_fast, wall_fast) = seconds_per_step(WheelController, name, 5000, args.repeats)
        (cpu_reference, wall_reference) = seconds_per_step(ReferenceWheelController, name, 300, args.repeats)
        print(f'  {name:15s}: float form {1e6 * cpu_fast:6.1f} us CPU ({1e6 * wall_fast:6.1f} wall), numpy '
              f'reference {1e6 * cpu_reference:6.1f} us CPU ({1e6 * wall_reference:6.1f} wall): '
              f'{cpu_reference / cpu_fast:5.1f}x')
    print(f'load average after: {" ".join(f"{x:.2f}" for x in os.getloadavg())}')


if __name__ == '__main__':
    main()
