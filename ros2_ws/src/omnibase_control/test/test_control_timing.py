"""ControlTiming on a fake clock: dt from the stamps whatever the arrival, gaps, the watchdog, lockstep.

The last test closes the loop through the model's integrator with states delivered late, jittered,
dropped and bunched, and sets it against the same loop with every state on time.
"""
from __future__ import annotations

import math
import random

import numpy as np
import pytest

from omnibase_control.velocity_commands import VelocityCommand
from omnibase_control.control_timing import ControlTiming
from omnibase_control.wheel_controller import WheelController
from omnibase_model import MidpointIntegrator, heading

MS = 1_000_000
PERIOD = 0.005
TIMEOUT = 0.25


class Harness:
    """A ControlTiming whose callbacks record what it does, on a fake monotonic clock."""

    def __init__(self, lockstep: bool = False, lockstep_timeout: float = 2.0) -> None:
        self.wall = 100.0
        self.steps: list[tuple[int, float]] = []  # (stamp, dt)
        self.redos: list[int] = []  # stamps of the steps redone
        self.events: list[str] = []
        self.missing: list[str] = []
        self.timing = ControlTiming(
            lockstep=lockstep, period=PERIOD, state_timeout=TIMEOUT, backlog=3, lockstep_timeout=lockstep_timeout,
            monotonic=lambda: self.wall, control=lambda rates, stamp, dt: self.steps.append((stamp, dt)),
            redo=lambda rates, stamp: self.redos.append(stamp),
            stop=lambda: self.events.append('stop'), reset=lambda: self.events.append('reset'),
            repeat=lambda: self.events.append('repeat'), missing=lambda stamp: list(self.missing),
            warn=lambda key, text: self.events.append(f'warn {text}'), info=lambda text: self.events.append(f'info {text}'))

    def state(self, stamp_ms: float, now_ms: float | None = None) -> None:
        now = stamp_ms if now_ms is None else now_ms
        self.timing.on_state(round(stamp_ms * MS), (0.0, 0.0, 0.0), round(now * MS))

    def dts(self) -> list[float]:
        return [dt for _, dt in self.steps]


def test_dt_comes_from_the_stamps_not_from_the_arrival() -> None:
    h = Harness()
    rng = random.Random(1)
    for k in range(1, 51):
        h.state(5.0 * k, 5.0 * k + rng.uniform(0.0, 30.0))  # jittered arrival
    assert h.dts() == [PERIOD] + [pytest.approx(PERIOD, abs=1e-15)] * 49
    assert [stamp for stamp, _ in h.steps] == [5 * k * MS for k in range(1, 51)]  # at the stamps, not the arrival


def test_dropped_and_bunched_states_give_the_elapsed_stamp_time() -> None:
    h = Harness()
    for stamp in (5, 10, 25, 30, 50):  # 15, 20 dropped; 35..45 bunched, only 50 delivered
        h.state(stamp, 60)
    assert h.dts() == pytest.approx([PERIOD, 0.005, 0.015, 0.005, 0.020], abs=1e-15)


def test_duplicates_are_ignored_and_time_going_back_resets() -> None:
    h = Harness()
    h.state(100)
    h.state(105)
    h.state(105)
    assert len(h.steps) == 2
    h.state(3)
    assert 'reset' in h.events and h.dts()[-1] == PERIOD and len(h.steps) == 3


def test_a_command_between_states_redoes_the_latest_step_once() -> None:
    h = Harness()
    h.timing.on_command()  # no state yet: nothing to redo
    h.state(5)
    h.timing.on_command()
    h.timing.on_command()  # a second command before the next state waits for it
    assert h.redos == [5 * MS]
    h.state(10)
    h.timing.on_command()
    assert h.redos == [5 * MS, 10 * MS] and len(h.steps) == 2
    h.wall += 1.0
    h.timing.poll(round(1010 * MS))  # no state for 1 s: the output stops
    assert h.events.count('stop') == 1 and not h.timing.output_on
    h.timing.on_command()
    assert len(h.redos) == 2


def test_lockstep_never_redoes_a_step() -> None:
    h = Harness(lockstep=True)
    h.state(5)
    h.timing.on_command()
    assert h.redos == [] and len(h.steps) == 1


