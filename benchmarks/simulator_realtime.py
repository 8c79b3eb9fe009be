"""How well the simulator holds its physics rate: real-time factor, late steps, CPU share.

    source env.sh && python benchmarks/simulator_realtime.py [--seconds 20]

Runs the installed simulator at physics 1 kHz with the state topics at 100 Hz (alone, then with
the installed controller and recorder beside it) and at 1 kHz (with both); then alone with
``real_time_factor: 0`` for the highest real-time factor.  Then what ``/clock`` costs the nodes on
sim time and the recorder (which records /clock): the controller, the recorder and a bare rclpy
node on sim time (it does nothing but follow /clock) beside the simulator with /clock every step (1 kHz) and with ``clock_period_steps: 10`` (/clock
with each state message, 100 Hz).  The controller runs at its default
200 Hz on sim time, the recorder records its default topics (/clock included) to a temporary
bag.  Late steps and the real-time factor come from the simulator's own /diagnostics reports,
CPU shares from /proc (user + system time over the measured window, 100 % = one core).

The baseline: in the same window of each paced run, a bare Python loop in its own process
sleeps to 1 kHz deadlines and does nothing else.  On a virtual machine whose host pauses it
that loop misses slots too; the simulator's late steps are to be read against it.

Targets: 1 kHz held with < 0.1 % late steps and < 25 % of one core (issue 4); with the state at
1 kHz beside the controller and the recorder, at most 20 % of one core (issue 16).
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tests'))

from ros_harness import NodeProcess  # noqa: E402

NAMESPACE = f'/bench{os.getpid()}'
WARM_UP_S = 3.0


@dataclass
class Result:
    label: str
    real_time_factor: float
    late_steps: int
    paced_steps: int
    cpu: dict[str, float]
    baseline_late: float | None
    """Share of the 1 kHz slots the bare sleep loop missed in the same window."""
    machine: tuple[float, float]
    """Share of the machine's CPU time that was busy, and stolen by the hypervisor."""


def machine_times() -> list[int]:
    """The aggregate CPU times of /proc/stat: user nice system idle iowait irq softirq steal."""
    return [int(v) for v in Path('/proc/stat').read_text().split('\n', 1)[0].split()[1:9]]


def machine_shares(before: list[int], after: list[int]) -> tuple[float, float]:
    delta = [b - a for a, b in zip(before, after)]
    total = sum(delta) or 1
    return (total - delta[3] - delta[4]) / total, delta[7] / total


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process (s)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def baseline(seconds: float) -> tuple[float, float]:
    """Share of 1 kHz deadlines a do-nothing sleep loop misses by a full period, and its CPU share."""
    period, late = 1_000_000, 0
    steps = int(seconds * 1000)
    cpu0, anchor = time.process_time(), time.monotonic_ns()
    for k in range(1, steps + 1):
        due = anchor + k * period
        remaining = due - time.monotonic_ns()
        if remaining > 0:
            time.sleep(remaining / 1e9)
        late += time.monotonic_ns() >= due + period
    return late / steps, (time.process_time() - cpu0) / seconds


def stalls(seconds: float) -> tuple[int, float, float]:
    """A busy loop that never sleeps: how often (>= 1 ms), how long in all and at most (s) it was stopped.

    On a quiet machine nothing in the guest preempts it for a millisecond; what it sees is the
    host pausing the virtual CPU, which no scheduling inside the guest can avoid.
    """
    count, total, longest = 0, 0, 0
    end = time.monotonic_ns() + int(seconds * 1e9)
    previous = time.monotonic_ns()
    while previous < end:
        now = time.monotonic_ns()
        if now - previous >= 1_000_000:
            count, total, longest = count + 1, total + now - previous, max(longest, now - previous)
        previous = now
    return count, total / 1e9, longest / 1e9


def sim_time_node() -> None:
    """A node on sim time that does nothing else: its CPU is what following /clock costs."""
    import rclpy
    from rclpy.parameter import Parameter
    rclpy.init()
    node = rclpy.create_node(f'sim_time_node_{os.getpid()}', namespace=NAMESPACE,
                             parameter_overrides=[Parameter('use_sim_time', value=True)])
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass


