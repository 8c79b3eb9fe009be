"""The scenario player: plays a scenario file (:mod:`omnibase_control.scenario`) as ``cmd_vel``.

``ros2 run omnibase_control scenario_player --ros-args -p scenario:=square`` (a shipped name:
square, strafe_spin, circle; or a path). It publishes TwistStamped (``stamped: true``, frame_id
``odom`` or ``base_link`` per segment) or Twist (``stamped: false``, chassis-frame scenarios only),
on the node clock (sim time under ``use_sim_time``):

- ``lockstep: false``: on a timer at ``rate`` Hz, stamped with the node clock.
- ``lockstep: true`` (LOCKSTEP protocol): on every ``/clock`` tick that reaches a control-period
  time t (a multiple of 1/``rate``), the command valid at the next period time t + 1/``rate``,
  stamped with it (on the first tick also the command of t). The controller then holds the command
  of each state before the state arrives, and answers it without waiting for this node: one hop
  less per control period. ``rate`` must then equal the simulator's publish rate.

Scenario time 0 is the first tick (``start_time: -1``) or the clock time ``start_time``; the latter
makes lockstep runs independent of when the player saw its first tick. At the end it publishes a
zero command and exits 0 (``exit_when_done``), or keeps publishing zero.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import rclpy
from ament_index_python.packages import get_package_share_directory
from geometry_msgs.msg import Twist, TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMessage

from omnibase_ros.contract import CHASSIS_FRAME, CLOCK_TOPIC, CMD_VEL_TOPIC
from omnibase_ros.entry_point import run_node
from omnibase_ros.parameters import ParameterSpec, declare_parameters
from omnibase_ros.qos import STREAM_DEPTH

from .scenario import load_scenario, resolve_scenario
from .twist_messages import TwistWriter, read_clock

__all__ = ['CLOCK_FOUND', 'PLAYER_PARAMETERS', 'ScenarioPlayer', 'main']

_TICK_TOLERANCE_NS = 1000  # a /clock within 1 us of a control-period time is at that time
_ZERO = (0.0, 0.0, 0.0)
_WATCH_PERIOD = 0.05  # s, wall: new cmd_vel subscribers, the /clock publisher
_THROTTLE = 2.0  # s between repeats of one warning
_FINAL_ACK_WAIT = 0.25  # s, wall
CLOCK_FOUND = 'lockstep: /clock publisher found'
"""The log line once /clock is matched (lockstep): no tick is missed from then on."""

SCENARIO_DONE = ' done at clock time '
"""In the log line once the scenario has ended, before that clock time (s, 3 decimals)."""

PLAYER_PARAMETERS = (
    ParameterSpec('scenario', str, '', 'scenario file (.yaml) or shipped name: square, strafe_spin, circle',
                  read_only=True, check=lambda value: None if value else 'required: a file or a shipped name'),
    ParameterSpec('rate', float, 50.0, 'command rate (Hz); in lockstep the simulator publish rate',
                  minimum=0.0, exclusive_minimum=True, maximum=10000.0, read_only=True),
    ParameterSpec('stamped', bool, True, 'publish TwistStamped (true) or Twist (false)', read_only=True),
    ParameterSpec('lockstep', bool, False, 'publish on /clock ticks at control-period times, stamped with them',
                  read_only=True),
    ParameterSpec('start_time', float, -1.0, 'clock time (s) of scenario time 0; -1 = the first tick '
                  '(not in lockstep: the first tick with a cmd_vel subscriber)',
                  minimum=-1.0, read_only=True,
                  check=lambda value: None if value == -1.0 or value >= 0.0 else 'must be -1 or >= 0'),
    ParameterSpec('exit_when_done', bool, True, 'exit (code 0) after the final zero command; false: keep '
                  'publishing zero', read_only=True),
    ParameterSpec('frame_prefix', str, '', 'prefix of the frame ids (multi-robot)', read_only=True),
)


class ScenarioPlayer(Node):
    """Publishes the commands of one scenario (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('scenario_player', **kwargs)
        v = declare_parameters(self, PLAYER_PARAMETERS)
        directory = Path(get_package_share_directory('omnibase_control')) / 'config' / 'scenarios'
        self._scenario = load_scenario(resolve_scenario(v['scenario'], directory))
        if self._scenario.uses_fixed_frame and not v['stamped']:
            raise ValueError(f"scenario '{self._scenario.name}' has odom segments, which need TwistStamped "
                             '(frame_id odom): set stamped:=true')
        self._stamped = v['stamped']
        self._prefix = v['frame_prefix']
        self._exit_when_done = v['exit_when_done']
        self._period_ns = round(1e9 / v['rate'])
        self._start_ns: int | None = None if v['start_time'] < 0.0 else round(v['start_time'] * 1e9)
        self._fixed_start = self._start_ns is not None
        self._last_clock_ns: int | None = None
        self._last_period: int | None = None
        self._ahead_ns: int | None = None  # lockstep: the latest period time whose command is out
        self._done = False
        self._writer = TwistWriter(self._stamped)
        self._last_msg: bytes | None = None
        self._publisher = self.create_publisher(TwistStamped if self._stamped else Twist, CMD_VEL_TOPIC, STREAM_DEPTH)
        if v['lockstep']:
            qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
            self._clock_sub = self.create_subscription(ClockMessage, CLOCK_TOPIC, self._on_clock, qos, raw=True)
        else:
            self.create_timer(1.0 / v['rate'], self._on_timer)
        self._lockstep = v['lockstep']
        self._clock_found = not self._lockstep
        self._subscribers = 0
        # also the tick that lets SIGINT through while the clock is silent (a paused simulator)
        self.create_timer(_WATCH_PERIOD, self._watch_peers, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f"playing scenario '{self._scenario.name}' ({self._scenario.duration:g} s, "
            f"{len(self._scenario.segments)} segments) as {'TwistStamped' if self._stamped else 'Twist'} "
            f"at {v['rate']:g} Hz{', lockstep' if v['lockstep'] else ''}")

    def _watch_peers(self) -> None:
        """Re-send the last command to every new cmd_vel subscriber; lockstep: say when /clock is found.

        A command published before the controller subscribed is lost (volatile QoS), and in
        lockstep the controller would wait for it: a new subscriber gets the last command again
        (the same stamp, so the same command), or, before the first tick, the command of
        ``start_time``. The log line 'lockstep: /clock publisher found' tells an orchestrator
        that no tick will be missed from then on.
        """
        if not self._clock_found and self._clock_sub.get_publisher_count():
            self._clock_found = True
            self.get_logger().info(CLOCK_FOUND)
        subscribers = self._publisher.get_subscription_count()
        if subscribers > self._subscribers:
            if self._last_msg is not None:
                self._publisher.publish(self._last_msg)
            elif self._lockstep and self._fixed_start:
                segment = self._scenario.segment_at(0.0)
                self._publish(self._start_ns, segment.frame, segment.velocity)
        self._subscribers = subscribers

    def _on_clock(self, data: bytes) -> None:
        try:
            t = read_clock(data)
        except ValueError as error:
            self.get_logger().warning(f'/clock ignored: {error}', throttle_duration_sec=_THROTTLE)
            return
        if self._last_clock_ns is not None and t < self._last_clock_ns:
            self.get_logger().info(f'clock went back to {t * 1e-9:.3f} s: scenario restarts')
            self._last_period = self._ahead_ns = None
            self._start_ns = self._start_ns if self._fixed_start else None
            self._done = False
        self._last_clock_ns = t
        period = (t + _TICK_TOLERANCE_NS) // self._period_ns
        at_period_time = t - period * self._period_ns <= _TICK_TOLERANCE_NS
        if at_period_time and (self._last_period is None or period > self._last_period):
            self._last_period = period
            self._on_tick(t)

    def _on_tick(self, t: int) -> None:
        """Lockstep, at the period time ``t``: the command of t + period (and of t if not out yet)."""
        if self._start_ns is None:
            self._start_ns = t
        ended = self._ended(t)
        last = t if ended else t + self._period_ns  # at the end: no command beyond it
        first = t if self._ahead_ns is None or self._ahead_ns < t else self._ahead_ns + self._period_ns
        for stamp in range(first, last + 1, self._period_ns):
            self._play(stamp)
        self._ahead_ns = last if self._ahead_ns is None else max(last, self._ahead_ns)
        if ended:
            self._finish(t)

    def _on_timer(self) -> None:
        t = self.get_clock().now().nanoseconds
        if self._play(t) and self._ended(t):
            self._finish(t)

    def _ended(self, t: int) -> bool:
        """Whether the scenario has ended by clock time ``t`` (ns)."""
        start = self._start_ns
        return start is not None and t >= start and self._scenario.segment_at((t - start) * 1e-9) is None

    def _play(self, t: int) -> bool:
        """Publish the command valid at clock time ``t`` (ns), stamped ``t``; False if nobody would hear it yet."""
        if self._start_ns is None:
            if not self._publisher.get_subscription_count():
                return False  # nobody would hear the start of the scenario yet (discovery takes seconds)
            self._start_ns = t
        segment = self._scenario.segment_at((t - self._start_ns) * 1e-9)
        if segment is None:
            self._publish(t, CHASSIS_FRAME, _ZERO)
        else:
            self._publish(t, segment.frame, segment.velocity)
        return True

    def _finish(self, t: int) -> None:
        """The scenario ended at clock time ``t``: say so once, and exit with ``exit_when_done``."""
        if self._done:
            return
        self._done = True
        self.get_logger().info(f"scenario '{self._scenario.name}'{SCENARIO_DONE}{t * 1e-9:.3f} s")
        if self._exit_when_done:
            # Time for the last command to arrive, well inside a lockstep timeout: in lockstep
            # the controller waits for the next stamped command until this publisher is gone.
            self._publisher.wait_for_all_acked(Duration(seconds=_FINAL_ACK_WAIT))
            rclpy.try_shutdown(context=self.context)

    def _publish(self, t: int, frame: str, velocity: tuple[float, float, float]) -> None:
        msg = self._writer.pack(t, self._prefix + frame, velocity)
        self._publisher.publish(msg)
        self._last_msg = msg

    def on_shutdown(self) -> None:
        """Stop the base on Ctrl-C: one zero command."""
        if not self._done:
            self._publish(self.get_clock().now().nanoseconds, CHASSIS_FRAME, _ZERO)


def main(args: list[str] | None = None) -> int:
    """``ros2 run omnibase_control scenario_player``."""
    return run_node(ScenarioPlayer, args)
