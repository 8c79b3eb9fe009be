"""The nodes in one process (``suite``) are the same nodes on the graph as one process each, and
the same lockstep run: the odometry of the two recordings is equal byte for byte."""
from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip('rclpy')

from omnibase_bag.reader import BagReader  # noqa: E402
from omnibase_bag.series import read_series  # noqa: E402
from omnibase_bringup.orchestration import EXECUTABLES, ClosedLoopRun, node_parameters  # noqa: E402

SCENARIO = """description: a short drive with a turn, then a stop
segments:
  - {duration: 0.4, linear: [0.3, 0.1], angular: 0.5}
  - {duration: 0.2}
"""
RATE = 100  # Hz: control periods of the run
SCENARIO_PERIODS = 60  # control periods of the scenario (0.6 s)


def _graph(node, names: list[str]) -> dict[str, tuple[list, list, list]]:
    """Each node's publishers, subscriptions and services, as the graph shows them."""
    return {name: (sorted(node.get_publisher_names_and_types_by_node(name, '/')),
                   sorted(node.get_subscriber_names_and_types_by_node(name, '/')),
                   sorted(node.get_service_names_and_types_by_node(name, '/'))) for name in names}


def _record(test_node, scenario: Path, folder: Path, one_process: bool) -> tuple[dict, BagReader]:
    folder.mkdir()
    parameters = node_parameters(scenario, folder / 'bag', RATE)
    with ClosedLoopRun(parameters, folder / 'parameters.yaml', folder / 'logs', one_process=one_process) as run:
        run.wait_until_connected(test_node)
        graph = _graph(test_node, run.names)
        run.resume(test_node)
        run.wait_until_done(test_node, 120.0)
        run.stop()
        codes = {name: process.process.returncode for name, process in run.processes.items()}
    assert set(codes.values()) <= {0}, f'a process failed: {codes}\n{run.output()}'
    return graph, BagReader(folder / 'bag')  # a finished bag: the recorder's last action ran


@pytest.mark.slow
def test_one_process_runs_the_same_nodes_and_the_same_lockstep_run(test_node, tmp_path: Path) -> None:
    scenario = tmp_path / 'short.yaml'
    scenario.write_text(SCENARIO)
    suite_graph, suite_bag = _record(test_node, scenario, tmp_path / 'suite', one_process=True)
    processes_graph, processes_bag = _record(test_node, scenario, tmp_path / 'processes', one_process=False)

    assert set(suite_graph) == set(EXECUTABLES)
    assert suite_graph == processes_graph
    assert {(t.name, t.type) for t in suite_bag.topics.values()} == \
        {(t.name, t.type) for t in processes_bag.topics.values()}
    suite_odometry = _by_stamp(suite_bag)
    processes_odometry = _by_stamp(processes_bag)
    scenario_stamps = [k * 10**9 // RATE for k in range(SCENARIO_PERIODS + 1)]
    assert all(stamp in suite_odometry for stamp in scenario_stamps)
    # A recorder in another process may miss a first message it was not matched for yet: compare
    # what both recorded (the closed loop itself does not start before the controller is matched).
    common = [stamp for stamp in scenario_stamps if stamp in processes_odometry]
    assert len(common) > SCENARIO_PERIODS // 2
    assert [suite_odometry[t] for t in common] == [processes_odometry[t] for t in common]
    assert np.max(np.abs(read_series(suite_bag).get('odom')['twist'])) > 0.1, 'the base did not move'


def _by_stamp(bag: BagReader) -> dict[int, bytes]:
    """The CDR bytes of each /odom message by its header stamp (ns)."""
    stamps = {}
    for message in bag.messages(['/odom']):
        seconds, nanoseconds = struct.unpack_from('<iI', message.data, 4)  # after the encapsulation header
        stamps[seconds * 10**9 + nanoseconds] = message.data
    return stamps
