r"""Fixed-step integrators of the port-Hamiltonian model (21).

:class:`MidpointIntegrator` applies the implicit midpoint rule

.. math:: x_{k+1} = x_k + \Delta t\, f\big(\tfrac12(x_k + x_{k+1}), u_k\big)

to :math:`x = [q; \tilde p]` and to the wheel angles (:math:`\dot\theta_r = G^T \dot q`),
and solves it without iteration. The yaw momentum decouples because the third row of G is the
third column of E, :math:`s_i L/r`, whatever the yaw, and :math:`b G G^T = \mathrm{diag}(c_{xy},
c_{xy}, c_\varphi)` is constant, with :math:`c_{xy} = 3b/(2r^2)`, :math:`c_\varphi = 3bL^2/r^2`:

.. math::
    p_{3,k+1} = p_{3,k} + \Delta t\,(f_3 - c_\varphi \omega_m), \quad
    \omega_m = \frac{p_{3,k} + p_{3,k+1}}{2 M_{33}}, \quad
    f_3 = \tau_e + (E^T \tau)_3

is linear in :math:`p_{3,k+1}`; then :math:`\varphi_m = \varphi_k + \tfrac{\Delta t}2 \omega_m`
fixes :math:`G(\varphi_m)` and :math:`C(\omega_m)`, and the planar midpoint momentum
:math:`p_m` solves the 2x2 system

.. math::
    \Big(1 + \frac{\Delta t\, c_{xy}}{2 M_{11}}\Big) p_m
    + \frac{\Delta t\, k\, \omega_m}{2 M_{11}} \begin{bmatrix} p_{m,2} \\ -p_{m,1}\end{bmatrix}
    = p_k + \frac{\Delta t}{2}\big(h_{e,xy} + G_{xy}(\varphi_m)\tau\big),
    \qquad k = \frac{3 J_r}{2 r^2}

with :math:`p_{k+1} = 2 p_m - p_k`. Since H (19) is quadratic and C skew, each step satisfies
exactly (to round-off) the discrete passivity balance of Sec. III-D

.. math:: H_{k+1} - H_k = \Delta t\,\big(u_k^T y_m - b\,|\Omega_{r,m}|^2\big)

with :math:`y_m = [\dot q_m; \Omega_{r,m}]` at the midpoint. The method is of order 2.

The rotation G(phi_m) takes its sine and cosine from :func:`omnibase_model.trigonometry.sin_cos`
(IEEE basic operations only), so that a step gives the same bits on every machine: every other
operation of the step is a +, -, * or / of floats in the order written. phi itself is not wrapped.

The fast calls (:meth:`MidpointIntegrator.step`, :meth:`BatchMidpointIntegrator.step`) do
not validate: callers (the simulator node) validate a state or an input once, when it
arrives, with :func:`omnibase_model.validation.validate_state` and
:func:`omnibase_model.validation.validate_input`. :meth:`MidpointIntegrator.step_array`
validates and is the convenient call.

The state of one base is 9 floats ``[x, y, phi, p1, p2, p3, theta1, theta2, theta3]``
(m, m, rad, kg m/s, kg m/s, kg m^2/s, rad, rad, rad), momentum in the fixed frame; the
input is ``u = [F_ex, F_ey, tau_e, tau1, tau2, tau3]`` (N, N, N m, N m, N m, N m), held
over the step. Torques are applied as given (no saturation).
"""

from __future__ import annotations

import math
from collections.abc import MutableSequence, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import InputError, ParameterError
from .base_parameters import BaseParameters
from .derived_constants import DerivedConstants
from .port_hamiltonian import state_derivative
from .trigonometry import SIN_COS_WORK_ROWS, sin_cos, sin_cos_into
from .validation import INPUT_SIZE, STATE_SIZE, as_array, as_vector

__all__ = ['BatchMidpointIntegrator', 'MidpointIntegrator', 'StepResult', 'rk4_step']

Array = NDArray[np.float64]


