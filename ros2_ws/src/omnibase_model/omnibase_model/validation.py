"""Boundary checks for array arguments.

The model functions call :func:`as_vector` once on entry. The fast integrator steps do
not validate (see :mod:`omnibase_model.integrators`); callers such as the simulator node
validate a state or an input once, when it arrives, with :func:`validate_state` and
:func:`validate_input`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import InputError

__all__ = ['STATE_BOUND', 'as_array', 'as_vector', 'validate_input', 'validate_state', 'within_bound']

STATE_SIZE = 9
"""Integrator state: x, y, phi, p1, p2, p3, theta1, theta2, theta3."""

INPUT_SIZE = 6
"""Input u = [F_ex, F_ey, tau_e, tau1, tau2, tau3]."""

STATE_BOUND = 1e50
"""Largest Euclidean norm a kept state (with its step's energy) may have: far beyond anything physical,
and far enough below the float range that nothing computed from such a state (squares of rates, H)
overflows."""
_BOUND_SQUARED = STATE_BOUND * STATE_BOUND


def as_array(value: ArrayLike, name: str, shape: tuple[int | None, ...]) -> NDArray[np.float64]:
    """Return ``value`` as a finite float array of ``shape`` (``None`` matches any length).

    Raises
    ------
    InputError
        If the value is not numeric, has another shape, or holds NaN or Inf.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(name, f'not a numeric array ({exc})') from None
    if array.ndim != len(shape) or any(
        want is not None and have != want for have, want in zip(array.shape, shape)
    ):
        expected = tuple('N' if want is None else want for want in shape)
        raise InputError(name, f'shape {array.shape}, expected {expected}')
    if not np.all(np.isfinite(array)):
        raise InputError(name, 'contains NaN or Inf')
    return array


def as_vector(value: ArrayLike, name: str, size: int) -> NDArray[np.float64]:
    """Return ``value`` as a finite float vector of length ``size``."""
    return as_array(value, name, (size,))


def validate_state(state: ArrayLike, name: str = 'state') -> list[float]:
    """Check an integrator state (9 finite floats) and return it as a list of floats."""
    return as_vector(state, name, STATE_SIZE).tolist()


def validate_input(u: ArrayLike, name: str = 'u') -> list[float]:
    """Check an input ``u = [F_ex, F_ey, tau_e, tau1, tau2, tau3]`` and return it as a list."""
    return as_vector(u, name, INPUT_SIZE).tolist()


def within_bound(state: Sequence[float], supplied: float = 0.0, dissipated: float = 0.0) -> bool:
    """Whether the 9 values of an integrator ``state`` and the step's ``supplied`` and ``dissipated``
    energies (J) have a Euclidean norm below :data:`STATE_BOUND`.

    False for any NaN or Inf (every comparison with NaN is false; an Inf square is Inf).  Plain
    floats, no numpy: a simulator calls it on each state its integrator produced.
    """
    x, y, phi, p1, p2, p3, t1, t2, t3 = state
    return (x * x + y * y + phi * phi + p1 * p1 + p2 * p2 + p3 * p3 + t1 * t1 + t2 * t2 + t3 * t3
            + supplied * supplied + dissipated * dissipated) < _BOUND_SQUARED
