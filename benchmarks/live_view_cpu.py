"""CPU share of the live view beside the running suite, and the messages per second it forwards.

    source env.sh && python benchmarks/live_view_cpu.py [--seconds 20]

Starts the installed simulator, controller and scenario player (``circle``, then zero commands)
at their default rates, and ``live_view`` on a free port, all in an own ROS domain.  A WebSocket
client offering the Foxglove app's subprotocols connects and, after a warm-up, measures two
windows of ``--seconds`` each: connected but subscribed to nothing (the baseline: the live view
still takes every message from DDS), then subscribed to every advertised topic, as the shipped
layout and a 3D panel are.  For each window it prints the live view's CPU (user + system time of
its process from /proc, over the window's wall time, in % of one core), the simulator's for
comparison, the messages per second the client received per topic, and the load average.
Target (issue 14): at most 10 % of one core with every topic subscribed.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tests'))
os.environ.setdefault('ROS_DOMAIN_ID', str(101 + os.getpid() % 100))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

from foxglove_client import FoxgloveClient, live_view_port  # noqa: E402
from omnibase_bag.live_view import LIVE_TOPICS  # noqa: E402
from ros_harness import NodeProcess  # noqa: E402

_TICKS = os.sysconf('SC_CLK_TCK')


def _cpu_seconds(pid: int) -> float:
    """User + system time of a process (all its threads) so far."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / _TICKS


def _window(client: FoxgloveClient, seconds: float, pids: dict[str, int], topics: dict[int, str]) -> None:
    before = {sid: client.count(sid) for sid in topics}
    cpu = {name: _cpu_seconds(pid) for name, pid in pids.items()}
    start = time.monotonic()
    client.pump(lambda: time.monotonic() - start >= seconds, timeout=seconds + 1.0)
    wall = time.monotonic() - start
    shares = ', '.join(f'{name} {100.0 * (_cpu_seconds(pid) - cpu[name]) / wall:.1f} %'
                       for name, pid in pids.items())
    print(f'  CPU of one core: {shares}; load average {os.getloadavg()[0]:.2f} (2 cores)')
    rates = {topics[sid]: (client.count(sid) - before[sid]) / wall for sid in topics}
    print(f'  received {sum(rates.values()):.0f} messages/s: '
          + ', '.join(f'{topic} {rate:.0f}' for topic, rate in sorted(rates.items())))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=20.0, help='length of each window (s)')
    options = parser.parse_args()
    wanted = {'/' + name.lstrip('/') for name in LIVE_TOPICS.split()}
    processes = {
        'simulator': NodeProcess('omnibase_sim', 'simulator'),
        'controller': NodeProcess('omnibase_control', 'controller'),
        'player': NodeProcess('omnibase_control', 'scenario_player',
                              params={'scenario': 'circle', 'exit_when_done': False}),
        'live_view': NodeProcess('omnibase_bag', 'live_view', params={'port': 0}),
    }
    try:
        port = live_view_port(processes['live_view'])
        client = FoxgloveClient(port)
        try:
            client.pump(lambda: wanted <= set(client.channels), timeout=30.0)
            missing = ' '.join(sorted(wanted - set(client.channels)))
            print(f'advertised: {" ".join(sorted(client.channels))}' + (f' (missing: {missing})' if missing else ''))
            pids = {name: processes[name].process.pid for name in ('live_view', 'simulator')}
            warm = time.monotonic()
            client.pump(lambda: time.monotonic() - warm >= 3.0, timeout=4.0)  # discovery settles
            print(f'no subscription, {options.seconds:.0f} s:')
            _window(client, options.seconds, pids, {})
            ids = client.subscribe(sorted(client.channels))
            print(f'every topic subscribed, {options.seconds:.0f} s:')
            _window(client, options.seconds, pids, {sid: topic for topic, sid in ids.items()})
        finally:
            client.close()
    finally:
        for process in processes.values():
            process.stop()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
