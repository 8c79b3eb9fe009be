"""A physics thread that fails says why in one fatal log line and has its node's executor shut the context down."""
from __future__ import annotations

import threading
import time

import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from omnibase_sim import simulation  # noqa: E402
from omnibase_sim.simulator_node import SimulatorNode  # noqa: E402


def test_a_failing_step_is_logged_and_shuts_the_context_down(monkeypatch, capfd) -> None:
    def broken_step(self, latch: bool = False) -> bool:
        raise RuntimeError('integrator exploded')

    monkeypatch.setattr(simulation.Simulation, 'step', broken_step)
    escaped: list[BaseException] = []
    monkeypatch.setattr(threading, 'excepthook', lambda args: escaped.append(args.exc_value))
    context = rclpy.Context()
    rclpy.init(context=context)
    node = SimulatorNode(context=context, parameter_overrides=[Parameter('real_time_factor', value=0.0)])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        deadline = time.monotonic() + 10.0
        while context.ok() and time.monotonic() < deadline:
            try:
                executor.spin_once(timeout_sec=0.1)
            except ExternalShutdownException:
                break
        assert not context.ok(), 'the context is still up after the physics thread failed'
        assert node.exit_code == 1, 'run_node would report a clean exit'
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    assert escaped == [], 'an exception escaped the physics thread'
    err = capfd.readouterr().err
    assert 'physics thread failed; shutting down' in err and 'integrator exploded' in err, err