class StepResult(NamedTuple):
    """Result of :meth:`MidpointIntegrator.step_array`."""

    x: Array
    """PH state [x, y, phi, p1, p2, p3] after the step, shape (6,)."""
    theta: Array
    """Wheel angles after the step (rad), shape (3,)."""
    supplied_energy: float
    r"""Energy supplied through the ports over the step, :math:`\Delta t\, u^T y_m` (J)."""
    dissipated_energy: float
    r"""Energy lost in wheel friction over the step, :math:`\Delta t\, b |\Omega_{r,m}|^2` (J)."""


class _Constants(NamedTuple):
    """Step constants from the parameters and dt (names as in the module docstring): scalars, then the
    entries of E row by row (e_ij), then those of dt E (g_ij)."""

    dt: float
    half_dt: float
    a3: float  # p3_{k+1} = a3 p3_k + b3 f3
    b3: float
    half_inv_m33: float  # 1 / (2 M33)
    one_plus_a: float  # 1 + dt c_xy / (2 M11)
    one_plus_a_sq: float
    beta: float  # dt k / (2 M11)
    inv_m11: float
    two_m11: float
    b_over_dt: float
    e11: float
    e12: float
    e13: float
    e21: float
    e22: float
    e23: float
    e31: float
    e32: float
    e33: float
    g11: float
    g12: float
    g13: float
    g21: float
    g22: float
    g23: float
    g31: float
    g32: float
    g33: float

    @classmethod
    def build(cls, d: DerivedConstants, dt: float) -> _Constants:
        """Check ``dt`` (ParameterError naming it) and add the dt-dependent constants to ``d``."""
        if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (math.isfinite(dt) and dt > 0):
            raise ParameterError('dt', dt, 'must be a finite number > 0')
        dt = float(dt)
        alpha3 = dt * d.damping_phi / (2.0 * d.m33)
        one_plus_a = 1.0 + dt * d.damping_xy / (2.0 * d.m11)
        wheel = [entry for row in d.wheel_rows for entry in row]  # E (1)
        return cls(
            dt,
            0.5 * dt,
            (1.0 - alpha3) / (1.0 + alpha3),
            dt / (1.0 + alpha3),
            d.half_inv_m33,
            one_plus_a,
            one_plus_a * one_plus_a,
            dt * d.coriolis / (2.0 * d.m11),
            d.inv_m11,
            d.two_m11,
            d.wheel_friction / dt,
            *wheel,
            *(dt * entry for entry in wheel),
        )


