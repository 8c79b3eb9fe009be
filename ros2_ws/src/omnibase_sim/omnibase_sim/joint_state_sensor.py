r"""What a motor driver would report as joint states: encoder counts, noise, latency, lost messages (no ROS).

The simulator measures the wheels at each state instant t (every ``physics_rate / publish_rate``
steps) and, by default, publishes the exact angles theta_r and rates Omega_r in joint_states at t.
:class:`JointStateSensor` makes them look like a real base's, each effect off by default:

- encoder (``encoder_resolution`` N counts per revolution): the position is the encoder count times
  its step, :math:`\lfloor \theta / s \rfloor s` with :math:`s = 2\pi / N` (an incremental encoder
  counts the whole steps passed; floor, not round, so that a count changes when a step edge is
  crossed, in either direction), and the velocity is what a driver computes from the counts: the
  difference of two consecutive measured positions over the interval of their stamps,
  :math:`(p_k - p_{k-1}) / (t_k - t_{k-1})` (one publish period).  The first state, and the first
  after a reset (:meth:`JointStateSensor.restart`: the encoders are zeroed with the wheel angles),
  has no previous count: velocity 0.
- noise (``noise`` sigma, rad/s): independent Gaussian noise of standard deviation sigma added to
  each velocity (after the encoder's difference); positions stay noise-free (counts are exact).
- delay (``delay`` s of sim time): a state measured at t keeps the stamp t and is published at the
  first state instant at or after t + delay, so the delay is rounded up to whole publish periods
  (exactly delay when it is a multiple of the period).
- drop (``drop`` fraction in [0, 1)): each measured state is lost (never published) with that
  probability; the encoder's difference still spans the lost state (the driver measured it).

The random draws come from one ``random.Random(seed)`` in a fixed order, per measured state: one
uniform for the drop (when ``drop`` > 0), then, for a state kept, one normal deviate per wheel, wheel
1 first (when ``noise`` > 0; :class:`~omnibase_sim.gaussian_noise.GaussianDeviates`).  Every value
comes from IEEE basic operations, ``math.floor`` and ``math.sqrt``: the same bits on every machine.
"""
from __future__ import annotations

import math
import random
from collections import deque
from collections.abc import Sequence
from typing import NamedTuple

from .gaussian_noise import GaussianDeviates

__all__ = ['JointReading', 'JointStateSensor']

_NS_PER_S = 1_000_000_000
_TWO_PI = 2.0 * math.pi


class JointReading(NamedTuple):
    """One joint state as published: the stamp and the three wheels' values."""

    time_ns: int
    """Stamp: the sim time of the measurement (ns)."""
    position: tuple[float, float, float]
    """Wheel angles (rad), quantised with an encoder."""
    velocity: tuple[float, float, float]
    """Wheel rates (rad/s), the encoder's differences with one, plus the noise."""
    effort: tuple[float, float, float]
    """The torques applied over the last step (N m), as measured."""


class JointStateSensor:
    """The joint states of the wheels as a driver reports them (see the module docstring).

    Parameters
    ----------
    encoder_resolution : int
        Counts per wheel revolution, >= 0; 0: exact positions and rates.
    noise : float
        Standard deviation (rad/s, >= 0) of the noise added to each velocity.
    delay_ns : int
        Sim time (ns, >= 0) from a measurement to its publication.
    drop : float
        Fraction in [0, 1) of the measured states that is never published.
    seed : int
        Seed of the ``random.Random`` of the drops and the noise.
    """

    def __init__(self, encoder_resolution: int = 0, noise: float = 0.0, delay_ns: int = 0, drop: float = 0.0,
                 seed: int = 0) -> None:
        if encoder_resolution < 0 or not noise >= 0.0 or delay_ns < 0 or not 0.0 <= drop < 1.0:
            raise ValueError(f'JointStateSensor: encoder_resolution {encoder_resolution} (>= 0), noise {noise} '
                             f'(>= 0), delay_ns {delay_ns} (>= 0), drop {drop} (in [0, 1))')
        self.encoder_resolution = encoder_resolution
        self.step = _TWO_PI / encoder_resolution if encoder_resolution else 0.0
        """The encoder's angle step 2 pi / N (rad); 0 without an encoder."""
        self.noise = float(noise)
        self.delay_ns = delay_ns
        self.drop = float(drop)
        self._rng = random.Random(seed)
        self._normal = GaussianDeviates(self._rng)
        self._queue: deque[JointReading] = deque()
        self._previous: tuple[int, tuple[float, float, float]] | None = None

    @property
    def exact(self) -> bool:
        """Whether the readings are the exact measurements, published at once (every effect off)."""
        return not (self.encoder_resolution or self.noise or self.delay_ns or self.drop)

    def restart(self) -> None:
        """After a reset: the encoders restart from the reset angles; the next velocity is 0."""
        self._previous = None

    def measure(self, time_ns: int, angles: Sequence[float], rates: Sequence[float],
                effort: Sequence[float]) -> list[JointReading]:
        """Measure the wheels at sim time ``time_ns`` (a state instant); the readings due now, oldest first.

        ``angles`` and ``rates`` are the exact theta_r and Omega_r, ``effort`` the applied torques.
        """
        a1, a2, a3 = angles
        step = self.step
        if step:
            position = (math.floor(a1 / step) * step, math.floor(a2 / step) * step,
                        math.floor(a3 / step) * step)
            previous = self._previous
            if previous is None or previous[0] >= time_ns:
                velocity = (0.0, 0.0, 0.0)
            else:
                then_ns, (q1, q2, q3) = previous
                period = (time_ns - then_ns) / _NS_PER_S
                velocity = ((position[0] - q1) / period, (position[1] - q2) / period, (position[2] - q3) / period)
            self._previous = (time_ns, position)
        else:
            position, velocity = (a1, a2, a3), tuple(rates)
        queue = self._queue
        if not (self.drop and self._rng.random() < self.drop):
            if self.noise:
                sigma, normal = self.noise, self._normal.next
                w1, w2, w3 = velocity
                velocity = (w1 + sigma * normal(), w2 + sigma * normal(), w3 + sigma * normal())
            queue.append(JointReading(time_ns, position, velocity, tuple(effort)))
        due = []
        while queue and queue[0].time_ns + self.delay_ns <= time_ns:
            due.append(queue.popleft())
        return due
