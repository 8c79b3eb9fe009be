"""Shared random draws for the model tests (seeded; no numbers copied from the code)."""

from __future__ import annotations

import numpy as np
import pytest

from omnibase_model import BaseParameters


def random_parameters(rng: np.random.Generator, friction: bool) -> BaseParameters:
    """A plausible small-to-large base, drawn log-uniformly."""

    def draw(lo: float, hi: float) -> float:
        return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))

    return BaseParameters(
        wheel_radius=draw(0.02, 0.12),
        base_radius=draw(0.08, 0.5),
        base_mass=draw(1.0, 80.0),
        base_inertia=draw(0.01, 5.0),
        wheel_inertia=draw(1e-5, 1e-2),
        wheel_friction=draw(1e-3, 0.2) if friction else 0.0,
    )


def random_case(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """q, qdot, tau, h_e with angles over several turns and spins of several rad/s."""
    q = np.array([*rng.normal(0.0, 3.0, 2), rng.uniform(-20.0, 20.0)])
    qdot = np.array([*rng.normal(0.0, 1.5, 2), rng.normal(0.0, 4.0)])
    return q, qdot, rng.normal(0.0, 2.0, 3), rng.normal(0.0, 10.0, 3)


@pytest.fixture
def draw_parameters():
    """The function :func:`random_parameters` (test modules are imported by path)."""
    return random_parameters


@pytest.fixture
def draw_case():
    """The function :func:`random_case`."""
    return random_case


def random_cases(seed: int, count: int, friction: bool):
    """``count`` draws of (params, q, qdot, tau, h_e) from a generator seeded with ``seed``."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        params = random_parameters(rng, friction)
        yield (params, *random_case(rng))


@pytest.fixture
def draw_cases():
    """The function :func:`random_cases`."""
    return random_cases
