"""The simulator's timing protocol: pacing, pause and step, lockstep, on one physics thread (no ROS).

:class:`PhysicsLoop` runs a :class:`~omnibase_sim.simulation.Simulation` in its own thread,
paced by a :class:`~omnibase_sim.pacing.Pacer`, and calls back what the node wires to the
graph: ``publish_clock`` every ``clock_period_steps`` steps and with each state,
``publish_state`` every ``state_period_steps`` steps, ``take_commands`` once per wake-up when
running free, ``peers_ready`` before a lockstep start, ``log`` and ``on_failure``.  One
condition variable (:attr:`PhysicsLoop.lock`) guards the simulation: the physics thread holds it
for each step and its publications, every input (:meth:`~PhysicsLoop.command`,
:meth:`~PhysicsLoop.push`, :meth:`~PhysicsLoop.reset`, :meth:`~PhysicsLoop.step`) takes it through
:attr:`PhysicsLoop.turn`, which counts the thread in: unpaced, the physics thread would take the
lock back within a microsecond of freeing it and starve the others, so after a step it waits until
those counted in have had it.

The protocol:

- Started paused (``start_paused``), nothing goes out until the first resume or the first step
  call; then ``/clock`` and the state at the start time go out once, to whoever is there then.
- Lockstep: before t = 0 the thread waits for ``peers_ready()`` (a reader of the state and a
  writer of the commands), then at each control-period boundary (every ``state_period_steps``
  steps) for the command stamped with the current sim time.  It latches inputs only there, so the
  trajectory depends on the commands, not on when they arrive.  No such command within
  ``lockstep_timeout`` (wall s) of reaching the boundary: logged, and the period runs with the
  torque held.  Unpaced (factor 0), an answer that finds the thread waiting for it runs the
  period at once in the caller's thread (the executor's), the same steps and publications: no
  hand-over to the physics thread and back, and the period's messages go out together.
- Running free, pending inputs are latched at every step, and the commands that arrived are
  taken by the physics thread once per wake-up of the pacer (and at the start of each step call).
- :meth:`~PhysicsLoop.step` runs steps at once in the caller's thread, only while paused.
- :meth:`~PhysicsLoop.pause`, :meth:`~PhysicsLoop.stop` and :meth:`~PhysicsLoop.wake` (a new
  pacing rate) end any wait of the physics thread at once: the pause wait, the peers wait, the
  answer wait and a pacing sleep longer than ``NAP_S``.
- A step the simulation refuses (a non-finite or huge state) keeps the last good state and drops
  the inputs; the thread logs it and goes on.  Any other exception ends the thread with
  ``on_failure(traceback)``, unless it is stopping.
"""
from __future__ import annotations

import enum
import time
import traceback
from collections.abc import Callable, Sequence
from threading import Condition, Event, Lock, Thread, current_thread

from omnibase_model.exceptions import StepRefusedError

from .pacing import Pacer
from .simulation import NS_PER_S, Simulation

__all__ = ['NAP_S', 'LoopEvent', 'PhysicsLoop']

NAP_S = 0.01
"""Pacing sleeps up to this (s) are uninterruptible ``sleep`` calls (cheaper than Event.wait); also
the poll period of the lockstep peers wait."""
_LET_IN_POLL_S = 50e-6  # s: how often the physics thread looks whether a waiting thread got the lock
_LET_IN_S = 0.01  # s: the longest it lets them in for (a thread that took the lock may hold it on)


class LoopEvent(enum.Enum):
    """What a ``log(event, message)`` call reports; the node decides its severity and throttling."""

    INFO = 'info'
    """Start-up and scheduling notes: once each."""
    LOCKSTEP_TIMEOUT = 'lockstep timeout'
    """No command for the current boundary within ``lockstep_timeout``: at most once per timeout."""
    STEP_REFUSED = 'step refused'
    """A step would have left the state non-finite or huge: possibly every step."""
    TORQUE_EXPIRED = 'torque expired'
    """The held torque outlived ``command_timeout`` (zero torque, or the brake): possibly every command."""


