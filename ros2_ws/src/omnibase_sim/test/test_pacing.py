"""Pacing against a fake monotonic clock (deadlines, catch-up, late steps) and the rate reports."""
from __future__ import annotations

from omnibase_sim.pacing import Pacer

from fake_clock import FakeClock

MS = 1_000_000


def _pacer(factor: float, clock: FakeClock) -> Pacer:
    return Pacer(1 * MS, factor, clock.sleep, clock)


def test_on_time_steps_sleep_until_each_deadline() -> None:
    clock = FakeClock()
    pacer = _pacer(1.0, clock)
    starts = []
    for _ in range(5):
        assert pacer.wait() is False
        starts.append(clock.now)
        clock.now += 200_000  # the step takes 0.2 ms
    assert starts == [1 * MS, 2 * MS, 3 * MS, 4 * MS, 5 * MS]
    assert (pacer.paced_steps, pacer.late_steps) == (5, 0)


def test_real_time_factor_scales_the_wall_period() -> None:
    clock = FakeClock()
    pacer = _pacer(4.0, clock)
    for _ in range(8):
        pacer.wait()
    assert clock.now == 2 * MS  # 8 steps of 1 ms of sim time in 2 ms of wall time


def test_falling_behind_runs_the_missed_steps_back_to_back_and_counts_them() -> None:
    clock = FakeClock()
    pacer = _pacer(1.0, clock)
    pacer.wait()  # step 1 due and run at 1 ms
    clock.now += 4_500_000  # a stall: now 5.5 ms, steps 2-5 were due at 2-5 ms
    late = [pacer.wait() for _ in range(5)]
    # Steps 2, 3, 4 start after the deadline of their successor; step 5 (due 5 ms, next 6 ms) does not.
    assert late == [True, True, True, False, False]
    assert clock.sleeps[-1] == 0.0005  # step 6 waits for its own deadline again: 6 ms
    assert (pacer.paced_steps, pacer.late_steps) == (6, 3)


def test_a_wakeup_runs_its_steps_at_once_ahead_of_their_deadlines_and_none_is_late() -> None:
    clock = FakeClock()
    pacer = Pacer(1 * MS, 1.0, clock.sleep, clock, steps_per_wakeup=4)
    starts = []
    for _ in range(8):
        assert pacer.wait() is False
        starts.append(clock.now)
        clock.now += 100_000  # the step takes 0.1 ms
    # Steps 1-4 start from 1 ms on, 5-8 from 5 ms on: two sleeps for eight steps.
    assert starts == [t * MS // 10 for t in (10, 11, 12, 13, 50, 51, 52, 53)]
    assert len(clock.sleeps) == 2 and (pacer.paced_steps, pacer.late_steps) == (8, 0)


def test_a_stall_inside_a_wakeup_makes_the_steps_that_missed_their_slots_late() -> None:
    clock = FakeClock()
    pacer = Pacer(1 * MS, 1.0, clock.sleep, clock, steps_per_wakeup=4)
    pacer.wait()  # step 1 at 1 ms
    clock.now += 3_500_000  # a stall: now 4.5 ms; steps 2 and 3 (due 2, 3 ms) missed their slots
    late = [pacer.wait() for _ in range(3)]
    assert late == [True, True, False] and pacer.late_steps == 2


def test_the_first_step_of_each_wakeup_is_flagged_paced_unpaced_and_after_a_restart() -> None:
    for factor in (1.0, 0.0):
        clock = FakeClock()
        pacer = Pacer(1 * MS, factor, clock.sleep, clock, steps_per_wakeup=3)
        flags = []
        for k in range(7):
            if k == 5:
                pacer.restart()  # a pause or a lockstep wait starts a new wake-up
            pacer.wait()
            flags.append(pacer.wakeup)
        assert flags == [True, False, False, True, False, True, False], factor


def test_factor_zero_never_sleeps_and_is_never_late() -> None:
    clock = FakeClock()
    pacer = _pacer(0.0, clock)
    assert [pacer.wait() for _ in range(100)] == [False] * 100
    assert clock.sleeps == [] and pacer.late_steps == 0


def test_pacing_resumes_when_the_factor_goes_back_up_while_an_unpaced_step_yields(monkeypatch) -> None:
    # The fuzz test found it: real_time_factor 0 then 1, set by the executor while the physics
    # thread yielded in an unpaced wait, left the pacer never sleeping again (40x real time).
    from omnibase_sim import pacing
    clock = FakeClock()
    pacer = Pacer(1 * MS, 0.0, clock.sleep, clock, steps_per_wakeup=10)
    pacer.wait()  # unpaced, in the middle of a wake-up of 10 steps
    monkeypatch.setattr(pacing.os, 'sched_yield', lambda: setattr(pacer, 'factor', 1.0))
    pacer.wait()
    monkeypatch.undo()
    starts = []
    for _ in range(20):
        assert pacer.wait() is False
        starts.append(clock.now)
    assert starts == [1 * MS] * 10 + [11 * MS] * 10  # one sleep per wake-up of 10 steps, at 1 kHz
    assert pacer.late_steps == 0


def test_unpaced_steps_yield_the_processor_unless_told_not_to(monkeypatch) -> None:
    # Lockstep blocks at every control period anyway; a yield per step there cost the one-process
    # demo about two thirds of its wall time (the executor kept the interpreter each time).
    from omnibase_sim import pacing
    yields = []
    monkeypatch.setattr(pacing.os, 'sched_yield', lambda: yields.append(1))
    clock = FakeClock()
    for yield_unpaced, expected in ((True, 25), (False, 0)):
        yields.clear()
        pacer = Pacer(1 * MS, 0.0, clock.sleep, clock, steps_per_wakeup=10, yield_unpaced=yield_unpaced)
        assert [pacer.wait() for _ in range(25)] == [False] * 25
        assert len(yields) == expected and clock.sleeps == []


def test_restart_puts_the_next_deadline_one_period_after_now() -> None:
    clock = FakeClock()
    pacer = _pacer(1.0, clock)
    pacer.wait()
    clock.now += 50 * MS  # paused for 50 ms
    pacer.restart()
    assert pacer.wait() is False and clock.now == 52 * MS and pacer.late_steps == 0


def test_interrupted_sleep_does_not_count_a_step() -> None:
    clock = FakeClock()
    pacer = Pacer(1 * MS, 1.0, lambda seconds: True, clock)
    assert pacer.wait() is None and pacer.paced_steps == 0


def test_rate_window_reports_the_factor_and_late_steps_since_the_last_report() -> None:
    from omnibase_sim.diagnostics import RateWindow
    clock = FakeClock()
    window = RateWindow(clock)
    clock.now = 2_000 * MS
    first = window.report(sim_ns=4_000 * MS, paced_steps=4000, late_steps=8, target=2.0, paused=False)
    clock.now = 3_000 * MS
    second = window.report(sim_ns=4_500 * MS, paced_steps=4500, late_steps=9, target=2.0, paused=False)
    assert (first.real_time_factor, first.late_steps, first.late_share) == (2.0, 8, 0.002)
    assert (second.real_time_factor, second.late_steps, second.paced_steps) == (0.5, 1, 500)
    assert second.late_steps_total == 9 and '9 late in total' in second.summary()
