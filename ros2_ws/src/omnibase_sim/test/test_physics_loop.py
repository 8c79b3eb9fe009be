"""PhysicsLoop without ROS, on a fake monotonic clock: start, pause and step, lockstep, waits, publications.

Most tests run the thread body in the test thread (``run()``), with callbacks that answer, stop or
change the loop at chosen steps; the ones about a wait of the physics thread run it in its thread
and watch its condition variable to know where it blocks.  Trajectories are set against a
:class:`~omnibase_sim.simulation.Simulation` (or the model's integrator) stepped by hand with the
inputs the protocol must apply.
"""
from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from fractions import Fraction

import pytest

from omnibase_model import BaseParameters, MidpointIntegrator
from omnibase_sim import physics_loop
from omnibase_sim.physics_loop import NAP_S, LoopEvent, PhysicsLoop
from omnibase_sim.simulation import NS_PER_S, Simulation

from fake_clock import FakeClock

MS = 1_000_000
PARAMS = BaseParameters(wheel_friction=0.002)
A, B, C = [0.12, -0.05, 0.08], [-0.07, 0.02, 0.1], [0.3, 0.3, 0.3]


class WatchedCondition(threading.Condition):
    """A condition variable that tells whether (and how often) a thread waits on it."""

    def __init__(self) -> None:
        super().__init__()
        self.waits = 0
        self.waiting = False

    def wait(self, timeout: float | None = None) -> bool:
        self.waits += 1
        self.waiting = True
        try:
            return super().wait(timeout)
        finally:
            self.waiting = False


class Harness:
    """A PhysicsLoop whose callbacks record what it publishes, takes and logs.

    ``on_state(harness, time_ns)`` and ``on_clock(harness, time_ns)`` run in the publishing thread
    with the loop's lock held (a fake controller answers from there; a test stops from there).
    """

    def __init__(self, *, lockstep: bool = False, start_paused: bool = False, factor: float = 0.0,
                 steps_per_wakeup: int = 1, physics_rate: int = 1000, period: int = 10, clock_period: int = 1,
                 lockstep_timeout: float = 30.0, thread_priority: int = 0,
                 peers_ready: Callable[[], bool] = lambda: True,
                 on_state: Callable[[Harness, int], None] = lambda h, t: None,
                 on_clock: Callable[[Harness, int], None] = lambda h, t: None,
                 take_commands: Callable[[Harness], None] = lambda h: None,
                 set_priority: Callable[[int], str | None] = lambda priority: None) -> None:
        self.fake = FakeClock()
        self.sim = Simulation(PARAMS, physics_rate, command_timeout=10.0)
        self.clocks: list[int] = []
        self.clock_walls: list[int] = []
        self.states: list[tuple[int, list[float], list[float]]] = []  # (time, state, applied torque)
        self.taken_at: list[int] = []  # sim.steps at each take_commands
        self.events: list[tuple[LoopEvent, str]] = []
        self.failures: list[str] = []
        self._on_state, self._on_clock, self._take = on_state, on_clock, take_commands
        self.loop = PhysicsLoop(
            self.sim, lockstep=lockstep, start_paused=start_paused, real_time_factor=factor,
            steps_per_wakeup=steps_per_wakeup, state_period_steps=period, clock_period_steps=clock_period,
            lockstep_timeout=lockstep_timeout, thread_priority=thread_priority, publish_clock=self._clock,
            publish_state=self._state, take_commands=self._take_commands, peers_ready=peers_ready,
            set_priority=set_priority, log=lambda event, text: self.events.append((event, text)),
            on_failure=self.failures.append, clock=self.fake, sleep=self.fake.sleep)

    def _clock(self, time_ns: int) -> None:
        self.clock_walls.append(self.fake.now)
        self.clocks.append(time_ns)
        self._on_clock(self, time_ns)

    def _state(self) -> None:
        snapshot = self.sim.snapshot()
        self.states.append((snapshot.time_ns, list(self.sim.state), list(snapshot.torque)))
        self._on_state(self, snapshot.time_ns)

    def _take_commands(self) -> None:
        self.taken_at.append(self.sim.steps)
        self._take(self)

    def state_times(self) -> list[int]:
        return [t for t, _, _ in self.states]