class _Turns:
    """The simulation's lock as the other threads take it: they count themselves in first, so that the
    physics thread, which would take the lock again at once (unpaced, a lock freed and taken back within
    a microsecond), lets them have it (:meth:`let_in`)."""

    def __init__(self, lock: Condition) -> None:
        self._lock = lock
        self._count = Lock()
        self.waiting = 0
        """Threads counted in and not yet holding the lock."""

    def __enter__(self) -> Condition:
        with self._count:
            self.waiting += 1
        self._lock.acquire()
        with self._count:
            self.waiting -= 1
        return self._lock

    def __exit__(self, *exc: object) -> None:
        self._lock.release()

    def let_in(self) -> None:
        """Physics thread, lock not held: wait until each counted thread holds (or held) the lock."""
        deadline = time.monotonic() + _LET_IN_S
        while self.waiting and time.monotonic() < deadline:
            time.sleep(_LET_IN_POLL_S)


class PhysicsLoop:
    """The physics thread of the simulator (see the module docstring).

    Parameters
    ----------
    sim : Simulation
        Stepped and read only with :attr:`lock` held.
    lockstep, start_paused : bool
    real_time_factor : float
        Sim seconds per wall second; 0 runs unpaced (:attr:`pacer` ``.factor`` changes it).
    steps_per_wakeup : int
        Steps per wake-up of the pacer (:attr:`pacer` ``.steps_per_wakeup`` changes it).
    state_period_steps, clock_period_steps : int
        Steps between state publications (the control period in lockstep) and between /clock
        publications (>= 1; attributes of the same names change them).
    lockstep_timeout : float
        Wall time (s) the answer of a boundary is waited for (attribute of the same name).
    thread_priority : int
        Priority ``set_priority`` gets while paced (0: normal scheduling).
    publish_clock : callable
        ``publish_clock(time_ns)``, lock held.
    publish_state : callable
        ``publish_state()`` of ``sim`` at its current time, lock held.
    take_commands : callable
        ``take_commands()``, running free, lock held: hands the commands that arrived to
        :meth:`command` (the lock is re-entrant).
    peers_ready : callable
        Lockstep: whether the state has a reader and the commands a writer.
    set_priority : callable
        ``set_priority(priority)`` of the calling thread (0: normal); None, or why it was refused.
    log : callable
        ``log(event, message)`` with a :class:`LoopEvent`.
    on_failure : callable
        ``on_failure(traceback_text)``: the physics thread ended on an unexpected exception.
    clock : callable
        Monotonic nanoseconds (``time.monotonic_ns``; a fake one in tests).
    sleep : callable
        ``sleep(seconds)``, uninterruptible (``time.sleep``): the short pacing sleeps and the peers poll.
    """

    def __init__(self, sim: Simulation, *, lockstep: bool, start_paused: bool, real_time_factor: float,
                 steps_per_wakeup: int, state_period_steps: int, clock_period_steps: int, lockstep_timeout: float,
                 thread_priority: int, publish_clock: Callable[[int], None], publish_state: Callable[[], None],
                 take_commands: Callable[[], None], peers_ready: Callable[[], bool],
                 set_priority: Callable[[int], str | None], log: Callable[[LoopEvent, str], object],
                 on_failure: Callable[[str], object], clock: Callable[[], int] = time.monotonic_ns,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self._sim = sim
        self.lockstep = lockstep
        self.state_period_steps = state_period_steps
        self.clock_period_steps = clock_period_steps
        self.lockstep_timeout = lockstep_timeout
        self._thread_priority = thread_priority
        self._publish_clock, self._publish_state, self._take_commands = publish_clock, publish_state, take_commands
        self._peers_ready, self._set_priority, self._log, self._on_failure = peers_ready, set_priority, log, on_failure
        self._clock, self._sleep = clock, sleep
        self._lock = Condition()
        self._turns = _Turns(self._lock)
        self._wake = Event()
        self._paused = start_paused
        self._started = False  # whether the initial /clock and state went out
        self._stopping = False
        self._answered_ns: int | None = None  # header stamp of the last command (lockstep: the answer)
        self._parked = False  # lockstep: the physics thread waits at a boundary for its answer
        self._reached_ns = 0  # clock() when the current boundary was reached (the answer's timeout starts)
        self._priority = 0  # the physics thread's current priority (0: normal)
        self._thread: Thread | None = None
        self.pacer = Pacer(NS_PER_S / sim.physics_rate, real_time_factor, self._nap, clock,
                           steps_per_wakeup=steps_per_wakeup, yield_unpaced=not lockstep)
        """Deadlines and late-step counts; change its ``factor`` and ``steps_per_wakeup`` with the lock held."""

    @property
    def lock(self) -> Condition:
        """The re-entrant lock of the simulation (the condition its waits use)."""
        return self._lock

    @property
    def turn(self) -> _Turns:
        """The lock as another thread takes it (``with loop.turn:``) to change what a step reads: counted
        in, so that the physics thread lets it in after its step."""
        return self._turns

    @property
    def paused(self) -> bool:
        """Whether the physics thread stands still (the step call still steps)."""
        return self._paused

    # --- the physics thread ---------------------------------------------------------------------

    def start(self) -> None:
        """Run :meth:`run` in a daemon thread named ``physics``."""
        self._thread = Thread(target=self.run, name='physics', daemon=True)
        self._thread.start()

    def run(self) -> None:
        """The physics thread's body: until :meth:`stop` (or a failure, reported by ``on_failure``)."""
        try:
            with self._lock:  # started paused: the first state goes out on resume, to whoever is there then
                self._lock.wait_for(lambda: not self._paused or self._stopping)
            if self._stopping or (self.lockstep and not self._wait_for_peers()):
                return
            with self._lock:
                self._publish_initial_state()
            self.pacer.restart()
            while self._next_step():
                pass
        except Exception:  # noqa: BLE001 - the thread must not die silently
            if not self._stopping:
                self._on_failure(traceback.format_exc())

    def _wait_for_peers(self) -> bool:
        """Lockstep: hold t = 0 until ``peers_ready()``; False when stopped meanwhile."""
        self._log(LoopEvent.INFO, 'lockstep: holding t = 0 until the state has a subscriber and the torque '
                                  'command a publisher')
        while not self._stopping:
            if self._peers_ready():
                return True
            self._sleep(NAP_S)
        return False

    def _next_step(self) -> bool:
        """Pace, wait for the lockstep answer, run one step; False once stopping."""
        if self._wake.is_set():  # first: a pause or stop from here on ends the pacing sleep below
            self._wake.clear()
        if self._paused:  # read without the lock, then waited for under it
            with self._lock:
                self._lock.wait_for(lambda: not self._paused or self._stopping)
            self.pacer.restart()
        if self._stopping:
            return False
        self._schedule()
        if self.pacer.wait() is None:
            return True  # woken by a pause, a rate change or the stop: look again
        with self._lock:
            boundary = self._sim.steps % self.state_period_steps == 0
            if self._paused or self._stopping or (self.lockstep and boundary and not self._await_answer()):
                return not self._stopping
            self._advance(latch=boundary or not self.lockstep, take_commands=self.pacer.wakeup)
        if self._turns.waiting:
            self._turns.let_in()
        return True

    def _schedule(self) -> None:
        """``thread_priority`` while paced, normal scheduling when unpaced (factor 0)."""
        wanted = self._thread_priority if self.pacer.factor > 0 else 0
        if wanted == self._priority:
            return
        reason = self._set_priority(wanted)
        if reason and wanted:
            self._log(LoopEvent.INFO, f'physics thread keeps normal scheduling (SCHED_FIFO {wanted} refused: '
                                      f'{reason}); late steps are likelier on a loaded machine')
        self._priority = wanted

    def _await_answer(self) -> bool:
        """Lockstep (lock held, released while waiting): the command stamped with the current sim time.

        While the thread waits, an answer may run the period in its caller's thread
        (:meth:`command`); the wait then goes on for the next boundary.  False when paused or
        stopped meanwhile; after ``lockstep_timeout`` logged and True.
        """
        sim = self._sim
        if self._answered_ns == sim.time_ns:
            return True
        self._parked, self._reached_ns = True, self._clock()
        try:
            while True:
                now = sim.time_ns
                remaining = self.lockstep_timeout - (self._clock() - self._reached_ns) / NS_PER_S
                answered = self._lock.wait_for(
                    lambda: self._answered_ns == now or self._paused or self._stopping or sim.time_ns != now,
                    max(remaining, 0.0))
                if self._paused or self._stopping:
                    return False
                if sim.time_ns == now:
                    break
        finally:
            self._parked = False
        if not answered:
            self._log(LoopEvent.LOCKSTEP_TIMEOUT, f'lockstep: no torque command stamped {now / NS_PER_S:.6f} s '
                                                  f'within {self.lockstep_timeout} s; going on with the held torque')
        self.pacer.restart()
        return True

    def _run_answered_period(self) -> None:
        """Lockstep, unpaced (lock held, the physics thread parked): the period of the answer, in this thread.

        An answer given from a publication of this period goes to the physics thread, not deeper here.
        """
        self._parked = False
        try:
            for k in range(self.state_period_steps):
                self._advance(latch=k == 0, take_commands=False)
        except Exception:  # noqa: BLE001 - as on the physics thread
            self._on_failure(traceback.format_exc())
        self._parked, self._reached_ns = True, self._clock()

    def _advance(self, latch: bool, take_commands: bool) -> None:
        """One physics step (lock held): apply pending inputs, integrate, publish /clock and the state.

        Running free, the commands that arrived are taken when ``take_commands`` (once per wake-up
        of the pacer, and at the start of each step call).
        """
        sim = self._sim
        if take_commands and not self.lockstep:
            self._take_commands()
        try:
            expired = sim.step(latch)
        except StepRefusedError as error:
            self._log(LoopEvent.STEP_REFUSED, f'physics: {error}; inputs dropped')
            expired = False
        if expired:
            action = (f'braked (brake_damping = {sim.brake_damping} N m s/rad per wheel)' if sim.braking
                      else 'zero torque')
            self._log(LoopEvent.TORQUE_EXPIRED,
                      f'no torque command for more than command_timeout = {sim.command_timeout} s: {action}')
        state_due = sim.steps % self.state_period_steps == 0
        if state_due or sim.steps % self.clock_period_steps == 0:
            self._publish_clock(sim.time_ns)
        if state_due:
            self._publish_state()

    def _publish_initial_state(self) -> None:
        """/clock and the state at the start time, once: on the first resume or the first step call."""
        if not self._started:
            self._started = True
            self._publish_clock(self._sim.time_ns)
            self._publish_state()

    def _nap(self, seconds: float) -> bool:
        """Pacing sleep; True when woken early (stop, pause, :meth:`wake`)."""
        if seconds <= NAP_S:
            self._sleep(seconds)
            return False
        return self._wake.wait(seconds)

    # --- the other threads (the executor; running free, commands also the physics thread) -------

    def command(self, torque: Sequence[float], stamp_ns: int) -> bool:
        """A validated torque command stamped ``stamp_ns`` (the lockstep answer of that time).

        Returns whether it was clipped to the simulation's torque limit.
        """
        with self._turns:
            clipped = self._sim.command(torque)
            self._answered_ns = stamp_ns
            if (self._parked and stamp_ns == self._sim.time_ns and self.pacer.factor == 0
                    and not self._paused and not self._stopping):
                self._run_answered_period()
            else:
                self._lock.notify_all()
        return clipped

    def push(self, wrench: Sequence[float], duration: float) -> None:
        """A validated fixed-frame wrench, to act for ``duration`` s of sim time from the next latch."""
        with self._turns:
            self._sim.push(wrench, duration)

    def reset(self, pose: Sequence[float], twist: Sequence[float]) -> None:
        """Put the base at a validated ``pose`` with ``twist`` (sim time runs on)."""
        with self._turns:
            self._sim.reset(pose, twist)

    def pause(self) -> bool:
        """Stop the physics thread's steps; return whether it was running."""
        return self._set_paused(True)

    def resume(self) -> bool:
        """Let the physics thread step again (the first time: publish the start state); return whether it was paused."""
        return self._set_paused(False)

    def _set_paused(self, paused: bool) -> bool:
        with self._turns:
            changed = self._paused != paused
            self._paused = paused
            self._lock.notify_all()
        self._wake.set()
        return changed

    def step(self, steps: int) -> bool:
        """Run ``steps`` steps now, in the calling thread; False (nothing done) unless paused.

        The first call publishes the start state first; lockstep latches inputs at the boundaries
        only and waits for no answer.
        """
        with self._turns:
            if not self._paused:
                return False
            self._publish_initial_state()
            for k in range(steps):
                self._advance(latch=not self.lockstep or self._sim.steps % self.state_period_steps == 0,
                              take_commands=k == 0)
        return True

    def wake(self) -> None:
        """End a pacing sleep now (after a change of the rate): the next deadline is at the new rate."""
        self._wake.set()

    def stop(self, timeout: float = 5.0) -> bool:
        """End the physics thread (joined up to ``timeout`` s unless called from it); False if already stopping."""
        with self._turns:
            if self._stopping:
                return False
            self._stopping = True
            self._lock.notify_all()
        self._wake.set()
        if self._thread is not None and self._thread is not current_thread():
            self._thread.join(timeout)
        return True
