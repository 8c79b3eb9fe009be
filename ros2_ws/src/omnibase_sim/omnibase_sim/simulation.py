r"""Fixed-step simulation of one base: the model's midpoint integrator with held inputs (no ROS).

Sim time is integer nanoseconds, ``t = steps * 1e9 // physics_rate``: every step adds dt = 1 /
``physics_rate`` s (to the nanosecond), whatever the wall clock does.  The input
``u = [h_e; tau]`` of (21) is held between steps; new commands and wrenches wait as *pending*
until :meth:`Simulation.latch` applies them at the current step, so that the caller decides at
which step an input takes effect (every step when running free, at control-period boundaries in
lockstep).

The driver's watchdog (``timeout_action``): while no torque command is held (before the first one,
after a reset, and once the held one is older than ``command_timeout``) the wheels get zero torque
(``'coast'``) or are braked (``'brake'``): short-circuit damping, a torque :math:`-c\,\Omega_r` per
wheel with :math:`c` = ``brake_damping``.  It enters the port-Hamiltonian model as dissipation exactly
as the axle friction :math:`b` does, so while braking the step and the readout are those of the
model with friction :math:`b + c` (a second :class:`~omnibase_model.MidpointIntegrator` and
:class:`~omnibase_model.StateReadout`): the brake's power shows in the dissipated energy and the
balance of Sec. III-D still closes to round-off; the published torque (``Snapshot.torque``) stays
the commanded one, zero.  The next command that latches releases the brake.

The inputs are bounded where they arrive (the node's limits), so no step should leave the state
non-finite or huge; should one do so anyway, :meth:`Simulation.step` keeps the state it had,
drops the inputs and raises :class:`~omnibase_model.exceptions.StepRefusedError`: sim time goes
on, and the state can never be poisoned.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

from omnibase_model import BaseParameters, MidpointIntegrator, Observation, StateReadout, validate_state
from omnibase_model.exceptions import StepRefusedError
from omnibase_model.validation import STATE_BOUND, as_vector

from .input_checks import clip_torque

__all__ = ['NS_PER_S', 'TIMEOUT_ACTIONS', 'Simulation', 'Snapshot']

NS_PER_S = 1_000_000_000
_ZERO = (0.0, 0.0, 0.0)
_NEVER = 2**63
_BOUND_SQUARED = STATE_BOUND * STATE_BOUND

TIMEOUT_ACTIONS = ('coast', 'brake')
"""What the wheels get while no torque command is held: zero torque, or the brake's damping."""

_Models = tuple[Callable[[list[float], list[float]], tuple[float, float]], StateReadout]


class Snapshot(NamedTuple):
    """What the simulator publishes about one instant (SI units, REP 103 axes)."""

    time_ns: int
    pose: tuple[float, float, float]
    """x, y (m), yaw (rad) in odom; yaw unwrapped."""
    wheel_angles: list[float]
    """theta_r (rad)."""
    torque: list[float]
    """Wheel torques applied over the last step (N m)."""
    wrench: list[float]
    """External wrench h_e applied over the last step, fixed frame (N, N, N m)."""
    supplied_energy: float
    dissipated_energy: float
    balance_residual: float
    """(H - H_0) - (supplied - dissipated energy) since the start or the last reset (J)."""
    observed: Observation
    """Velocities, H, the port powers and the rolling forces at this state and input."""


