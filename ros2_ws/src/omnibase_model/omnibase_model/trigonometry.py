r"""Sine and cosine from IEEE basic operations only, so that their bits do not depend on the machine.

The C library's ``sin`` and ``cos`` (what ``math.sin`` and ``numpy.sin`` call) are not correctly
rounded, and their last bit depends on the CPU and the library: glibc picks an FMA or a non-FMA
build of each function when the process starts (on x86-64 the two disagree on about 1 call in
3,000), arm64 and musl builds differ again, and numpy's SIMD loops are chosen per CPU. A simulator
that calls them every step records bits that another machine cannot replay. :func:`sin_cos`
computes both with additions, subtractions and multiplications of Python floats in a fixed order
(each one rounded by IEEE 754, the same on every machine), from the kernels of fdlibm
(Sun Microsystems, 1993: ``k_sin.c``, ``k_cos.c``, the constants of ``e_rem_pio2.c``):

.. math::
    k = \mathrm{rint}(2x/\pi), \quad r = (x - k\,p_1) - k\,p_{1t} \in [-\pi/4, \pi/4], \quad z = r^2 \\
    \sin r \approx r + r z (S_1 + z (S_2 + \dots + z S_6)), \qquad
    \cos r \approx 1 - (z/2 - z^2 (C_1 + z (C_2 + \dots + z C_6)))

and the quadrant :math:`k \bmod 4` swaps and negates them. :math:`p_1` holds the first 33 bits of
:math:`\pi/2`, so :math:`k p_1` is exact for :math:`|x| < 2^{19}\pi/2`; a larger angle is first
reduced exactly by ``math.fmod`` (an exact operation, the same in every C library) modulo the
double nearest :math:`2\pi`. Error: within 1.5 ulp of the true value (the tests hold it against
high-precision values; fdlibm's tail of the reduced angle would bring it under 1 ulp for a quarter
more time); the price is about 0.6 us per call instead of 0.1 us for ``math``.

:class:`Heading` carries (cos, sin) of a yaw, as the controller takes it from an odometry quaternion
without an arctangent (:func:`heading_from_quaternion`).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ['SIN_COS_WORK_ROWS', 'Heading', 'heading', 'heading_from_quaternion', 'sin_cos', 'sin_cos_into']

SIN_COS_WORK_ROWS = 5
"""Rows of float scratch :func:`sin_cos_into` takes."""

_ROUND = 6755399441055744.0  # 1.5 * 2^52: (x + _ROUND) - _ROUND rounds x half-to-even, like rint
_TWO_OVER_PI = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00  # first 33 bits of pi/2
_PIO2_1T = 6.07710050650619224932e-11  # pi/2 - _PIO2_1
_EXACT_LIMIT = 8.2354966e5  # < 2^19 pi/2: k * _PIO2_1 is exact below it
_TWO_PI = 2.0 * math.pi
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
_NAN_PAIR = (math.nan, math.nan)


def sin_cos(x: float) -> tuple[float, float]:
    """(sin x, cos x) of an angle ``x`` (rad, a float), the same bits on every machine; NaN for NaN or Inf."""
    if not -_EXACT_LIMIT < x < _EXACT_LIMIT:
        if not math.isfinite(x):
            return _NAN_PAIR
        x = math.fmod(x, _TWO_PI)
    k = (x * 0.6366197723675814 + 6755399441055744.0) - 6755399441055744.0  # rint(2 x / pi)
    r = (x - k * 1.5707963267341256) - k * 6.077100506506192e-11  # x - k (_PIO2_1 + _PIO2_1T)
    z = r * r
    # _S1 .. _S6 and _C1 .. _C6 written out (a constant costs less than a name here; a test holds them equal)
    s = r + r * z * (-0.16666666666666632 + z * (0.00833333333332249 + z * (-0.0001984126982985795 + z * (
        2.7557313707070068e-06 + z * (-2.5050760253406863e-08 + z * 1.58969099521155e-10)))))
    c = 1.0 - (0.5 * z - z * z * (0.0416666666666666 + z * (-0.001388888888887411 + z * (
        2.480158728947673e-05 + z * (-2.7557314351390663e-07 + z * (2.087572321298175e-09
                                                                   + z * -1.1359647557788195e-11))))))
    quadrant = k - 4.0 * ((k * 0.25 + 6755399441055744.0) - 6755399441055744.0)  # k mod 4 in {-2, -1, 0, 1, 2}
    if quadrant == 0.0:
        return s, c
    if quadrant == 1.0:
        return c, -s
    if quadrant == -1.0:
        return -c, s
    return -s, -c


def sin_cos_into(x: NDArray[np.float64], sin: NDArray[np.float64], cos: NDArray[np.float64],
                 work: NDArray[np.float64], mask: NDArray[np.bool_]) -> None:
    """:func:`sin_cos` of each element of ``x`` into ``sin`` and ``cos``, the same bits element by element.

    Element-wise numpy operations only (each one IEEE-rounded, whatever SIMD level numpy picks);
    ``work`` is float scratch of shape (:data:`SIN_COS_WORK_ROWS`, n) and ``mask`` boolean scratch
    of shape (n,). Nothing is allocated unless an angle is beyond the exact reduction (or not finite).
    """
    mul, add, sub, copy, neg, equal = np.multiply, np.add, np.subtract, np.copyto, np.negative, np.equal
    if not np.all(np.abs(x) < _EXACT_LIMIT):  # NaN too
        with np.errstate(invalid='ignore'):
            x = np.where(np.abs(x) < _EXACT_LIMIT, x, np.fmod(x, _TWO_PI))
    k, r, z, p, q = work
    mul(x, _TWO_OVER_PI, out=k); add(k, _ROUND, out=k); sub(k, _ROUND, out=k)
    mul(k, _PIO2_1, out=p); sub(x, p, out=r); mul(k, _PIO2_1T, out=p); sub(r, p, out=r)
    mul(r, r, out=z)
    mul(z, _S6, out=p); add(p, _S5, out=p)  # S1 + z (S2 + ... + z S6)
    for coefficient in (_S4, _S3, _S2, _S1):
        mul(p, z, out=p); add(p, coefficient, out=p)
    mul(r, z, out=q); mul(q, p, out=q); add(r, q, out=r)  # r := sin of the reduced angle
    mul(z, _C6, out=p); add(p, _C5, out=p)  # C1 + z (C2 + ... + z C6)
    for coefficient in (_C4, _C3, _C2, _C1):
        mul(p, z, out=p); add(p, coefficient, out=p)
    mul(z, z, out=q); mul(q, p, out=q); mul(z, 0.5, out=z); sub(z, q, out=z); sub(1.0, z, out=z)  # z := cos
    mul(k, 0.25, out=q); add(q, _ROUND, out=q); sub(q, _ROUND, out=q); mul(q, 4.0, out=q); sub(k, q, out=q)
    neg(r, out=sin); neg(z, out=cos)  # quadrant +-2, then the others where q says
    equal(q, 0.0, out=mask); copy(sin, r, where=mask); copy(cos, z, where=mask)
    equal(q, 1.0, out=mask); copy(sin, z, where=mask); neg(r, out=cos, where=mask)
    equal(q, -1.0, out=mask); neg(z, out=sin, where=mask); copy(cos, r, where=mask)


class Heading(NamedTuple):
    """The direction of a yaw angle, (cos phi, sin phi): what R(q) of (1) needs of the pose."""

    cos: float
    sin: float


def heading(yaw: float) -> Heading:
    """The heading of ``yaw`` (rad), from :func:`sin_cos`."""
    s, c = sin_cos(yaw)
    return Heading(c, s)


def heading_from_quaternion(x: float, y: float, z: float, w: float) -> Heading:
    r"""The heading of the yaw of a rotation quaternion, with basic operations (no arctangent).

    .. math:: (\cos\varphi, \sin\varphi) = (c, s) / \sqrt{c^2 + s^2}, \quad
              c = 1 - 2(y^2 + z^2), \quad s = 2(wz + xy)

    the arguments of the usual :math:`\varphi = \mathrm{atan2}(s, c)`. ValueError when the yaw is not
    defined (the body's x axis vertical) or the values are not finite.
    """
    c = 1.0 - 2.0 * (y * y + z * z)
    s = 2.0 * (w * z + x * y)
    norm = math.sqrt(c * c + s * s)
    if not 1e-9 < norm < math.inf:
        raise ValueError(f'the quaternion ({x!r}, {y!r}, {z!r}, {w!r}) has no defined yaw')
    return Heading(c / norm, s / norm)
