"""Closed-loop runs of the simulator's core, recorded as the recorder records them: bags for identify.

:func:`closed_loop` drives :class:`omnibase_sim.simulation.Simulation` (the simulator node's own
ROS-free core: the model's midpoint integrator with held inputs) with
:class:`omnibase_control.wheel_controller.WheelController` (the controller node's core) and a
scenario, in lockstep as the demo runs them: at each control period the state is sampled, the
controller answers it, and the torque is held over the next period.  :func:`write_run` writes the
samples as the simulator publishes them (``omnibase_sim.messages``, CDR) with omnibase_bag's
writer in the recorder's layout, and the simulator's parameters as ``run_parameters.yaml``.
Optional Gaussian noise goes on the recorded wheel rates (the odometry twist is then the forward
kinematics of the noisy rates, as a real base's wheel odometry) and on the recorded torques.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
from omnibase_bag.definitions import DefinitionSource
from omnibase_bag.run_parameters import write_run_parameters
from omnibase_bag.writer import BagWriter
from omnibase_control.velocity_commands import VelocityCommand
from omnibase_control.controller_parameters import CONTROLLER_PARAMETERS, command_limits, pid_gains
from omnibase_control.scenario import Scenario
from omnibase_control.wheel_controller import WheelController
from omnibase_model import BaseParameters, heading
from omnibase_model.kinematics import wheel_rates_to_chassis
from omnibase_sim.messages import StateMessages
from omnibase_sim.simulation import NS_PER_S, Simulation, Snapshot

PHYSICS_RATE = 1000
PUBLISH_RATE = 100
TORQUE_LIMIT = 2.0  # N m, the simulator's default max_wheel_torque
_COVARIANCE = (0.001,) * 5 + (0.01,)


def closed_loop(params: BaseParameters, scenario: Scenario, tail: float = 0.5) -> tuple[list[Snapshot], list]:
    """Snapshots at every control period, and the torque commands (stamp ns, torque) answering them."""
    defaults = {spec.name: spec.default for spec in CONTROLLER_PARAMETERS}
    controller = WheelController(
        params, pid_gains(defaults), limits=command_limits(defaults), torque_limit=defaults['max_wheel_torque'],
        anti_windup=defaults['anti_windup'], derivative_time_constant=defaults['derivative_time_constant'],
        command_timeout=defaults['cmd_vel_timeout'])
    sim = Simulation(params, PHYSICS_RATE, torque_limit=TORQUE_LIMIT)
    steps, dt = PHYSICS_RATE // PUBLISH_RATE, 1.0 / PUBLISH_RATE
    snapshots, commands = [], []
    for k in range(round((scenario.duration + tail) * PUBLISH_RATE) + 1):
        snap = sim.snapshot()
        snapshots.append(snap)
        segment = scenario.segment_at(k * dt)
        velocity = segment.velocity if segment else (0.0, 0.0, 0.0)
        frame = segment.frame if segment else 'base_link'
        controller.submit(VelocityCommand(snap.time_ns, frame, velocity), snap.time_ns)
        torque = controller.step(snap.observed.wheel_rates, snap.time_ns, heading(snap.pose[2]), dt).pid.torque
        commands.append((snap.time_ns, list(torque)))
        sim.command(list(torque))
        sim.latch()
        for _ in range(steps):
            sim.step()
    return snapshots, commands


def _noisy(snapshots: list[Snapshot], params: BaseParameters, rate_noise: float, torque_noise: float,
           seed: int) -> list[Snapshot]:
    rng = np.random.default_rng(seed)
    noisy = []
    for snap in snapshots:
        rates = np.array(snap.observed.wheel_rates) + rng.normal(0.0, rate_noise, 3)
        twist = wheel_rates_to_chassis(params, rates)  # eta = E^-1 Omega_r (2)
        torque = np.array(snap.torque) + rng.normal(0.0, torque_noise, 3)
        observed = snap.observed._replace(wheel_rates=tuple(rates.tolist()), twist=tuple(twist.tolist()))
        noisy.append(snap._replace(observed=observed, torque=torque.tolist()))
    return noisy


def write_run(directory: Path, params: BaseParameters, snapshots: list[Snapshot], commands: list = (), *,
              rate_noise: float = 0.0, torque_noise: float = 0.0, seed: int = 0,
              efforts: bool = True, run_parameters: bool = True, odom_every: int = 1) -> Path:
    """A bag of odom and joint_states (and wheel_torque_cmd when ``commands``) from the snapshots.

    ``efforts=False`` leaves the joint_states effort empty (then only wheel_torque_cmd has torques);
    ``odom_every`` > 1 writes odom at every that many joint states only (a slower odometry node).
    """
    if rate_noise or torque_noise:
        snapshots = _noisy(snapshots, params, rate_noise, torque_noise, seed)
    source = DefinitionSource()
    messages = StateMessages('', _COVARIANCE, _COVARIANCE)
    with BagWriter(directory) as bag:
        channel = {name: bag.add_topic(f'/{name}', kind, source.definition(kind)) for name, kind in (
            ('odom', 'nav_msgs/msg/Odometry'), ('joint_states', 'sensor_msgs/msg/JointState'),
            *((('wheel_torque_cmd', 'omnibase_msgs/msg/WheelTorqueCommand'),) if commands else ()))}
        for k, snap in enumerate(snapshots):
            payloads = messages.serialize(snap, transform=False)
            joint_state = payloads.joint_state if efforts else _without_efforts(payloads.joint_state)
            if k % odom_every == 0:
                bag.write(channel['odom'], snap.time_ns, payloads.odometry, snap.time_ns)
            bag.write(channel['joint_states'], snap.time_ns, joint_state, snap.time_ns)
        for stamp, torque in commands:
            bag.write(channel['wheel_torque_cmd'], stamp, _torque_command(stamp, torque), stamp)
    if run_parameters:
        simulator = {**dataclasses.asdict(params), 'physics_rate': PHYSICS_RATE, 'publish_rate': PUBLISH_RATE}
        write_run_parameters(directory, {'simulator': simulator}, 'written by tests/identify_runs.py')
    return directory


def _without_efforts(joint_state: bytes) -> bytes:
    """The JointState CDR with an empty effort sequence."""
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState
    msg = deserialize_message(joint_state, JointState)
    msg.effort = []
    return serialize_message(msg)


def _torque_command(stamp_ns: int, torque: list[float]) -> bytes:
    from omnibase_msgs.msg import WheelTorqueCommand
    from rclpy.serialization import serialize_message
    msg = WheelTorqueCommand()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, NS_PER_S)
    msg.torque = torque
    return serialize_message(msg)
