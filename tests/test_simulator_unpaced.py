"""``real_time_factor: 0`` runs the physics as fast as it goes and the node still answers.

An unpaced physics thread that never gives up the GIL starves the executor (seen with nobody
subscribed, when publishing costs next to nothing): the start log line, services and Ctrl-C all
stop working.  The node must start, serve, run ahead of the wall clock and end on SIGINT.
"""
from __future__ import annotations

import time

import pytest

from ros_harness import Collector, NodeProcess, call_until_answered, spin_until

pytestmark = pytest.mark.slow  # starts processes

rosgraph_msgs = pytest.importorskip('rosgraph_msgs.msg')
std_srvs = pytest.importorskip('std_srvs.srv')


def _wait_for_output(process: NodeProcess, text: str, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while text not in process.output():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.1)
    return True


def test_unpaced_simulator_stays_responsive_with_nobody_listening() -> None:
    with NodeProcess('omnibase_sim', 'simulator', params={'real_time_factor': 0.0}) as simulator:
        assert _wait_for_output(simulator, 'simulating at', 20.0), simulator.output()
        assert simulator.stop(timeout=10.0) == 0


def test_unpaced_simulator_runs_ahead_of_the_wall_clock(test_node) -> None:
    clock = Collector()
    test_node.create_subscription(rosgraph_msgs.Clock, '/clock', clock, 10)
    with NodeProcess('omnibase_sim', 'simulator', params={'real_time_factor': 0.0}) as simulator:
        assert spin_until(test_node, lambda: len(clock) > 0, 30.0), 'no /clock'
        wall0, sim0 = time.monotonic(), clock.messages[-1].clock.sec + clock.messages[-1].clock.nanosec * 1e-9
        spin_until(test_node, lambda: False, 2.0)
        last = clock.messages[-1].clock
        ratio = (last.sec + last.nanosec * 1e-9 - sim0) / (time.monotonic() - wall0)
        assert ratio > 1.5, f'sim time ran at only {ratio:.2f}x the wall clock'
        pause = test_node.create_client(std_srvs.Trigger, 'pause')
        assert pause.wait_for_service(timeout_sec=10.0)
        response = call_until_answered(test_node, lambda: pause.call_async(std_srvs.Trigger.Request()))
        assert response is not None and response.success, 'pause did not answer'
        assert simulator.stop(timeout=10.0) == 0