class MidpointIntegrator:
    """Implicit midpoint rule for one base, solved in closed form (see the module docstring).

    Parameters
    ----------
    params : BaseParameters
    dt : float
        Step (s), > 0.
    """

    def __init__(self, params: BaseParameters, dt: float) -> None:
        self.params = params
        self.constants = DerivedConstants.of(params)
        """The parameter-only constants the step reads."""
        self._c = _Constants.build(self.constants, dt)

    @property
    def dt(self) -> float:
        """Step (s)."""
        return self._c.dt

    def step(self, state: MutableSequence[float], u: Sequence[float]) -> tuple[float, float]:
        r"""Advance ``state`` (9 floats, updated in place) by one step under the input ``u``.

        Not validated (hot path); about 2-3 microseconds in CPython 3.11.

        Returns
        -------
        supplied_energy, dissipated_energy : float
            :math:`\Delta t\, u^T y_m` and :math:`\Delta t\, b |\Omega_{r,m}|^2` (J), Sec. III-D.
        """
        (dt, hdt, a3, b3, hm33, opa, opa2, beta, im11, two_m11, bdt,
         e11, e12, e13, e21, e22, e23, e31, e32, e33, g11, g12, g13, g21, g22, g23, g31, g32, g33) = self._c
        x, y, phi, p1, p2, p3, th1, th2, th3 = state
        fex, fey, te, t1, t2, t3 = u
        # yaw row of (21): linear in p3_{k+1}
        f3 = ((t1 * e13 + t2 * e23) + t3 * e33) + te
        p3n = p3 * a3 + f3 * b3
        w = (p3 + p3n) * hm33  # midpoint yaw rate
        h = w * hdt
        phim = phi + h
        s, c = sin_cos(phim)
        # E^T tau in the chassis frame, rotated to the fixed frame: G(phi_m) tau of g(x) u (21)
        ex = (t1 * e11 + t2 * e21) + t3 * e31
        ey = (t1 * e12 + t2 * e22) + t3 * e32
        fx = c * ex - s * ey + fex
        fy = s * ex + c * ey + fey
        z1 = fx * hdt + p1
        z2 = fy * hdt + p2
        # planar rows of (21) at the midpoint, a 2x2 solve; v = p_m / M11 (20)
        bb = w * beta
        inv = im11 / (bb * bb + opa2)
        vx = (z1 * opa - bb * z2) * inv
        vy = (z1 * bb + z2 * opa) * inv
        # chassis-frame midpoint twist eta = R qdot, wheel angle steps dt Omega = dt E eta (1), (2)
        ehx = c * vx + s * vy
        ehy = c * vy - s * vx
        d1 = (ehx * g11 + ehy * g12) + w * g13
        d2 = (ehx * g21 + ehy * g22) + w * g23
        d3 = (ehx * g31 + ehy * g32) + w * g33
        state[:] = (
            x + vx * dt, y + vy * dt, phim + h,
            vx * two_m11 - p1, vy * two_m11 - p2, p3n,
            th1 + d1, th2 + d2, th3 + d3,
        )
        supplied = (fx * vx + fy * vy + f3 * w) * dt  # dt u^T y_m, Sec. III-D
        return supplied, (d1 * d1 + d2 * d2 + d3 * d3) * bdt  # dt b |Omega_m|^2

    def step_array(self, x: ArrayLike, theta: ArrayLike, u: ArrayLike) -> StepResult:
        """Validated step from arrays: ``x`` (6,) PH state, ``theta`` (3,) wheel angles, ``u`` (6,)."""
        state = as_vector(x, 'x', 6).tolist() + as_vector(theta, 'theta', 3).tolist()
        supplied, dissipated = self.step(state, as_vector(u, 'u', INPUT_SIZE).tolist())
        return StepResult(np.array(state[:6]), np.array(state[6:]), supplied, dissipated)


def rk4_step(params: BaseParameters, x: ArrayLike, u: ArrayLike, dt: float) -> Array:
    r"""One classical Runge-Kutta step of (21), :func:`~omnibase_model.port_hamiltonian.state_derivative`.

    A slow, explicit reference (order 4, not passive), shape (6,).
    """
    x = as_vector(x, 'x', 6)
    k1 = state_derivative(params, x, u)
    k2 = state_derivative(params, x + 0.5 * dt * k1, u)
    k3 = state_derivative(params, x + 0.5 * dt * k2, u)
    k4 = state_derivative(params, x + dt * k3, u)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


