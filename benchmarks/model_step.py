"""Speed of the passive midpoint step of omnibase_model, against a naive numpy version.

Prints microseconds per step for one base (pure-Python :class:`MidpointIntegrator`) and
robot-steps per second for :class:`BatchMidpointIntegrator` at N = 1, 100, 10,000, each
beside a naive numpy implementation of the same step (matrices built and solved with
``np.linalg.solve`` every step) run in the same process, with the ratios. The naive and
fast results are compared first, so the figures are for the same computation.

Run: ``python3 benchmarks/model_step.py`` (imports the package from the source tree if it
is not installed).
"""

from __future__ import annotations

import sys
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np

try:
    import omnibase_model
except ImportError:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'ros2_ws' / 'src' / 'omnibase_model'))
    import omnibase_model

from omnibase_model import BaseParameters, BatchMidpointIntegrator, MidpointIntegrator

DT = 1e-3


class NaiveMidpoint:
    """The same midpoint step, written with the textbook matrices for N bases (N may be 1).

    Yaw momentum first (scalar), then G(phi_m), C(omega_m) and b G G^T as (N, 3, 3) arrays
    and ``np.linalg.solve`` of (I + dt/2 (C + D) M^-1) p_m = p + dt/2 (h_e + G tau).
    """

    def __init__(self, params: BaseParameters, dt: float) -> None:
        self.p, self.dt = params, dt
        self.M = omnibase_model.mass_matrix(params)
        self.M_inv = np.linalg.inv(self.M)
        self.D = omnibase_model.friction_matrix(params)
        self.E = omnibase_model.wheel_matrix(params)

    def step(self, s: np.ndarray, u: np.ndarray) -> None:
        """Midpoint step of (21): s (N, 9) updated in place; u (N, 6)."""
        dt, M33 = self.dt, self.M[2, 2]
        c3 = self.D[2, 2]
        f3 = u[:, 2] + self.E[:, 2] @ u[:, 3:].T
        p3n = np.linalg.solve(np.full((1, 1), 1 + dt * c3 / (2 * M33)), ((1 - dt * c3 / (2 * M33)) * s[:, 5] + dt * f3)[None, :])[0]
        w = (s[:, 5] + p3n) / (2 * M33)
        phim = s[:, 2] + 0.5 * dt * w
        G = omnibase_model.input_matrix(self.p, phim)  # (N, 3, 3)
        C = np.einsum('n,ij->nij', w, self.p.coriolis_coefficient * np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 0.0]]))
        A = np.eye(3) + 0.5 * dt * (C + self.D) @ self.M_inv
        rhs = s[:, 3:6] + 0.5 * dt * (u[:, :3] + np.einsum('nij,nj->ni', G, u[:, 3:]))
        pm = np.linalg.solve(A, rhs[..., None])[..., 0]
        pm[:, 2] = 0.5 * (s[:, 5] + p3n)
        qdot = pm @ self.M_inv
        omega = np.einsum('nji,nj->ni', G, qdot)
        s[:, 0:3] += dt * qdot
        s[:, 3:6] = 2 * pm - s[:, 3:6]
        s[:, 6:9] += dt * omega


def seconds_per_call(function: Callable[[], object], budget: float = 0.4) -> float:
    """Best of 5 timings of ``function`` (s per call), each run long enough to take ~budget/5 s."""
    number = 1
    while True:
        elapsed = timeit.timeit(function, number=number)
        if elapsed > budget / 5:
            break
        number *= 4
    return min(timeit.repeat(function, number=number, repeat=5)) / number


def main() -> None:
    params = BaseParameters(wheel_friction=0.01)
    rng = np.random.default_rng(0)
    # agreement first
    states = rng.normal(size=(100, 9))
    states[:, 2] *= 10
    inputs = rng.normal(size=(100, 6))
    naive_states = states.copy()
    NaiveMidpoint(params, DT).step(naive_states, inputs)
    batch = BatchMidpointIntegrator(params, DT, states)
    batch.step(inputs)
    rows = states.tolist()
    single = MidpointIntegrator(params, DT)
    for row, u in zip(rows, inputs.tolist()):
        single.step(row, u)
    print(f'max |fast - naive| after one step: batch {np.abs(batch.states() - naive_states).max():.1e}, '
          f'single {np.abs(np.array(rows) - naive_states).max():.1e}')

    state, u = rows[0], inputs[0].tolist()
    fast = seconds_per_call(lambda: single.step(state, u))
    naive = NaiveMidpoint(params, DT)
    s1, u1 = states[:1].copy(), inputs[:1].copy()
    slow = seconds_per_call(lambda: naive.step(s1, u1))
    print(f'\none base, MidpointIntegrator.step: {fast * 1e6:.2f} us/step; naive numpy {slow * 1e6:.1f} us/step; '
          f'ratio {slow / fast:.0f}x')

    print(f'\n{"N":>6} {"batched (robot-steps/s)":>24} {"naive numpy":>14} {"ratio":>7} {"us/step":>9}')
    for n in (1, 100, 10_000):
        s = rng.normal(size=(n, 9))
        s[:, 2] *= 10
        un = rng.normal(size=(n, 6))
        batch = BatchMidpointIntegrator(params, DT, s)
        t_fast = seconds_per_call(lambda: batch.step(un))
        sn = s.copy()
        t_slow = seconds_per_call(lambda: naive.step(sn, un))
        print(f'{n:>6} {n / t_fast:>24,.0f} {n / t_slow:>14,.0f} {t_slow / t_fast:>6.1f}x {t_fast * 1e6:>9.1f}')
    print(f'\n(also: single-base pure Python = {1 / fast:,.0f} robot-steps/s; machine load '
          f'{Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").exists() else "?"})')


if __name__ == '__main__':
    main()
