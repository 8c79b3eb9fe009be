"""The noise's normal deviates come from IEEE basic operations: a logarithm within 1 ulp, no C-library function.

The logarithm is held against 160-bit values (mpmath), the deviates against the normal distribution
(Kolmogorov-Smirnov), and a draw must call neither ``math.log`` nor ``math.sin``, ``math.cos`` or
``math.exp``, whose last bit depends on the machine.
"""
from __future__ import annotations

import math
import random

import pytest

from omnibase_sim.gaussian_noise import GaussianDeviates, log

mpmath = pytest.importorskip('mpmath')
mpmath.mp.prec = 160


def _arguments() -> list[float]:
    rng = random.Random(21)
    return ([rng.random() for _ in range(5000)] + [1.0 - rng.random() for _ in range(2000)]
            + [math.ldexp(1.0 + rng.random(), rng.randint(-1074, 1023)) for _ in range(3000)]
            + [1.0 + rng.uniform(-1e-6, 1e-6) for _ in range(1000)]  # |f| < 2^-20
            + [rng.uniform(0.70, 0.72) for _ in range(1000)] + [rng.uniform(1.38, 1.43) for _ in range(1000)]
            + [5e-324, 2.2250738585072014e-308, 2.225073858507201e-308, 1e-310, 0.5, 2.0, 1.0 - 2**-53,
               1.0 + 2**-52, 1.7976931348623157e308])


def test_log_is_within_one_ulp_of_the_true_value() -> None:
    worst = 0.0
    for x in _arguments():
        exact = mpmath.log(mpmath.mpf(x))
        worst = max(worst, float(abs(mpmath.mpf(log(x)) - exact)) / math.ulp(float(exact)))
    assert worst < 1.0
    assert log(1.0) == 0.0


@pytest.mark.parametrize('x', [0.0, -1.0, math.inf, math.nan, -0.0])
def test_log_refuses_what_has_no_finite_logarithm(x) -> None:
    with pytest.raises(ValueError, match='log'):
        log(x)


def test_deviates_are_standard_normal() -> None:
    normal = GaussianDeviates(random.Random(2024))
    sample = sorted(normal.next() for _ in range(20_000))
    n = len(sample)
    d = max(max(abs((i + 1) / n - cdf), abs(i / n - cdf))
            for i, cdf in enumerate(0.5 * (1.0 + math.erf(x / math.sqrt(2.0))) for x in sample))
    assert d < 1.63 / math.sqrt(n)  # Kolmogorov-Smirnov at the 1 % level
    assert abs(math.fsum(sample) / n) < 5 / math.sqrt(n)


def test_a_draw_calls_no_c_library_function_but_sqrt(monkeypatch) -> None:
    expected = [GaussianDeviates(random.Random(9)).next() for _ in range(1)]
    normal = GaussianDeviates(random.Random(9))

    def forbidden(*args: object) -> float:
        raise AssertionError('a C-library transcendental function was called')

    for name in ('log', 'log1p', 'exp', 'sin', 'cos', 'atan2', 'pow'):
        monkeypatch.setattr(math, name, forbidden)
    draws = [normal.next() for _ in range(2000)]
    assert draws[0] == expected[0] and all(math.isfinite(v) for v in draws)
