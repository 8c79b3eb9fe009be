"""How the simulator keeps up with the wall clock, over windows between two reports."""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import NamedTuple

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from omnibase_ros.conversions import time_from_ns
from std_msgs.msg import Header

__all__ = ['LATE_SHARE_WARNING', 'RateReport', 'RateWindow']

LATE_SHARE_WARNING = 0.01
"""Share of late steps in a window above which the diagnostic level is WARN."""


class RateReport(NamedTuple):
    """One window: sim time at its end (s), achieved and target real-time factor, late steps."""

    sim_time: float
    real_time_factor: float
    target_real_time_factor: float
    late_steps: int
    paced_steps: int
    late_steps_total: int
    paused: bool

    @property
    def late_share(self) -> float:
        return self.late_steps / self.paced_steps if self.paced_steps else 0.0

    def summary(self) -> str:
        """The log line."""
        return (f'sim time {self.sim_time:.3f} s, real-time factor {self.real_time_factor:.3f} '
                f'(target {self.target_real_time_factor:g}), late steps {self.late_steps} of '
                f'{self.paced_steps} ({100 * self.late_share:.3f} %), {self.late_steps_total} late in total'
                f'{", paused" if self.paused else ""}')

    def diagnostics(self, name: str, stamp_ns: int) -> DiagnosticArray:
        """The report as a diagnostic_msgs status named ``name``, stamped in sim time."""
        level = DiagnosticStatus.WARN if self.late_share > LATE_SHARE_WARNING else DiagnosticStatus.OK
        status = DiagnosticStatus(level=level, name=name, message=self.summary(), hardware_id='omnibase_sim',
                                  values=[KeyValue(key=k, value=str(v)) for k, v in self._asdict().items()])
        return DiagnosticArray(header=Header(stamp=time_from_ns(stamp_ns)), status=[status])


class RateWindow:
    """Differences of sim time and step counters against wall time since the previous report."""

    def __init__(self, clock: Callable[[], int] = time.monotonic_ns) -> None:
        self._clock = clock
        self._last = (clock(), 0, 0, 0)

    def report(self, sim_ns: int, paced_steps: int, late_steps: int, target: float, paused: bool) -> RateReport:
        """Close the window at these totals and open the next one."""
        now = (self._clock(), sim_ns, paced_steps, late_steps)
        wall, sim, paced, late = (b - a for a, b in zip(self._last, now))
        self._last = now
        return RateReport(sim_ns / 1e9, sim / wall if wall else 0.0, target, late, paced, late_steps, paused)