def _until(predicate: Callable[[], bool], timeout: float = 10.0) -> None:
    """Poll ``predicate`` (what another thread does) until it holds."""
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, 'the loop never got there'
        time.sleep(0.001)


def _stop_at(time_ns: int) -> Callable[[Harness, int], None]:
    def stop(h: Harness, now: int) -> None:
        if now >= time_ns:
            h.loop.stop()
    return stop


def _answer_all_but(*unanswered_ms: int, law: Callable[[Harness, int], list[float]] = lambda h, t: A,
                    stop_ms: int | None = None) -> Callable[[Harness, int], None]:
    """A fake lockstep controller: the state of t gets ``law(h, t)`` stamped t, except the unanswered ones."""
    def answer(h: Harness, t: int) -> None:
        if stop_ms is not None and t >= stop_ms * MS:
            h.loop.stop()
        elif t not in [ms * MS for ms in unanswered_ms]:
            h.loop.command(law(h, t), t)
    return answer


def _a_then_b(h: Harness, t: int) -> list[float]:
    return B if t >= 20 * MS else A


def _offline(torques: list[list[float] | None], steps_per_period: int = 10, rate: int = 1000) -> list[list[float]]:
    """States at each period boundary of a Simulation stepped by hand: ``torques[k]`` latched at the
    start of period k (None: no new command, the torque held)."""
    sim = Simulation(PARAMS, rate, command_timeout=10.0)
    states = [list(sim.state)]
    for torque in torques:
        if torque is not None:
            sim.command(torque)
        sim.latch()
        for _ in range(steps_per_period):
            sim.step()
        states.append(list(sim.state))
    return states


def _new_physics_thread(before: set[threading.Thread]) -> threading.Thread:
    thread, = [t for t in threading.enumerate() if t not in before and t.name == 'physics']
    return thread


@pytest.fixture
def watched(monkeypatch) -> None:
    """Loops built in the test use a WatchedCondition (``h.loop.lock``)."""
    monkeypatch.setattr(physics_loop, 'Condition', WatchedCondition)


# --- start, pause, step ---------------------------------------------------------------------------

def test_started_paused_nothing_goes_out_until_resume_then_the_start_state_once(watched) -> None:
    h = Harness(start_paused=True, on_state=_stop_at(30 * MS))
    h.loop.start()
    _until(lambda: h.loop.lock.waiting)
    assert h.clocks == [] and h.states == []
    assert h.loop.resume() and not h.loop.resume()  # the second one: already running
    _until(lambda: len(h.states) == 4)
    assert h.state_times() == [0, 10 * MS, 20 * MS, 30 * MS]
    assert h.clocks == [k * MS for k in range(31)]


def test_the_first_step_call_sends_the_start_state_and_resume_does_not_repeat_it(watched) -> None:
    h = Harness(start_paused=True, on_state=_stop_at(50 * MS))
    h.loop.start()
    _until(lambda: h.loop.lock.waiting)
    assert h.loop.step(3)
    assert h.state_times() == [0] and h.clocks == [0, 1 * MS, 2 * MS, 3 * MS]
    assert h.loop.step(7) and h.state_times() == [0, 10 * MS]
    h.loop.resume()
    _until(lambda: len(h.states) == 6)
    assert h.state_times() == [k * 10 * MS for k in range(6)]
    assert h.clocks == [k * MS for k in range(51)]
    assert h.sim.steps_since_reset == 50


def test_step_is_refused_while_running_and_does_nothing() -> None:
    h = Harness()
    assert not h.loop.step(5)
    assert (h.sim.steps, h.clocks, h.states) == (0, [], [])
    h.loop.pause()
    assert h.loop.step(5) and h.sim.steps == 5


@pytest.mark.parametrize('rate', [1000, 400], ids=['1kHz', '400Hz'])
def test_state_every_period_and_clock_every_clock_period_steps_and_with_each_state(rate: int) -> None:
    h = Harness(start_paused=True, physics_rate=rate, period=10, clock_period=4)
    assert h.loop.step(60)
    ns = [int(Fraction(k, rate) * NS_PER_S) for k in range(61)]  # t_k = k / rate, to the nanosecond
    assert h.state_times() == ns[::10]
    assert h.clocks == [ns[k] for k in range(61) if k % 4 == 0 or k % 10 == 0]
    h.loop.clock_period_steps = 1  # as a parameter change sets them
    h.loop.state_period_steps = 5
    assert h.loop.step(10)
    ns = [int(Fraction(k, rate) * NS_PER_S) for k in range(71)]
    assert h.clocks[-10:] == ns[61:71] and h.state_times()[-2:] == [ns[65], ns[70]]