class BatchMidpointIntegrator:
    """The midpoint step of :class:`MidpointIntegrator` for N bases at once, with numpy.

    All bases share ``params`` and ``dt``. The state lives in :attr:`state`, a
    component-major (9, N) array ``[x, y, phi, p1, p2, p3, theta1, theta2, theta3]``
    (contiguous rows, so every operation streams); :meth:`states` and :meth:`set_states`
    convert to and from the (N, 9) layout of the single-base state. Work buffers are
    preallocated; :meth:`step` allocates nothing and updates :attr:`state` in place, with
    the same floating-point operations, in the same order, as :meth:`MidpointIntegrator.step`.

    Parameters
    ----------
    params : BaseParameters
    dt : float
        Step (s), > 0.
    states : array_like, shape (N, 9)
        Initial states (validated).
    threads : int
        Threads that share the columns (numpy releases the GIL inside each operation).
        Default 1: on a 2-core machine that also runs other work, two threads measured
        slower; try 2 on an idle multi-core machine with large N. Call :meth:`close`
        when done with a multi-thread integrator.
    """

    _WORK_ROWS = 16 + SIN_COS_WORK_ROWS
    _SCALAR_MAX = 8

    def __init__(self, params: BaseParameters, dt: float, states: ArrayLike, threads: int = 1) -> None:
        self.params = params
        self.constants = DerivedConstants.of(params)
        """The parameter-only constants the step reads."""
        self._c = _Constants.build(self.constants, dt)
        initial = as_array(states, 'states', (None, STATE_SIZE))
        n = initial.shape[0]
        self.state: Array = np.array(initial.T, order='C')
        """Component-major state, shape (9, N), updated in place by :meth:`step`."""
        self.supplied_energy: Array = np.zeros(n)
        """Per-base supplied energy of the last step run with ``energies=True`` (J)."""
        self.dissipated_energy: Array = np.zeros(n)
        """Per-base dissipated energy of the last step run with ``energies=True`` (J)."""
        self._work = np.zeros((self._WORK_ROWS, n))
        self._mask = np.zeros(n, dtype=bool)
        if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
            raise ParameterError('threads', threads, 'must be an integer >= 1')
        bounds = np.linspace(0, n, threads + 1).astype(int)
        self._chunks = [
            ((lo, hi), self.state[:, lo:hi], (self._work[:, lo:hi], self._mask[lo:hi]), self.supplied_energy[lo:hi],
             self.dissipated_energy[lo:hi])
            for lo, hi in zip(bounds[:-1], bounds[1:])
        ]
        self._pool = ThreadPoolExecutor(threads - 1) if threads > 1 else None
        # few bases: the scalar step per base beats numpy's per-call overhead
        self._scalar = MidpointIntegrator(params, dt) if n <= self._SCALAR_MAX else None

    def close(self) -> None:
        """Stop the worker threads (if any); the integrator then runs on one thread."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    @property
    def n(self) -> int:
        """Number of bases."""
        return self.state.shape[1]

    @property
    def dt(self) -> float:
        """Step (s)."""
        return self._c.dt

    def states(self) -> Array:
        """Copy of the states in the single-base layout, shape (N, 9)."""
        return self.state.T.copy()

    def set_states(self, states: ArrayLike) -> None:
        """Replace the states (validated), shape (N, 9)."""
        self.state[...] = as_array(states, 'states', (self.n, STATE_SIZE)).T

    def step(self, u: Array, energies: bool = False) -> None:
        """Advance every base by one step under its input row ``u[i]``, shape (N, 6).

        ``u`` must be a float64 array of finite values (not checked beyond its shape). With
        ``energies=True`` the per-base supplied and dissipated energies of the step are
        written to :attr:`supplied_energy` and :attr:`dissipated_energy`.
        """
        if u.shape != (self.n, INPUT_SIZE):
            raise InputError('u', f'shape {u.shape}, expected ({self.n}, {INPUT_SIZE})')
        if self._scalar is not None:
            self._step_scalar(u, energies)
            return
        u_t = u.T
        if self._pool is None:
            _midpoint_kernel(self._c, self.state, (self._work, self._mask), u_t, energies, self.supplied_energy,
                             self.dissipated_energy)
            return
        jobs = [
            self._pool.submit(_midpoint_kernel, self._c, st, wk, u_t[:, lo:hi], energies, sup, dis)
            for (lo, hi), st, wk, sup, dis in self._chunks[1:]
        ]
        (lo, hi), st, wk, sup, dis = self._chunks[0]
        _midpoint_kernel(self._c, st, wk, u_t[:, lo:hi], energies, sup, dis)
        for job in jobs:
            job.result()

    def _step_scalar(self, u: Array, energies: bool) -> None:
        st, step = self.state, self._scalar.step  # type: ignore[union-attr]
        for i, u_i in enumerate(u.tolist()):
            row = st[:, i].tolist()
            supplied, dissipated = step(row, u_i)
            st[:, i] = row
            if energies:
                self.supplied_energy[i], self.dissipated_energy[i] = supplied, dissipated


def _midpoint_kernel(
    k: _Constants, st: Array, scratch: tuple[Array, NDArray[np.bool_]], u_t: Array, energies: bool, sup: Array,
    dis: Array
) -> None:
    """The step of :meth:`MidpointIntegrator.step` as in-place array operations on (., n) views."""
    (dt, hdt, a3, b3, hm33, opa, opa2, beta, im11, two_m11, bdt,
     e11, e12, e13, e21, e22, e23, e31, e32, e33, g11, g12, g13, g21, g22, g23, g31, g32, g33) = k
    wk, mask = scratch
    mul, add, sub = np.multiply, np.add, np.subtract
    fex, fey, te, t1, t2, t3 = u_t
    p3, phi = st[5], st[2]
    f3, p3n, w, h, phim, c, s, t0, bb, inv = wk[:10]
    fxy, ex, ey, z = wk[10:12], wk[10], wk[11], wk[12:14]
    v, vx, vy, eh = wk[14:16], wk[14], wk[15], wk[10:12]
    d, d1, d2, d3 = wk[12:15], wk[12], wk[13], wk[14]

    def combine(out: Array, a: float, x: Array, b: float, y: Array, g: float, q: Array) -> None:
        """out = (x a + y b) + q g, in the order of the scalar step."""
        mul(x, a, out=out); mul(y, b, out=t0); add(out, t0, out=out); mul(q, g, out=t0); add(out, t0, out=out)

    # yaw row of (21)
    combine(f3, e13, t1, e23, t2, e33, t3); add(f3, te, out=f3)
    mul(p3, a3, out=p3n); mul(f3, b3, out=t0); add(p3n, t0, out=p3n)
    add(p3, p3n, out=w); mul(w, hm33, out=w)
    mul(w, hdt, out=h); add(phi, h, out=phim)
    sin_cos_into(phim, s, c, wk[16:], mask)
    # G(phi_m) tau + h_e, planar (21)
    combine(ex, e11, t1, e21, t2, e31, t3)
    combine(ey, e12, t1, e22, t2, e32, t3)
    mul(c, ex, out=z[0]); mul(s, ey, out=t0); sub(z[0], t0, out=z[0]); add(z[0], fex, out=z[0])
    mul(s, ex, out=z[1]); mul(c, ey, out=t0); add(z[1], t0, out=z[1]); add(z[1], fey, out=z[1])
    if energies:
        fxy[...] = z  # keep the force for the energies
    mul(z, hdt, out=z); add(z, st[3:5], out=z)
    # planar 2x2 solve, v = p_m / M11 (20)
    mul(w, beta, out=bb); mul(bb, bb, out=inv); add(inv, opa2, out=inv); np.divide(im11, inv, out=inv)
    mul(z[0], opa, out=vx); mul(bb, z[1], out=t0); sub(vx, t0, out=vx); mul(vx, inv, out=vx)
    mul(z[0], bb, out=vy); mul(z[1], opa, out=t0); add(vy, t0, out=vy); mul(vy, inv, out=vy)
    if energies:  # dt u^T y_m, Sec. III-D
        mul(fxy[0], vx, out=sup); mul(fxy[1], vy, out=t0); add(sup, t0, out=sup)
        mul(f3, w, out=t0); add(sup, t0, out=sup); mul(sup, dt, out=sup)
    # posture and momentum updates
    mul(v, dt, out=z); add(st[0:2], z, out=st[0:2]); add(phim, h, out=phi)
    mul(v, two_m11, out=z); sub(z, st[3:5], out=st[3:5]); p3[...] = p3n
    # chassis twist and wheel angle increments d = dt E eta_m (1), (2)
    mul(c, vx, out=eh[0]); mul(s, vy, out=t0); add(eh[0], t0, out=eh[0])
    mul(c, vy, out=eh[1]); mul(s, vx, out=t0); sub(eh[1], t0, out=eh[1])
    combine(d1, g11, eh[0], g12, eh[1], g13, w)
    combine(d2, g21, eh[0], g22, eh[1], g23, w)
    combine(d3, g31, eh[0], g32, eh[1], g33, w)
    add(st[6:9], d, out=st[6:9])
    if energies:  # dt b |Omega_m|^2
        mul(d1, d1, out=dis); mul(d2, d2, out=t0); add(dis, t0, out=dis)
        mul(d3, d3, out=t0); add(dis, t0, out=dis); mul(dis, bdt, out=dis)
