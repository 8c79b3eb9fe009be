r"""Seeded Gaussian deviates from IEEE basic operations only: the same bits on every machine.

``random.Random(seed)`` gives the same uniform deviates everywhere (the Mersenne Twister is integer
arithmetic, and ``random()`` scales 53 of its bits exactly), but ``Random.gauss`` turns them into
normal deviates with the C library's ``log``, ``cos`` and ``sin``, whose last bit depends on the
machine and the library (see ``docs/model.md``, "The same bits on every machine").  Here the
Box-Muller transform takes the sine and cosine from :func:`omnibase_model.trigonometry.sin_cos` and
the logarithm from :func:`log`, a transcription of fdlibm's ``e_log.c`` (Sun Microsystems, 1993;
error below 1 ulp) in Python floats, with the exponent and mantissa split by reinterpreting the
bits (exact):

.. math::
    z_1 + i z_2 = \sqrt{-2 \ln u_1}\, e^{2\pi i u_2}, \qquad u_1 = 1 - U_1 \in (0, 1],\; u_2 = U_2 \in [0, 1)

with :math:`U_1, U_2` two consecutive ``Random.random()`` values; both :math:`z_1` and :math:`z_2`
are used, in that order.  The tails end at :math:`\sqrt{-2 \ln 2^{-53}} \approx 8.6` standard
deviations.
"""
from __future__ import annotations

import math
import random
import struct

from omnibase_model.trigonometry import sin_cos

__all__ = ['GaussianDeviates', 'log']

_DOUBLE = struct.Struct('<d')
_BITS = struct.Struct('<Q')
_TWO_PI = 2.0 * math.pi
_TWO54 = 1.80143985094819840000e+16  # 2^54
_LN2_HI = 6.93147180369123816490e-01  # 3fe62e42 fee00000
_LN2_LO = 1.90821492927058770002e-10  # 3dea39ef 35793c76
_LG1 = 6.666666666666735130e-01  # 3FE55555 55555593
_LG2 = 3.999999999940941908e-01  # 3FD99999 9997FA04
_LG3 = 2.857142874366239149e-01  # 3FD24924 94229359
_LG4 = 2.222219843214978396e-01  # 3FCC71C5 1D8E78AF
_LG5 = 1.818357216161805012e-01  # 3FC74664 96CB03DE
_LG6 = 1.531383769920937332e-01  # 3FC39A09 D078C69F
_LG7 = 1.479819860511658591e-01  # 3FC2F112 DF3E5244


def log(x: float) -> float:
    """The natural logarithm of a positive finite float ``x`` (fdlibm's ``__ieee754_log``), within 1 ulp.

    ValueError for zero, negative, infinite and NaN arguments (the noise never passes them).
    """
    if not (x > 0.0 and x < math.inf):
        raise ValueError(f'log: {x!r} is not a positive finite number')
    bits = _BITS.unpack(_DOUBLE.pack(x))[0]
    hx, lx = bits >> 32, bits & 0xffffffff
    k = 0
    if hx < 0x00100000:  # subnormal: scale into the normal range
        k = -54
        bits = _BITS.unpack(_DOUBLE.pack(x * _TWO54))[0]
        hx, lx = bits >> 32, bits & 0xffffffff
    k += (hx >> 20) - 1023
    hx &= 0x000fffff
    i = (hx + 0x95f64) & 0x100000
    x = _DOUBLE.unpack(_BITS.pack(((hx | (i ^ 0x3ff00000)) << 32) | lx))[0]  # x or x/2 in [sqrt(2)/2, sqrt(2))
    k += i >> 20
    f = x - 1.0
    if (0x000fffff & (2 + hx)) < 3:  # |f| < 2^-20
        if f == 0.0:
            if k == 0:
                return 0.0
            dk = float(k)
            return dk * _LN2_HI + dk * _LN2_LO
        r = f * f * (0.5 - 0.33333333333333333 * f)
        if k == 0:
            return f - r
        dk = float(k)
        return dk * _LN2_HI - ((r - dk * _LN2_LO) - f)
    s = f / (2.0 + f)
    dk = float(k)
    z = s * s
    i = hx - 0x6147a
    w = z * z
    j = 0x6b851 - hx
    t1 = w * (_LG2 + w * (_LG4 + w * _LG6))
    t2 = z * (_LG1 + w * (_LG3 + w * (_LG5 + w * _LG7)))
    i |= j
    r = t2 + t1
    if i > 0:
        hfsq = 0.5 * f * f
        if k == 0:
            return f - (hfsq - s * (hfsq + r))
        return dk * _LN2_HI - ((hfsq - (s * (hfsq + r) + dk * _LN2_LO)) - f)
    if k == 0:
        return f - s * (f - r)
    return dk * _LN2_HI - ((s * (f - r) - dk * _LN2_LO) - f)


class GaussianDeviates:
    """Standard normal deviates drawn from ``rng`` (a ``random.Random``) by the Box-Muller transform above."""

    def __init__(self, rng: random.Random) -> None:
        self._rng = rng
        self._spare: float | None = None

    def next(self) -> float:
        """One standard normal deviate (mean 0, standard deviation 1)."""
        spare = self._spare
        if spare is not None:
            self._spare = None
            return spare
        rng = self._rng
        u1 = 1.0 - rng.random()  # (0, 1]
        u2 = rng.random()
        radius = math.sqrt(-2.0 * log(u1))
        s, c = sin_cos(_TWO_PI * u2)
        self._spare = radius * s
        return radius * c