def test_a_gap_is_not_integrated_over() -> None:
    h = Harness()
    h.state(5)
    h.state(10)
    h.state(10 + 1500)  # this node or the simulator was stopped 1.5 s
    h.state(10 + 1505)
    assert h.dts() == pytest.approx([PERIOD, 0.005, PERIOD, 0.005], abs=1e-15)
    assert any('resumed after 1.500 s' in e for e in h.events)
    assert 'reset' not in h.events  # the PID and the limited command carry on


def test_the_stale_backlog_after_a_stall_is_skipped() -> None:
    h = Harness()
    h.state(5)
    h.state(10)
    for stamp in (15, 20):  # the backlog, read 1.5 s late
        h.state(stamp, 1515)
    h.state(1515, 1516)
    assert [s for s, _ in h.steps] == [5 * MS, 10 * MS, 1515 * MS]
    assert h.dts()[-1] == PERIOD  # the gap is not integrated over
    assert sum('stale, skipped' in e for e in h.events) == 2


def test_stamps_on_another_clock_are_taken_after_the_backlog() -> None:
    h = Harness()
    for k in range(1, 4):
        h.state(5 * k, 1_000_000 + 5 * k)  # a driver's clock far behind ours: never fresh, never skipped
    assert len(h.steps) == 3
    h = Harness()
    h.state(5)
    for k in range(2, 8):
        h.state(5 * k, 60_000 + 5 * k)  # our clock jumped a minute: backlog = 3 skipped, then followed
    assert [s for s, _ in h.steps] == [5 * MS, 25 * MS, 30 * MS, 35 * MS]


def test_zero_stamps_of_a_driver_that_does_not_stamp_are_taken_as_the_arrival() -> None:
    h = Harness()
    h.state(0, 1000)  # the first: the start of a simulator's time, or a driver that does not stamp
    h.state(0, 1005)
    h.state(0, 1010)
    assert [stamp for stamp, _ in h.steps] == [0, 1005 * MS, 1010 * MS]
    assert h.dts() == pytest.approx([PERIOD, PERIOD, 0.005], abs=1e-15)  # the jump from 0 is a gap
    assert sum('stamped zero again' in e for e in h.events) == 2  # throttled per key by the node
    assert 'reset' not in h.events


def test_a_simulator_starting_at_zero_is_followed_without_a_reset() -> None:
    h = Harness()
    for k in range(4):  # sim time from t = 0, a node clock on sim time as well
        h.state(5 * k, 5 * k)
    assert [stamp for stamp, _ in h.steps] == [0, 5 * MS, 10 * MS, 15 * MS]
    assert not any('zero' in e or 'reset' in e for e in h.events)


def test_watchdog_stops_the_output_once_and_not_after_its_own_stall() -> None:
    h = Harness()
    h.timing.poll(0)
    assert h.events == ['warn no joint_states: no torque output']
    h.state(1000)
    for k in range(1, 5):  # states stop; polls go on
        h.wall += 0.05
        h.timing.poll((1000 + 50 * k) * MS)
    assert 'stop' not in h.events
    h.wall += 0.1
    h.timing.poll(1300 * MS)
    h.wall += 0.05
    h.timing.poll(1350 * MS)
    assert h.events.count('stop') == 1 and not h.timing.output_on
    h.state(1400)  # back: output on again
    assert h.timing.output_on and len(h.steps) == 2
    h.events.clear()
    h.wall += 1.5  # this process was stopped: the first poll after it must not stop the output
    h.timing.poll(2900 * MS)
    assert 'stop' not in h.events
    h.state(2900)  # the newest state, read after the poll
    h.wall += 0.05
    h.timing.poll(2950 * MS)
    assert 'stop' not in h.events and h.dts()[-1] == PERIOD


def test_watchdog_stops_after_the_grace_when_no_state_comes() -> None:
    h = Harness()
    h.state(5)
    h.wall += 1.5
    h.timing.poll(1500 * MS)
    h.wall += TIMEOUT + 0.01
    h.timing.poll(1760 * MS)
    assert h.events.count('stop') == 1


def test_lockstep_start_up_race_waits_for_the_command_then_answers() -> None:
    h = Harness(lockstep=True)
    h.missing = ['a cmd_vel stamped at or after it']
    h.state(0)
    h.timing.poll(0)
    assert h.steps == []
    h.missing = []
    h.timing.try_answer()  # the command arrived
    assert h.steps == [(0, PERIOD)]
    h.state(0)  # the same state again: the same answer
    assert h.events == ['repeat']
    h.state(5)
    assert h.steps[-1] == (5 * MS, pytest.approx(0.005))