def test_running_free_the_thread_publishes_the_same_way() -> None:
    h = Harness(period=10, clock_period=3, on_state=_stop_at(60 * MS))
    h.loop.run()
    assert h.state_times() == [k * 10 * MS for k in range(7)]
    assert h.clocks == [k * MS for k in range(61) if k % 3 == 0 or k % 10 == 0]
    assert h.failures == []


def test_paced_steps_start_at_their_wakeups_deadlines_on_the_wall_clock() -> None:
    h = Harness(factor=1.0, steps_per_wakeup=10, on_state=_stop_at(40 * MS))
    h.loop.run()
    # Wake-up j runs steps 10 j + 1 ... 10 j + 10 from the deadline of its first step on.
    walls = h.clock_walls[1:]
    assert walls == [(10 * ((k - 1) // 10) + 1) * MS for k in range(1, 41)]
    assert (h.loop.pacer.paced_steps, h.loop.pacer.late_steps) == (40, 0)


def test_running_free_commands_are_taken_once_per_wakeup_and_applied_from_that_step() -> None:
    torques = iter([[0.01 * n, 0.0, -0.01 * n] for n in range(1, 100)])
    h = Harness(factor=1.0, steps_per_wakeup=4, period=4, on_state=_stop_at(20 * MS),
                take_commands=lambda h: h.loop.command(next(torques), 0))
    h.loop.run()
    assert h.taken_at == [0, 4, 8, 12, 16]
    # The state after wake-up n (steps 4n+1 ... 4n+4) shows the command taken at its start.
    assert [torque for _, _, torque in h.states[1:]] == [[0.01 * n, 0.0, -0.01 * n] for n in range(1, 6)]
    stepped = Harness(start_paused=True)
    stepped.loop.step(3)
    stepped.loop.step(2)
    assert stepped.taken_at == [0, 3]  # a step call takes them at its start


def test_a_paced_thread_asks_for_its_priority_and_normal_scheduling_when_unpaced() -> None:
    asked: list[int] = []

    def set_priority(priority: int) -> str | None:
        asked.append(priority)
        return 'Operation not permitted' if priority else None

    def unpace(h: Harness, t: int) -> None:
        if t == 20 * MS:
            h.loop.pacer.factor = 0.0
        _stop_at(40 * MS)(h, t)

    h = Harness(factor=1.0, thread_priority=50, set_priority=set_priority, on_state=unpace)
    h.loop.run()
    assert asked == [50, 0]
    infos = [text for event, text in h.events if event is LoopEvent.INFO]
    assert len(infos) == 1 and 'SCHED_FIFO 50 refused: Operation not permitted' in infos[0]


# --- lockstep --------------------------------------------------------------------------------------

def _momentum_law(h: Harness, t: int) -> list[float]:
    """A deterministic feedback on the simulated momenta, nonlinear."""
    return [0.05 * math.tanh(ref - 100.0 * p) for ref, p in zip((1.5, -1.0, 0.5), h.sim.state[3:6])]


def test_lockstep_waits_for_its_peers_before_t0_then_answers_latch_at_the_boundaries() -> None:
    polls: list[int] = []

    def peers_ready() -> bool:
        polls.append(len(h.clocks) + len(h.states))
        return len(polls) > 3

    answers: list[list[float]] = []

    def answer(h: Harness, t: int) -> list[float]:
        answers.append(_momentum_law(h, t))
        return answers[-1]

    h = Harness(lockstep=True, peers_ready=peers_ready, on_state=_answer_all_but(stop_ms=80, law=answer))
    h.loop.run()
    assert polls == [0, 0, 0, 0]  # nothing went out before the peers were there
    assert h.fake.sleeps[:3] == [NAP_S] * 3
    assert h.events[0][0] is LoopEvent.INFO and 'holding t = 0' in h.events[0][1]
    assert h.state_times() == [k * 10 * MS for k in range(9)]
    assert [state for _, state, _ in h.states] == _offline(answers[:8])
    assert h.taken_at == []  # in lockstep the executor delivers the commands


def test_a_lockstep_answer_that_never_comes_times_out_with_a_log_and_the_torque_held() -> None:
    h = Harness(lockstep=True, lockstep_timeout=0.05,
                on_state=_answer_all_but(10, law=_a_then_b, stop_ms=40))
    h.loop.run()
    assert h.state_times() == [k * 10 * MS for k in range(5)]
    timeouts = [text for event, text in h.events if event is LoopEvent.LOCKSTEP_TIMEOUT]
    assert timeouts == ['lockstep: no torque command stamped 0.010000 s within 0.05 s; going on with the held torque']
    assert [torque for _, _, torque in h.states[1:]] == [A, A, B, B]
    assert [state for _, state, _ in h.states] == _offline([A, None, B, B])


def test_a_missed_answer_that_arrives_late_does_not_answer_the_next_boundary() -> None:
    def late_answer(h: Harness, t: int) -> None:
        if t == 15 * MS:
            h.loop.command(C, 10 * MS)  # the answer to 10 ms, after its timeout

    h = Harness(lockstep=True, lockstep_timeout=0.05, on_clock=late_answer,
                on_state=_answer_all_but(10, 20, stop_ms=30))
    h.loop.run()
    timeouts = [text for event, text in h.events if event is LoopEvent.LOCKSTEP_TIMEOUT]
    assert len(timeouts) == 2 and '0.010000 s' in timeouts[0] and '0.020000 s' in timeouts[1]
    # 10-20 ms the torque of 0 ms held; at 20 ms, no answer of its own: the newest command, C.
    assert [torque for _, _, torque in h.states[1:]] == [A, A, C]
    assert [state for _, state, _ in h.states] == _offline([A, None, C])


def test_a_pause_ends_a_lockstep_wait_a_step_call_runs_and_resume_waits_for_the_next_answer(watched) -> None:
    h = Harness(lockstep=True, on_state=_answer_all_but(10, law=_a_then_b, stop_ms=30))
    h.loop.start()
    _until(lambda: h.state_times()[-1:] == [10 * MS] and h.loop.lock.waiting)  # waiting for 10 ms
    waits = h.loop.lock.waits
    assert h.loop.pause()
    _until(lambda: h.loop.lock.waits > waits and h.loop.lock.waiting)  # now the pause wait
    assert h.loop.step(5) and h.sim.steps == 15  # the physics thread did not step meanwhile
    h.loop.resume()
    _until(lambda: len(h.states) == 4)
    assert h.state_times() == [0, 10 * MS, 20 * MS, 30 * MS]
    assert [e for e, _ in h.events if e is LoopEvent.LOCKSTEP_TIMEOUT] == []  # the pause ended the wait
    assert [torque for _, _, torque in h.states[1:]] == [A, A, B]
    assert [state for _, state, _ in h.states] == _offline([A, None, B])


def test_unpaced_an_answer_to_the_waiting_thread_runs_its_period_in_the_callers_thread(watched) -> None:
    publishers: list[str] = []
    h = Harness(lockstep=True, lockstep_timeout=1.0,
                on_state=lambda h, t: publishers.append(threading.current_thread().name))
    h.loop.start()
    answers: list[list[float]] = []
    for k in range(3):
        _until(lambda: h.state_times()[-1:] == [k * 10 * MS] and h.loop.lock.waiting)  # parked at that boundary
        answers.append(_momentum_law(h, k * 10 * MS))
        h.loop.command(answers[-1], k * 10 * MS)
    _until(lambda: len(h.states) >= 5)  # 30 ms never answered: its timeout, then the physics thread's period
    h.loop.stop()
    assert publishers[:5] == ['physics'] + [threading.current_thread().name] * 3 + ['physics']
    timeouts = [text for event, text in h.events if event is LoopEvent.LOCKSTEP_TIMEOUT]
    assert '0.030000 s' in timeouts[0]  # the wait went on from each boundary the answers reached
    assert [state for _, state, _ in h.states[:5]] == _offline(answers + [None])


# --- stop, wake, refused steps, failures -------------------------------------------------------------

def _paused(h: Harness) -> bool:
    return h.loop.lock.waiting


def _at_peers(h: Harness) -> bool:
    return len(h.fake.sleeps) > 0


def _at_answer(h: Harness) -> bool:
    return h.state_times() == [0] and h.loop.lock.waiting


def _pacing(h: Harness) -> bool:
    return h.state_times() == [0]


@pytest.mark.parametrize('settings, where', [
    (dict(start_paused=True), _paused),
    (dict(lockstep=True, peers_ready=lambda: False), _at_peers),
    (dict(lockstep=True), _at_answer),
    (dict(factor=1e-9), _pacing),  # the first step is due in 1e6 s of wall time
], ids=['paused', 'peers', 'answer', 'pacing-sleep'])
def test_stop_ends_each_wait_of_the_physics_thread_at_once(watched, settings, where) -> None:
    h = Harness(**settings)
    before = set(threading.enumerate())
    h.loop.start()
    thread = _new_physics_thread(before)
    _until(lambda: where(h))
    assert h.loop.stop() and not h.loop.stop()
    assert not thread.is_alive(), 'stop did not end the wait'
    assert h.sim.steps == 0 and h.failures == []


def test_wake_ends_a_pacing_sleep_so_that_a_new_rate_takes_effect() -> None:
    h = Harness(factor=1e-9, on_state=_stop_at(30 * MS))  # the first step is due in 1e6 s of wall time
    h.loop.start()
    _until(lambda: h.state_times() == [0])
    with h.loop.lock:
        h.loop.pacer.factor = 0.0
    h.loop.wake()
    _until(lambda: len(h.states) == 4)
    assert h.state_times() == [0, 10 * MS, 20 * MS, 30 * MS]


@pytest.mark.parametrize('huge', [1e300, 1e60], ids=['non-finite', 'beyond-bound'])
def test_a_refused_step_keeps_the_last_good_state_drops_the_inputs_and_goes_on(huge: float) -> None:
    h = Harness(start_paused=True, period=10)
    h.loop.command(A, 0)
    h.loop.step(5)
    h.loop.command([huge, 0.0, 0.0], 0)
    h.loop.step(5)
    refused = [text for event, text in h.events if event is LoopEvent.STEP_REFUSED]
    assert len(refused) == 1 and 'inputs dropped' in refused[0]
    # The model's integrator: A over 5 steps, the state held over the refused one, no input after it.
    integrator, state = MidpointIntegrator(PARAMS, 1e-3), list(Simulation(PARAMS, 1000).state)
    for k in range(10):
        if k < 5:
            integrator.step(state, [0.0, 0.0, 0.0, *A])
        elif k > 5:
            integrator.step(state, [0.0] * 6)
    assert h.states[-1] == (10 * MS, state, [0.0, 0.0, 0.0])
    assert h.clocks == [k * MS for k in range(11)]  # time went on through the refused step
    assert all(math.isfinite(v) for _, s, _ in h.states for v in s)


def test_an_unexpected_exception_ends_the_thread_through_on_failure_unless_stopping() -> None:
    def broken(h: Harness, t: int) -> None:
        if t == 20 * MS:
            raise RuntimeError('publisher gone')

    h = Harness(on_state=broken)
    h.loop.run()
    assert len(h.failures) == 1 and 'RuntimeError: publisher gone' in h.failures[0]
    assert h.state_times() == [0, 10 * MS, 20 * MS]

    def broken_while_stopping(h: Harness, t: int) -> None:
        if t == 20 * MS:
            h.loop.stop()
            raise RuntimeError('publisher destroyed by the shutdown')

    h = Harness(on_state=broken_while_stopping)
    h.loop.run()
    assert h.failures == []


@pytest.mark.parametrize('action, words', [('coast', 'zero torque'), ('brake', 'braked (brake_damping = 0.2')])
def test_the_expired_torque_is_logged_with_what_the_watchdog_does(action, words) -> None:
    h = Harness(start_paused=True)
    h.sim.command_timeout, h.sim.timeout_action, h.sim.brake_damping = 0.005, action, 0.2
    h.loop.command(A, 0)
    assert h.loop.step(20)
    (event, text), = [(e, t) for e, t in h.events if e is LoopEvent.TORQUE_EXPIRED]
    assert 'command_timeout = 0.005 s' in text and words in text
    assert h.sim.braking == (action == 'brake')
