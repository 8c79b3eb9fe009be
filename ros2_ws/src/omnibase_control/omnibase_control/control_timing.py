"""When the controller steps and with which dt: once per joint state, dt from the state stamps.

ROS-free: the node passes times and rates in, and this class calls back ``control``, ``stop`` and
``reset``. Both modes step once per joint state and take dt from the difference of the state
stamps (the sim time that really passed between the two measurements), so a loaded machine that
delays, drops or bunches states changes when a step runs, not what it computes. (A timer on the
node clock did: sim-time jumps gave it irregular dt while the plant's time did not jump, and the
loop oscillated in yaw.)

Free running (``lockstep`` false):

- a state stamped zero right after another stamped zero (a driver that does not stamp) is taken
  as stamped at its arrival on the node clock, with one warning; a first state stamped zero is the
  start of a simulator's time and is taken as it is;
- a state with the stamp of the previous one is a duplicate and ignored; an older one means the
  time went back (a restarted simulator): the controller is reset;
- a state stamped more than ``state_timeout`` before the node clock, while the previous one was
  not, is stale (the backlog of a process that was stopped): skipped, at most ``backlog`` in a row
  (the subscription depth, so a clock that jumped is followed after that many);
- after a gap longer than ``state_timeout`` (the controller or the simulator was stopped) the
  step uses the nominal ``period`` instead of the gap: nothing is integrated over the gap, the
  PID and the limited command continue from where they were (no torque the tracking error does
  not call for);
- a command accepted between two states redoes the latest step with it (``redo``), at most once per
  state: the torque reflects a teleop's command one transport after it arrives, not at the next
  state (half a period later on average);
- :meth:`poll` (a wall-clock timer) stops the output with one zero torque (``stop``) when no state
  arrived for ``state_timeout`` on the node clock; after the node itself was stopped for longer
  than that (its polls did not run) it waits one more ``state_timeout`` for the states that
  arrived meanwhile before judging.

Lockstep (LOCKSTEP protocol): the answer to the state stamped t waits until ``missing(t)`` is
empty (its odom, a command stamped >= t) or ``lockstep_timeout`` of wall time has passed (logged);
a newer state answers the pending one first; the same state again repeats the last answer
(``repeat``); dt is the difference of the answered stamps, ``period`` for the first.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

__all__ = ['ControlTiming']

Rates = Sequence[float]
_NS = 1_000_000_000


class _Pending(NamedTuple):
    """A joint state waiting, in lockstep, for the command and odom of its time."""

    stamp_ns: int
    rates: Rates
    since: float  # monotonic seconds at arrival


class ControlTiming:
    """The step schedule of the controller (see the module docstring).

    Parameters
    ----------
    lockstep : bool
    period : float
        Nominal control period (s): dt of the first step and of the step after a gap.
    state_timeout : float
        Free running: silence (s, node clock) after which the output stops, the longest stamp
        gap taken as dt, and the age beyond which a state is stale.
    backlog : int
        Free running: the most stale states skipped in a row.
    lockstep_timeout : float
        Lockstep: wall time (s) an answer waits for ``missing`` to be empty.
    monotonic : callable
        Wall clock in seconds (``time.monotonic``; a fake one in tests).
    control : callable
        ``control(rates, stamp_ns, dt)`` runs one step for the state stamped ``stamp_ns`` and publishes it.
    redo : callable
        Free running: ``redo(rates, stamp_ns)`` runs the latest step again with the commands held
        now and publishes it.
    stop : callable
        Publishes one zero torque command.
    reset : callable
        Resets the controller (and, in lockstep, forgets the commands): the time went back.
    repeat : callable
        Lockstep: publishes the last answer again.
    missing : callable
        Lockstep: ``missing(stamp_ns)`` lists what the answer to that state still waits for.
    warn : callable
        ``warn(key, message)``: a warning, throttled per key by the caller (key None: every time).
    info : callable
        ``info(message)``.
    """

    def __init__(self, *, lockstep: bool, period: float, state_timeout: float, backlog: int, lockstep_timeout: float,
                 monotonic: Callable[[], float], control: Callable[[Rates, int, float], None],
                 redo: Callable[[Rates, int], None], stop: Callable[[], None], reset: Callable[[], None],
                 repeat: Callable[[], None],
                 missing: Callable[[int], list[str]], warn: Callable[[str | None, str], object],
                 info: Callable[[str], object]) -> None:
        self.lockstep = lockstep
        self.period = period
        self.state_timeout = state_timeout
        self.backlog = backlog
        self.lockstep_timeout = lockstep_timeout
        self._monotonic = monotonic
        self._control, self._redo, self._stop, self._reset, self._repeat = control, redo, stop, reset, repeat
        self._missing, self._warn, self._info = missing, warn, info
        self._stamp: int | None = None  # latest state stamp taken (ns)
        self._received_zero = False  # the latest state arrived stamped zero
        self._arrival: int | None = None  # node clock at the latest state (ns)
        self._last_poll: float | None = None
        self._grace_until: float | None = None
        self.output_on = False
        self._fresh = False  # the latest state taken was stamped within state_timeout of the node clock
        self._skipped = 0  # stale states skipped in a row
        self._latest: tuple[Rates, int] | None = None  # free running: rates and stamp of the step a command may redo
        self._pending: _Pending | None = None
        self._answered: int | None = None

    @property
    def latest_stamp(self) -> int | None:
        """Stamp of the latest joint state taken (ns), or None."""
        return self._stamp

    def on_state(self, stamp_ns: int, rates: Rates, now_ns: int) -> None:
        """A valid joint state stamped ``stamp_ns`` arrived at ``now_ns`` on the node clock."""
        self._arrival = now_ns
        if self.lockstep:
            self._on_lockstep_state(stamp_ns, rates)
            return
        unstamped, self._received_zero = self._received_zero and stamp_ns == 0, stamp_ns == 0
        if unstamped:
            self._warn('zero stamp', 'joint_states stamped zero again: taken as stamped at arrival')
            stamp_ns = now_ns
        lag = (now_ns - stamp_ns) / _NS
        if self._fresh and lag > self.state_timeout and self._skipped < self.backlog:
            self._skipped += 1
            self._warn('stale', f'joint_states stamped {lag:.3f} s before the node clock: stale, skipped')
            return
        self._skipped = 0
        self._fresh = abs(lag) <= self.state_timeout
        previous = self._stamp
        if previous is not None and stamp_ns <= previous:
            if stamp_ns == previous:
                return
            self._info(f'time went back to {stamp_ns / _NS:.3f} s: controller reset')
            self._reset()
            previous = None
        gap = None if previous is None else (stamp_ns - previous) / _NS
        if gap is not None and gap > self.state_timeout:
            self._info(f'joint_states resumed after {gap:.3f} s: this step takes dt = {self.period:g} s')
            gap = None
        self._stamp = stamp_ns
        if not self.output_on:
            self.output_on = True
            self._info('joint_states received: torque output on')
        self._latest = rates, stamp_ns
        self._control(rates, stamp_ns, self.period if gap is None else gap)

    def on_command(self) -> None:
        """Free running: a command was accepted; redo the latest step with it (once per state)."""
        if self._latest is None or not self.output_on:
            return
        rates, stamp_ns = self._latest
        self._latest = None
        self._redo(rates, stamp_ns)

    def poll(self, now_ns: int) -> None:
        """Wall-clock tick: lockstep answers that timed out; free running, the joint-state watchdog."""
        if self.lockstep:
            self.try_answer()
            return
        wall = self._monotonic()
        stalled = self._last_poll is not None and wall - self._last_poll > self.state_timeout
        self._last_poll = wall
        if stalled:  # this node was stopped: the states of meanwhile are still to be read
            self._grace_until = wall + self.state_timeout
        if self._grace_until is not None:
            if wall < self._grace_until:
                return
            self._grace_until = None
        if self._arrival is None:
            self._warn('no joint_states', 'no joint_states: no torque output')
        elif self.output_on and (now_ns - self._arrival) / _NS > self.state_timeout:
            self.output_on = False
            self._stop()
            self._warn('joint_states stopped', 'no joint_states for more than joint_state_timeout = '
                       f'{self.state_timeout:g} s: torque output stopped')

    # ------------------------------------------------------------------ lockstep

    def _on_lockstep_state(self, stamp_ns: int, rates: Rates) -> None:
        if stamp_ns == self._answered:  # the same state again: the same answer
            self._repeat()
            return
        if self._pending is not None and stamp_ns != self._pending.stamp_ns:
            self._warn('overtaken', 'lockstep: a newer joint state arrived before the command of '
                       f'{self._pending.stamp_ns / _NS:.3f} s; answering that one now')
            self._answer()
        if self._stamp is not None and stamp_ns < self._stamp:
            self._info(f'time went back to {stamp_ns / _NS:.3f} s: controller reset')
            self._reset()
            self._answered = None
        self._stamp = stamp_ns
        since = self._pending.since if self._pending is not None else self._monotonic()
        self._pending = _Pending(stamp_ns, rates, since)
        self.try_answer()

    def try_answer(self) -> None:
        """Lockstep: answer the pending state if nothing is missing or its wait timed out."""
        if self._pending is None:
            return
        missing = self._missing(self._pending.stamp_ns)
        if missing:
            if self._monotonic() - self._pending.since < self.lockstep_timeout:
                return
            self._warn(None, f'lockstep: answering the joint state of {self._pending.stamp_ns / _NS:.3f} s without '
                       f"{' and '.join(missing)} after lockstep_timeout = {self.lockstep_timeout:g} s")
        self._answer()

    def _answer(self) -> None:
        pending, self._pending = self._pending, None
        previous = self._answered
        stamp = pending.stamp_ns
        dt = (stamp - previous) * 1e-9 if previous is not None and stamp > previous else self.period
        self._answered = stamp
        self._control(pending.rates, stamp, dt)