def measure(label: str, seconds: float, sim_params: dict, helpers: tuple[str, ...]) -> Result:
    """Run the simulator (and ``helpers``) and read its diagnostics over ``seconds`` after warm-up."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    node = rclpy.create_node(f'bench_{os.getpid()}_{len(label)}')
    reports: list[tuple[float, dict[str, str]]] = []
    name = f'{NAMESPACE}/simulator: physics'

    def on_report(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == name:
                reports.append((time.monotonic(), {kv.key: kv.value for kv in status.values}))

    node.create_subscription(DiagnosticArray, '/diagnostics', on_report, 10)
    params = {'physics_rate': 1000, 'diagnostics_period': 1.0, **sim_params}
    paced = params.get('real_time_factor', 1.0) > 0
    with tempfile.TemporaryDirectory() as tmp:
        processes = {'simulator': NodeProcess('omnibase_sim', 'simulator', params=params, namespace=NAMESPACE)}
        if 'controller' in helpers:
            processes['controller'] = NodeProcess('omnibase_control', 'controller', namespace=NAMESPACE,
                                                  params={'use_sim_time': True})
        if 'recorder' in helpers:
            processes['recorder'] = NodeProcess('omnibase_bag', 'recorder', namespace=NAMESPACE,
                                                params={'output': f'{tmp}/bag'})
        listener = (subprocess.Popen([sys.executable, __file__, '--role', 'sim_time_node'])
                    if 'sim_time_node' in helpers else None)
        baseline = None
        try:
            _spin_for(node, WARM_UP_S)
            first = len(reports)
            pids = {role: p.process.pid for role, p in processes.items()}
            if listener is not None:
                pids['sim_time_node'] = listener.pid
            cpu0 = {role: cpu_seconds(pid) for role, pid in pids.items()}
            wall0, stat0 = time.monotonic(), machine_times()
            if paced:
                baseline = subprocess.Popen([sys.executable, __file__, '--role', 'baseline', '--seconds',
                                             str(seconds)], stdout=subprocess.PIPE, text=True)
            _spin_for(node, seconds)
            wall = time.monotonic() - wall0
            cpu = {role: (cpu_seconds(pid) - cpu0[role]) / wall for role, pid in pids.items()}
            machine = machine_shares(stat0, machine_times())
            baseline_late = float(baseline.communicate(timeout=60)[0]) if baseline else None
        finally:
            for process in processes.values():
                process.stop()
            if listener is not None:
                listener.send_signal(signal.SIGINT)
                listener.wait(10)
            node.destroy_node()
    window = reports[first:]
    if len(window) < 2:
        raise RuntimeError(f'{label}: too few diagnostics reports ({len(window)}); did the simulator start?')
    (t0, v0), (t1, v1) = window[0], window[-1]
    factor = (float(v1['sim_time']) - float(v0['sim_time'])) / (t1 - t0)
    late = sum(int(v['late_steps']) for _, v in window[1:])
    paced_steps = sum(int(v['paced_steps']) for _, v in window[1:])
    return Result(label, factor, late, paced_steps, cpu, baseline_late, machine)


def _spin_for(node, seconds: float) -> None:
    import rclpy
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--seconds', type=float, default=20.0, help='measured window per run (s)')
    parser.add_argument('--role', choices=('baseline', 'sim_time_node'), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.role == 'baseline':
        print(baseline(args.seconds)[0])
        return
    if args.role == 'sim_time_node':
        sim_time_node()
        return
    import rclpy
    rclpy.init()
    try:
        report(args.seconds)
    finally:
        rclpy.try_shutdown()


def report(seconds: float) -> None:
    print(f'machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}')
    late_share, cpu = baseline(min(seconds, 10.0))
    print(f'baseline, machine otherwise idle: a bare Python loop sleeping to 1 kHz deadlines misses '
          f'{100 * late_share:.2f} % of its slots and uses {100 * cpu:.1f} % of a core')
    count, total, longest = stalls(5.0)
    print(f'a busy loop that never sleeps was stopped {count} times for 1 ms or more in 5 s: {1e3 * total:.0f} ms '
          f'in all ({20 * total:.1f} % of the time), the longest {1e3 * longest:.0f} ms')
    runs = [
        measure('physics 1 kHz, state 100 Hz, alone', seconds,
                {'publish_rate': 100, 'real_time_factor': 1.0}, ()),
        measure('physics 1 kHz, state 100 Hz, with controller + recorder', seconds,
                {'publish_rate': 100, 'real_time_factor': 1.0}, ('controller', 'recorder')),
        measure('physics 1 kHz, state 1 kHz, with controller + recorder', seconds,
                {'publish_rate': 1000, 'real_time_factor': 1.0}, ('controller', 'recorder')),
        measure('physics 1 kHz, state 100 Hz, alone, real_time_factor 0', seconds,
                {'publish_rate': 100, 'real_time_factor': 0.0}, ()),
    ]
    clock_runs = [
        measure(f'physics 1 kHz, state 100 Hz, clock_period_steps {steps} (/clock at {1000 // steps} Hz), '
                f'with controller + recorder + a bare node on sim time', seconds,
                {'publish_rate': 100, 'real_time_factor': 1.0, 'clock_period_steps': steps},
                ('controller', 'recorder', 'sim_time_node'))
        for steps in (1, 10)
    ]
    for run in runs + clock_runs:
        cpu = ', '.join(f'{role} {100 * share:.1f} %' for role, share in run.cpu.items())
        late = f'{run.late_steps} of {run.paced_steps} late ({100 * run.late_steps / run.paced_steps:.3f} %)' \
            if run.paced_steps else 'unpaced'
        if run.baseline_late is not None:
            ratio = f', ratio {run.late_steps / run.paced_steps / run.baseline_late:.2f}' if run.baseline_late else ''
            late += f'; bare sleep loop in the same window: {100 * run.baseline_late:.3f} % late{ratio}'
        print(f'{run.label}:\n  real-time factor {run.real_time_factor:.3f}, {late}\n  CPU of one core: {cpu}'
              f'\n  machine: {100 * run.machine[0]:.0f} % busy, {100 * run.machine[1]:.1f} % stolen by the hypervisor')
    every, thinned = (run.cpu for run in clock_runs)
    print('\n/clock at 1 kHz against 100 Hz (same run): ' + ', '.join(
        f'{role} {100 * every[role]:.1f} % -> {100 * thinned[role]:.1f} % of a core (ratio '
        f'{thinned[role] / every[role]:.2f})' for role in ('sim_time_node', 'controller', 'recorder', 'simulator')))
    target = runs[1]
    late_share = target.late_steps / target.paced_steps
    print(f'\ntarget, state 100 Hz beside controller and recorder: CPU {100 * target.cpu["simulator"]:.1f} % '
          f'({"met" if target.cpu["simulator"] < 0.25 else "NOT met"}: < 25 %), late steps {100 * late_share:.3f} % '
          f'({"met" if late_share < 0.001 else "NOT met"}: < 0.1 %)')
    fast = runs[2].cpu['simulator']
    print(f'target, state 1 kHz beside controller and recorder: CPU {100 * fast:.1f} % '
          f'({"met" if fast <= 0.20 else "NOT met"}: <= 20 %)')
    print(f'load average at the end {os.getloadavg()[0]:.2f}')


if __name__ == '__main__':
    main()
