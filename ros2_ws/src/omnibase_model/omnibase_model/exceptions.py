"""Exceptions raised by :mod:`omnibase_model`.

Every error derives from :class:`OmnibaseError`, itself a :class:`ValueError`, so callers
can catch the whole family with one clause (the pattern of python-control's
``control/exception.py``).
"""

from __future__ import annotations

__all__ = ['InputError', 'OmnibaseError', 'ParameterError', 'StepRefusedError']


class OmnibaseError(ValueError):
    """Base class of every error raised by the omnibase model."""


class ParameterError(OmnibaseError):
    """A physical parameter is invalid; the message names the field."""

    def __init__(self, field: str, value: object, reason: str) -> None:
        self.field = field
        self.value = value
        super().__init__(f'parameter {field!r} = {value!r}: {reason}')


class InputError(OmnibaseError):
    """An array argument has a bad shape or non-finite entries; the message names it."""

    def __init__(self, argument: str, reason: str) -> None:
        self.argument = argument
        super().__init__(f'argument {argument!r}: {reason}')


class StepRefusedError(OmnibaseError):
    """A step would have left the state non-finite or beyond its bound; the state is the one before it."""

    def __init__(self, time_ns: int, u: object) -> None:
        self.time_ns = time_ns
        self.u = u
        super().__init__(f'step to t = {time_ns / 1e9:.6f} s under u = {u!r} refused: the state would be '
                         'non-finite or overflow; the last good state is kept')