class Simulation:
    """One base integrated at ``physics_rate`` with :class:`omnibase_model.MidpointIntegrator`.

    Parameters
    ----------
    params : BaseParameters
    physics_rate : int
        Steps per second of sim time.
    torque_limit : float
        Commands are clipped to +-torque_limit (N m).
    command_timeout : float
        A torque held longer than this (s of sim time) falls back to zero.
    pose, twist : sequence of 3 floats
        Start pose [x, y, yaw] in odom and chassis velocity eta in base_link.
    timeout_action : str
        ``'coast'`` (zero torque) or ``'brake'`` while no command is held (see the module docstring).
    brake_damping : float
        c (N m s/rad, > 0), the damping of each braked wheel.
    """

    def __init__(self, params: BaseParameters, physics_rate: int, *, torque_limit: float = math.inf,
                 command_timeout: float = 0.1, pose: Sequence[float] = _ZERO,
                 twist: Sequence[float] = _ZERO, timeout_action: str = 'coast',
                 brake_damping: float = 0.05) -> None:
        self.params = params
        self.physics_rate = physics_rate
        self._integrator = MidpointIntegrator(params, 1.0 / physics_rate)
        self._step = self._integrator.step
        self._readout = StateReadout(params)
        self._driven: _Models = (self._step, self._readout)
        self._braked: _Models = self._driven
        self._braking = False
        self._timeout_action = 'coast'
        self.brake_damping = brake_damping
        self._torque_limit = torque_limit
        self.steps = 0
        """Physics steps since start; sim time never goes back, not even on reset."""
        self.time_ns = 0
        """Sim time (ns), ``steps * 1e9 // physics_rate``."""
        self._torque_since_ns: int | None = None
        self._wrench_until_ns: int | None = None
        self.command_timeout = command_timeout
        self.reset(pose, twist)
        self.timeout_action = timeout_action

    @property
    def command_timeout(self) -> float:
        """Sim time (s) a torque command is held."""
        return self._timeout_ns / NS_PER_S

    @command_timeout.setter
    def command_timeout(self, seconds: float) -> None:
        self._timeout_ns = round(seconds * NS_PER_S)
        self._schedule()

    @property
    def timeout_action(self) -> str:
        """``'coast'`` or ``'brake'``: what the wheels get while no torque command is held."""
        return self._timeout_action

    @timeout_action.setter
    def timeout_action(self, action: str) -> None:
        if action not in TIMEOUT_ACTIONS:
            raise ValueError(f"timeout_action: {action!r} is not one of {', '.join(TIMEOUT_ACTIONS)}")
        self._timeout_action = action
        self._set_braking(action == 'brake' and self._torque_since_ns is None)

    @property
    def brake_damping(self) -> float:
        """c (N m s/rad): a braked wheel feels -c Omega_r besides the friction -b Omega_r."""
        return self._brake_damping

    @brake_damping.setter
    def brake_damping(self, damping: float) -> None:
        if not (isinstance(damping, (int, float)) and math.isfinite(damping) and damping > 0.0):
            raise ValueError(f'brake_damping: {damping!r} is not a finite number > 0')
        self._brake_damping = float(damping)
        braked = dataclasses.replace(self.params, wheel_friction=self.params.wheel_friction + self._brake_damping)
        self._braked = (MidpointIntegrator(braked, 1.0 / self.physics_rate).step, StateReadout(braked))
        self._set_braking(self._braking)

    @property
    def braking(self) -> bool:
        """Whether the brake acts (``timeout_action`` is ``'brake'`` and no torque command is held)."""
        return self._braking

    def _set_braking(self, braking: bool) -> None:
        """Step and read out the model with friction b + c (braking) or b."""
        self._braking = braking
        self._step, self._readout = self._braked if braking else self._driven

    @property
    def steps_since_reset(self) -> int:
        """Physics steps since the last reset (or the start)."""
        return self.steps - self._reset_step

    def _step_at(self, time_ns: int) -> int:
        """The first step whose time (steps * 1e9 // physics_rate) is at least ``time_ns``."""
        return -(-time_ns * self.physics_rate // NS_PER_S)

    def _schedule(self) -> None:
        """The next step at which the held torque expires or the wrench ends (what step() checks)."""
        due = [self._step_at(self._torque_since_ns + self._timeout_ns + 1)] if self._torque_since_ns is not None else []
        if self._wrench_until_ns is not None:
            due.append(self._step_at(self._wrench_until_ns))
        self._next_event = min(due, default=_NEVER)

    @property
    def torque_limit(self) -> float:
        """Torque limit (N m); a lower limit also clips the held and pending torques."""
        return self._torque_limit

    @torque_limit.setter
    def torque_limit(self, limit: float) -> None:
        self._torque_limit = limit
        self._set_input(self._u[:3], clip_torque(self._u[3:], limit)[0])
        if self._pending_torque is not None:
            self._pending_torque = clip_torque(self._pending_torque, limit)[0]

    def reset(self, pose: Sequence[float], twist: Sequence[float] = _ZERO) -> None:
        """Put the base at ``pose`` moving with ``twist``, wheel angles zero; inputs and energy restart."""
        x, y, yaw = as_vector(pose, 'pose', 3).tolist()
        momentum = self._readout.momentum(yaw, as_vector(twist, 'twist', 3).tolist())  # ptilde = M R^T eta (19), (1)
        self.state = validate_state([x, y, yaw, *momentum, 0.0, 0.0, 0.0])
        self._u = [0.0] * 6
        self._pending_torque: list[float] | None = None
        self._pending_wrench: tuple[list[float], int] | None = None
        self._torque_since_ns = None
        self._wrench_until_ns = None
        self._schedule()
        if self._timeout_action == 'brake':
            self._set_braking(True)
        self.supplied_energy = 0.0
        self.dissipated_energy = 0.0
        self._h0 = self._readout.observe(self.state, self._u).hamiltonian  # (19)
        self._reset_step = self.steps

    def command(self, torque: Sequence[float]) -> bool:
        """Make a validated torque pending, clipped to the limit; return whether it was clipped."""
        self._pending_torque, clipped = clip_torque(torque, self._torque_limit)
        return clipped

    def push(self, wrench: Sequence[float], duration: float) -> None:
        """Make a validated fixed-frame wrench [F_x, F_y, tau_z] pending, to act for ``duration`` s."""
        self._pending_wrench = (list(wrench), round(duration * NS_PER_S))

    def latch(self) -> None:
        """Apply the pending torque and wrench from now on."""
        if self._pending_torque is None and self._pending_wrench is None:
            return
        now = self.time_ns
        if self._pending_torque is not None:
            self._set_input(self._u[:3], self._pending_torque)
            self._torque_since_ns = now
            self._pending_torque = None
            if self._braking:
                self._set_braking(False)
        if self._pending_wrench is not None:
            wrench, duration_ns = self._pending_wrench
            self._set_input(wrench, self._u[3:])
            self._wrench_until_ns = now + duration_ns
            self._pending_wrench = None
        self._schedule()

    def step(self, latch: bool = False) -> bool:
        """Advance one dt (after :meth:`latch` with ``latch``); return True when the held torque expired
        at this step (it is now zero).

        Raises
        ------
        StepRefusedError
            When the step would leave the state non-finite or beyond
            :data:`~omnibase_model.validation.STATE_BOUND`: the time advanced, the state is the one
            before the step, and the held and pending inputs are dropped (zero).
        """
        if latch and (self._pending_torque is not None or self._pending_wrench is not None):
            self.latch()
        expired = False
        if self.steps >= self._next_event:
            expired = self._end_inputs()
        state = self.state
        before = state[:]
        supplied, dissipated = self._step(state, self._u)
        steps = self.steps = self.steps + 1
        self.time_ns = steps * NS_PER_S // self.physics_rate
        x, y, phi, p1, p2, p3, t1, t2, t3 = state  # omnibase_model.validation.within_bound, written out
        if not (x * x + y * y + phi * phi + p1 * p1 + p2 * p2 + p3 * p3 + t1 * t1 + t2 * t2 + t3 * t3
                + supplied * supplied + dissipated * dissipated) < _BOUND_SQUARED:
            self._refuse(before)
        self.supplied_energy += supplied
        self.dissipated_energy += dissipated
        return expired

    def _end_inputs(self) -> bool:
        """At the step of :meth:`_schedule`: zero the torque held too long, end the wrench; whether the torque expired."""
        now = self.time_ns
        expired = self._torque_since_ns is not None and now - self._torque_since_ns > self._timeout_ns
        if expired:
            self._set_input(self._u[:3], _ZERO)
            self._torque_since_ns = None
            if self._timeout_action == 'brake':
                self._set_braking(True)
        if self._wrench_until_ns is not None and now >= self._wrench_until_ns:
            self._set_input(_ZERO, self._u[3:])
            self._wrench_until_ns = None
        self._schedule()
        return expired

    def _refuse(self, before: list[float]) -> None:
        """Put back the state ``before`` the step, drop every input, raise StepRefusedError."""
        u = self._u
        self.state = before
        self._set_input(_ZERO, _ZERO)
        self._pending_torque = self._pending_wrench = None
        self._torque_since_ns = self._wrench_until_ns = None
        self._schedule()
        if self._timeout_action == 'brake':
            self._set_braking(True)
        raise StepRefusedError(self.time_ns, u)

    def snapshot(self) -> Snapshot:
        """The published quantities (scalar fast path of the model's port-Hamiltonian functions)."""
        observed = self._readout.observe(self.state, self._u)
        return Snapshot(
            time_ns=self.time_ns,
            pose=(self.state[0], self.state[1], self.state[2]),
            wheel_angles=self.state[6:],
            torque=self._u[3:],
            wrench=self._u[:3],
            supplied_energy=self.supplied_energy,
            dissipated_energy=self.dissipated_energy,
            balance_residual=((observed.hamiltonian - self._h0)
                              - (self.supplied_energy - self.dissipated_energy)),
            observed=observed,
        )

    def _set_input(self, wrench: Sequence[float], torque: Sequence[float]) -> None:
        self._u = [*wrench, *torque]
