"""sin_cos and the headings: against high-precision values (mpmath), the array form against the scalar one."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_model.trigonometry import (SIN_COS_WORK_ROWS, heading, heading_from_quaternion, sin_cos,
                                         sin_cos_into)

mpmath.mp.prec = 160


def _ulps(value: float, exact: mpmath.mpf) -> float:
    """|value - exact| in units of the last place of the double nearest ``exact``."""
    nearest = float(exact)
    return float(abs(mpmath.mpf(value) - exact)) / math.ulp(nearest) if nearest else abs(value)


@pytest.mark.parametrize('scale', [1e-8, 0.5, math.pi, 30.0, 1e4], ids=['tiny', 'half', 'pi', 'turns', 'many-turns'])
def test_within_one_and_a_half_ulp_of_the_true_values(scale: float) -> None:
    rng = np.random.default_rng(int(scale * 1000) % 2**32)
    worst = 0.0
    for x in rng.uniform(-scale, scale, 3000).tolist():
        s, c = sin_cos(x)
        exact = mpmath.mpf(x)
        worst = max(worst, _ulps(s, mpmath.sin(exact)), _ulps(c, mpmath.cos(exact)))
    assert worst <= 1.5


def test_large_angles_are_reduced_exactly_then_rounded() -> None:
    """Up to 2^19 pi/2 the reduction is exact to 1e-16; beyond it the angle is taken modulo the
    double nearest 2 pi (math.fmod, exact), which is all a double of that size says about it."""
    rng = np.random.default_rng(7)
    for x in rng.uniform(-8.2e5, 8.2e5, 2000).tolist():
        s, c = sin_cos(x)
        exact = mpmath.mpf(x)
        assert abs(s - float(mpmath.sin(exact))) <= 2.3e-16 and abs(c - float(mpmath.cos(exact))) <= 2.3e-16
    for x in (8.3e5, -1e7, 3.3e12, 1e300, -1.7e308):
        reduced = mpmath.fmod(mpmath.mpf(x), mpmath.mpf(2.0 * math.pi))
        s, c = sin_cos(x)
        assert abs(s - float(mpmath.sin(reduced))) <= 2.3e-16 and abs(c - float(mpmath.cos(reduced))) <= 2.3e-16


def test_special_values() -> None:
    assert sin_cos(0.0) == (0.0, 1.0)
    for bad in (math.nan, math.inf, -math.inf):
        assert all(math.isnan(v) for v in sin_cos(bad))
    for k in range(-8, 9):  # multiples of pi/2 within an ulp of the exact values
        s, c = sin_cos(k * math.pi / 2)
        assert_allclose((s, c), (math.sin(k * math.pi / 2), math.cos(k * math.pi / 2)), atol=4e-16)


def test_array_form_gives_the_same_bits() -> None:
    rng = np.random.default_rng(8)
    x = np.concatenate([rng.uniform(-40.0, 40.0, 500), rng.uniform(-1e6, 1e6, 50), [0.0, -0.0, 1e300, math.nan,
                                                                                       math.inf, -math.inf]])
    sin, cos = np.empty_like(x), np.empty_like(x)
    sin_cos_into(x, sin, cos, np.empty((SIN_COS_WORK_ROWS, x.size)), np.empty(x.size, dtype=bool))
    expected = np.array([sin_cos(value) for value in x.tolist()])
    assert np.array_equal(sin, expected[:, 0], equal_nan=True) and np.array_equal(cos, expected[:, 1], equal_nan=True)


def test_heading_of_a_quaternion_is_that_of_its_yaw() -> None:
    """(cos, sin) of atan2(2 (wz + xy), 1 - 2 (y^2 + z^2)), for yaw-only and for tilted rotations."""
    rng = np.random.default_rng(9)
    for _ in range(500):
        q = rng.normal(size=4)
        if rng.random() < 0.5:
            q[:2] = 0.0  # a planar base: rotation about z only
        x, y, z, w = (q / np.linalg.norm(q)).tolist()
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        assert_allclose(heading_from_quaternion(x, y, z, w), (math.cos(yaw), math.sin(yaw)), atol=2e-15)
        assert_allclose(heading(yaw), (math.cos(yaw), math.sin(yaw)), atol=4e-16)


@pytest.mark.parametrize('quaternion', [(0.0, 0.5**0.5, 0.0, 0.5**0.5), (0.5**0.5, 0.0, 0.5**0.5, 0.0),
                                        (math.nan, 0.0, 0.0, 1.0), (0.0, 0.0, math.inf, 1.0)],
                         ids=['pitch-90', 'x-axis-vertical', 'nan', 'inf'])
def test_a_quaternion_without_a_yaw_is_refused(quaternion: tuple[float, float, float, float]) -> None:
    x, y, z, w = quaternion
    if math.isfinite(x + y + z + w) and abs(1.0 - 2.0 * (y * y + z * z)) + abs(2.0 * (w * z + x * y)) > 1e-6:
        pytest.fail('the case has a yaw: the test is wrong')
    with pytest.raises(ValueError, match='no defined yaw'):
        heading_from_quaternion(x, y, z, w)


def test_the_scalar_form_writes_out_the_named_coefficients() -> None:
    """sin_cos spells its constants as literals (faster than names); they are the ones sin_cos_into names
    (their signs: the array form gives the same bits, above)."""
    import ast
    import inspect
    from omnibase_model import trigonometry as t
    literals = [node.value for node in ast.walk(ast.parse(inspect.getsource(t.sin_cos)))
                if isinstance(node, ast.Constant) and isinstance(node.value, float)]
    named = [t._TWO_OVER_PI, t._PIO2_1, t._PIO2_1T, t._S1, t._S2, t._S3, t._S4, t._S5, t._S6,
             t._C1, t._C2, t._C3, t._C4, t._C5, t._C6]
    positive = [abs(value) for value in named]
    assert sorted(set(abs(v) for v in literals) - {0.0, 0.25, 0.5, 1.0, 4.0, 6755399441055744.0}) == sorted(positive)
