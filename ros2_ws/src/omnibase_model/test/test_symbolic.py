"""M and C derived symbolically (sympy) from the geometry, compared with the numeric model.

The wheel rates come from the geometry, not from E: wheel i sits at alpha_i = -30, 90, 210
degrees and its rim moves along the tangent d_i = (-sin alpha_i, cos alpha_i), so
Omega_i = (d_i . R(phi) [xdot, ydot] + L phidot) / r.

M is the Hessian of the kinetic energy T = 1/2 qdot^T M_b qdot + 1/2 J_r |Omega|^2.
C does not come from plain Euler-Lagrange on T(qdot): the rolling constraint is
nonholonomic, and substituting it into the Lagrangian loses the Coriolis term (T does not
depend on q, so that route gives C = 0). The Lagrange-d'Alembert principle keeps the wheel
angles as coordinates and projects their equations on the admissible motions:
M_b qddot + sum_i (dOmega_i/dqdot)^T J_r dOmega_i/dt = generalized forces, whose velocity
terms are C qdot.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnibase_model import BaseParameters, coriolis_matrix, mass_matrix

sp = pytest.importorskip('sympy')


@pytest.fixture(scope='module')
def symbolic():
    t = sp.symbols('t')
    r, L, m, I, J = sp.symbols('r L m_b I_b J_r', positive=True)
    x, y, phi = (sp.Function(name)(t) for name in ('x', 'y', 'phi'))
    q = sp.Matrix([x, y, phi])
    qd = q.diff(t)
    v_chassis = sp.Matrix([[sp.cos(phi), sp.sin(phi)], [-sp.sin(phi), sp.cos(phi)]]) * qd[:2, 0]
    alphas = [-sp.pi / 6, sp.pi / 2, 7 * sp.pi / 6]
    omega = [(-sp.sin(a) * v_chassis[0] + sp.cos(a) * v_chassis[1] + L * qd[2]) / r for a in alphas]
    T = (m * (qd[0] ** 2 + qd[1] ** 2) + I * qd[2] ** 2 + J * sum(w**2 for w in omega)) / 2
    # symbols standing for the velocities and accelerations
    v = sp.symbols('v0:3')
    a = sp.symbols('a0:3')
    to_symbols = {**{qd[i]: v[i] for i in range(3)}}
    qdd = q.diff(t, 2)
    acc_symbols = {qdd[i]: a[i] for i in range(3)}

    def plain(expr):
        return sp.expand(expr.subs(acc_symbols).subs(to_symbols))

    T_v = plain(T)
    M = sp.simplify(sp.hessian(T_v, v))
    # Lagrange-d'Alembert: wheel momenta J Omega_i differentiated in time, projected by dOmega_i/dqdot
    wheel_terms = sp.zeros(3, 1)
    for w in omega:
        w_v = plain(w)
        wheel_terms += J * sp.Matrix([sp.diff(w_v, v[j]) for j in range(3)]) * plain(w.diff(t))
    chassis = sp.Matrix([m * a[0], m * a[1], I * a[2]])
    lhs = sp.expand(chassis + wheel_terms)
    velocity_terms = sp.simplify(lhs - M * sp.Matrix(a))
    # naive Euler-Lagrange on T(q, qdot) with the constraint substituted
    naive = sp.Matrix([sp.diff(T, qd[i]).diff(t) - sp.diff(T, q[i]) for i in range(3)])
    naive_velocity_terms = sp.simplify(plain(naive) - M * sp.Matrix(a))
    symbols = dict(r=r, L=L, m=m, I=I, J=J, phi=phi, v=v)
    return M, velocity_terms, naive_velocity_terms, symbols


def substitutions(s: dict, p: BaseParameters, phi: float) -> dict:
    """Values for the symbols of the parameters and of the yaw."""
    return {s['r']: p.wheel_radius, s['L']: p.base_radius, s['m']: p.base_mass,
            s['I']: p.base_inertia, s['J']: p.wheel_inertia, s['phi']: phi}


def test_symbolic_mass_matrix(symbolic, draw_parameters) -> None:
    M, _, _, s = symbolic
    rng = np.random.default_rng(30)
    for _ in range(10):
        p = draw_parameters(rng, False)
        phi = rng.uniform(-7, 7)
        values = substitutions(s, p, phi)
        numeric = np.array(M.subs(values).evalf(), dtype=float)
        assert_allclose(numeric, mass_matrix(p, phi), rtol=1e-12, atol=1e-12 * numeric.max())


def test_symbolic_coriolis(symbolic, draw_parameters) -> None:
    _, velocity_terms, _, s = symbolic
    rng = np.random.default_rng(31)
    for _ in range(10):
        p = draw_parameters(rng, False)
        phi, qdot = rng.uniform(-7, 7), rng.normal(size=3) * [1, 1, 4]
        values = {**substitutions(s, p, phi), **dict(zip(s['v'], qdot))}
        numeric = np.array(velocity_terms.subs(values).evalf(), dtype=float).ravel()
        expected = coriolis_matrix(p, qdot[2], phi) @ qdot
        assert np.abs(expected).max() > 0
        assert_allclose(numeric, expected, rtol=1e-10, atol=1e-12 * np.abs(expected).max())


def test_substituting_the_constraint_loses_coriolis(symbolic) -> None:
    """Plain Euler-Lagrange on T(qdot) has no velocity terms: the wrong route for C."""
    _, velocity_terms, naive_velocity_terms, _ = symbolic
    assert naive_velocity_terms == sp.zeros(3, 1)
    assert velocity_terms != sp.zeros(3, 1)