def test_lockstep_missed_answer_times_out_and_a_newer_state_overtakes() -> None:
    h = Harness(lockstep=True, lockstep_timeout=0.5)
    h.missing = ['its odom']
    h.state(0)
    h.wall += 0.4
    h.timing.poll(0)
    assert h.steps == []
    h.wall += 0.2
    h.timing.poll(0)
    assert h.steps == [(0, PERIOD)] and 'lockstep: answering the joint state of 0.000 s without its odom' in h.events[-1]
    h.state(5)
    h.state(10)  # overtakes the state of 5 ms: that one is answered first
    assert [s for s, _ in h.steps] == [0, 5 * MS] and 'newer joint state' in h.events[-1]
    h.state(3)  # time went back
    assert 'reset' in h.events


# ------------------------------------------------------------------ the closed loop on irregular delivery

def _closed_loop(params, settings, delivery_delay) -> np.ndarray:
    """Chassis twist error (vx, wz) over 2 s; states every 5 ms, delivered ``delivery_delay(k)`` ms late.

    Physics at 1 kHz with the torque held; the states due at a tick are delivered together, in
    order (bunched), and the answer to the last applies from that tick on; a delay of None drops it.
    """
    controller = WheelController(params, **settings)
    timing = ControlTiming(lockstep=False, period=PERIOD, state_timeout=TIMEOUT, backlog=10, lockstep_timeout=2.0,
                           monotonic=lambda: 0.0, control=lambda rates, stamp, dt: answers.append(
                               controller.step(rates, stamp, heading(state[2]), dt).pid.torque),
                           redo=lambda rates, stamp: None, stop=lambda: None, reset=controller.reset, repeat=lambda: None,
                           missing=lambda stamp: [], warn=lambda key, text: None, info=lambda text: None)
    integrator = MidpointIntegrator(params, 0.001)
    state = [0.0] * 9
    answers: list = []
    torque = (0.0, 0.0, 0.0)
    queue: list[tuple[int, int, tuple]] = []  # (delivery tick, stamp tick, rates)
    last_delivery = 0
    errors = []
    for tick in range(2000):
        target = (0.3, 0.0, 1.0) if tick < 1000 else (0.0, 0.0, 0.0)
        if tick % 5 == 0:
            controller.submit(VelocityCommand(tick * MS, 'base_link', target), tick * MS)
            eta = np.linalg.solve(np.diag(params.mass_matrix_diagonal), state[3:6])
            c, s = math.cos(state[2]), math.sin(state[2])
            chassis = (c * eta[0] + s * eta[1], -s * eta[0] + c * eta[1], eta[2])
            rates = tuple(float(v) for v in params_wheel_rates(params, chassis))
            delay = delivery_delay(tick // 5)
            if delay is not None:
                last_delivery = max(last_delivery, tick + delay)
                queue.append((last_delivery, tick, rates))
            errors.append((chassis[0] - target[0], chassis[2] - target[2]))
        due = [item for item in queue if item[0] <= tick]
        if due:
            queue = [item for item in queue if item[0] > tick]
            for _, stamp_tick, rates in due:
                timing.on_state(stamp_tick * MS, rates, tick * MS)
            torque = tuple(answers[-1])
        integrator.step(state, [0.0, 0.0, 0.0, *torque])
    return np.array(errors)


def params_wheel_rates(params, chassis):
    from omnibase_model import chassis_to_wheel_rates
    return chassis_to_wheel_rates(params, np.array(chassis))


def test_irregular_delivery_tracks_as_the_regular_loop(params, default_settings) -> None:
    """Jitter of up to 1.5 periods, 20 % of the states dropped and the rest bunched: tracking as on time."""
    rng = random.Random(7)
    delays = [0 if rng.random() < 0.5 else rng.randint(1, 7) for _ in range(400)]
    drops = {k for k in range(400) if rng.random() < 0.2}
    regular = _closed_loop(params, default_settings, lambda k: 1)
    irregular = _closed_loop(params, default_settings, lambda k: None if k in drops else delays[k])
    rms_regular = np.sqrt(np.mean(regular**2, axis=0))
    rms_irregular = np.sqrt(np.mean(irregular**2, axis=0))
    assert np.all(rms_irregular <= np.maximum(1.1 * rms_regular, rms_regular + 0.01)), (rms_regular, rms_irregular)
    assert np.max(np.abs(irregular[-100:, 1])) < 0.05  # no yaw burst once the command is zero
