"""Parameters declared once from a table, as ros2_controllers' parameter YAML does.

Each :class:`ParameterSpec` carries type, default, description, range and whether it may change
at run time.  :func:`declare_parameters` declares them all with descriptors, refuses invalid start
values with a message naming the parameter, and installs a set-parameters callback that refuses
invalid run-time changes with a reason (the node keeps its old value); an optional whole-change
check sees every value after a change before it is accepted.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

Validator = Callable[[Any], 'str | None']
WholeCheck = Callable[[Mapping[str, Any]], 'str | None']

_TYPES = {
    float: ParameterType.PARAMETER_DOUBLE,
    int: ParameterType.PARAMETER_INTEGER,
    bool: ParameterType.PARAMETER_BOOL,
    str: ParameterType.PARAMETER_STRING,
    list: ParameterType.PARAMETER_DOUBLE_ARRAY,
    tuple: ParameterType.PARAMETER_STRING_ARRAY,
}


class ParameterValueError(ValueError):
    """A parameter value a node refuses; the message names the parameter and the reason."""


@dataclass(frozen=True)
class ParameterSpec:
    """One declared parameter.

    ``kind`` is ``float``, ``int``, ``bool``, ``str``, ``list`` (a list of floats; a scalar is
    accepted and broadcast by the node) or ``tuple`` (strings; the default a non-empty list).
    Numbers must lie in [``minimum``, ``maximum``]
    (``exclusive_minimum`` makes the lower bound strict).  ``choices`` restricts strings.
    ``read_only`` parameters are fixed after start.  ``check`` adds a node-specific rule returning
    a reason string for a bad value, or None.
    """

    name: str
    kind: type
    default: Any
    description: str
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    choices: tuple[str, ...] = ()
    read_only: bool = False
    check: Validator | None = None

    def descriptor(self) -> ParameterDescriptor:
        """The descriptor ``ros2 param describe`` shows."""
        desc = ParameterDescriptor(name=self.name, type=_TYPES[self.kind], description=self.description,
                                   read_only=self.read_only)
        constraints = []
        if self.choices:
            constraints.append('one of: ' + ', '.join(self.choices))
        if self.exclusive_minimum and self.minimum is not None:
            constraints.append(f'> {self.minimum}')
        desc.additional_constraints = '; '.join(constraints)
        if self.kind in (float, list):
            # Integers are accepted for doubles ('-p rate:=1000'), so typing is checked here.
            desc.dynamic_typing = True
            if self.kind is float and (self.minimum is not None or self.maximum is not None):
                desc.floating_point_range = [FloatingPointRange(
                    from_value=float(self.minimum if self.minimum is not None else -math.inf),
                    to_value=float(self.maximum if self.maximum is not None else math.inf))]
        elif self.kind is int and (self.minimum is not None or self.maximum is not None):
            desc.integer_range = [IntegerRange(
                from_value=int(self.minimum if self.minimum is not None else -2**63),
                to_value=int(self.maximum if self.maximum is not None else 2**63 - 1))]
        return desc

    def coerce(self, value: Any) -> Any:
        """The value in the spec's Python type, or ParameterValueError with the reason."""
        value = self._typed(value)
        numbers = value if self.kind is list else [value] if self.kind in (float, int) else []
        for number in numbers:
            self._check_range(number)
        if self.choices and value not in self.choices:
            raise ParameterValueError(f"{self.name}: '{value}' is not one of {', '.join(self.choices)}")
        reason = self.check(value) if self.check else None
        if reason:
            raise ParameterValueError(f'{self.name}: {reason}')
        return value

    def _typed(self, value: Any) -> Any:
        if self.kind is float and _is_number(value):
            return float(value)
        if self.kind is list:
            items = list(value) if isinstance(value, (list, tuple)) or hasattr(value, 'tolist') else [value]
            if items and all(_is_number(v) for v in items):
                return [float(v) for v in items]
        if self.kind is tuple and isinstance(value, (list, tuple)) and all(type(v) is str for v in value):
            return tuple(value)
        if self.kind in (int, bool, str) and type(value) is self.kind:
            return value
        raise ParameterValueError(f'{self.name}: expected {self.kind.__name__}, got {value!r}')

    def _check_range(self, number: float) -> None:
        if not math.isfinite(number) and not (self.maximum == math.inf and number == math.inf):
            raise ParameterValueError(f'{self.name}: {number} is not a finite number')
        low, high = self.minimum, self.maximum
        if low is not None and (number < low or (self.exclusive_minimum and number == low)):
            sign = '>' if self.exclusive_minimum else '>='
            raise ParameterValueError(f'{self.name}: {number} is out of range (must be {sign} {low})')
        if high is not None and number > high:
            raise ParameterValueError(f'{self.name}: {number} is out of range (must be <= {high})')


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def declare_parameters(node: Node, specs: Sequence[ParameterSpec],
                       on_change: Callable[[Mapping[str, Any]], None] | None = None,
                       check_change: WholeCheck | None = None) -> dict[str, Any]:
    """Declare ``specs`` on ``node``; return their validated start values by name.

    Raises ParameterValueError naming the first invalid start value.  At run time, a change that
    fails validation is refused with the reason: each value against its spec, then, when
    ``check_change`` is given, the values after the whole change (``check_change(values)``
    returns a reason string to refuse it, or None).  Accepted changes update the returned dict
    and are passed to ``on_change`` as ``{name: coerced value}`` after they are set.  Neither
    callback raises out to rclpy: an exception refuses the change (``check_change``) or is
    logged as an error (``on_change``).
    """
    by_name = {spec.name: spec for spec in specs}
    values = {}
    for spec in specs:
        try:
            declared = node.declare_parameter(spec.name, spec.default, spec.descriptor())
        except (InvalidParameterValueException, InvalidParameterTypeException) as error:
            raise ParameterValueError(f'{spec.name}: {error}') from None  # rclpy's own range/type check
        values[spec.name] = spec.coerce(declared.value)
    node.add_on_set_parameters_callback(lambda params: _validate(by_name, values, params, check_change))

    def applied(params: Iterable[Parameter]) -> None:
        changes = {p.name: by_name[p.name].coerce(p.value) for p in params if p.name in by_name}
        values.update(changes)
        if on_change is None:
            return
        try:
            on_change(changes)
        except Exception as error:  # noqa: BLE001 - a parameter callback must not take the node down
            node.get_logger().error(f'applying {", ".join(changes)} failed: {type(error).__name__}: {error}')

    node.add_post_set_parameters_callback(applied)
    return values


def _validate(specs: Mapping[str, ParameterSpec], values: Mapping[str, Any], params: Iterable[Parameter],
              check_change: WholeCheck | None) -> SetParametersResult:
    changes = {}
    for param in params:
        spec = specs.get(param.name)
        if spec is None:
            continue
        try:
            changes[param.name] = spec.coerce(param.value)
        except ParameterValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
    if check_change is not None and changes:
        try:
            reason = check_change({**values, **changes})
        except Exception as error:  # noqa: BLE001 - refuse what cannot be checked, never raise
            reason = f'{", ".join(changes)}: the check failed ({type(error).__name__}: {error})'
        if reason:
            return SetParametersResult(successful=False, reason=reason)
    return SetParametersResult(successful=True)
