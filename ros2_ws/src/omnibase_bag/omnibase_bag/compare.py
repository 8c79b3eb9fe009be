"""Recorded messages against replayed ones, field by field: every float's bits, or within a tolerance.

Messages are matched by topic and header stamp; the n-th message of a stamp on a topic goes with
the n-th replayed one of that stamp (a controller repeats a stamp when it redoes a step).  Every
field is compared, nested messages and arrays included: floats by their bits (NaN with the same
bits is equal) or, where a topic has a tolerance, by absolute difference; every other field by
value.  :func:`compare_messages` returns the counts, the first difference in stamp order (topic,
stamp, field, both values) and the last stamp up to which every compared message was equal.
"""
from __future__ import annotations

import math
import struct
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import Any, NamedTuple

__all__ = ['Comparison', 'Difference', 'compare_messages', 'message_fields']

Stamped = tuple[int, Any]
"""(header stamp in ns, decoded message)."""


class Difference(NamedTuple):
    """The first field that differs."""

    topic: str
    stamp_ns: int
    field: str
    recorded: object
    replayed: object

    def describe(self) -> str:
        """One line: topic, stamp, field and both values (floats with their bits)."""
        return (f'{self.topic} stamped {self.stamp_ns * 1e-9:.3f} s, field {self.field}: recorded '
                f'{_shown(self.recorded)}, replayed {_shown(self.replayed)}')


class Comparison(NamedTuple):
    """What :func:`compare_messages` found."""

    compared: dict[str, int]
    """Messages compared, by topic."""
    first_difference: Difference | None
    last_equal_ns: int | None
    """The greatest compared stamp before the first difference (every stamp when there is none)."""

    @property
    def equal(self) -> bool:
        """Whether every compared message was equal (or within its topic's tolerance)."""
        return self.first_difference is None


def _shown(value: object) -> str:
    if isinstance(value, float):
        return f'{value!r} (0x{struct.pack(">d", value).hex()})'
    return repr(value)


def message_fields(message: Any, prefix: str = '') -> Iterator[tuple[str, Any]]:
    """(dotted field path, value) of every leaf of a ROS message; array items as ``name[i]``."""
    for name in message.get_fields_and_field_types():
        value = getattr(message, name)
        path = f'{prefix}{name}'
        if hasattr(value, 'get_fields_and_field_types'):
            yield from message_fields(value, path + '.')
        elif isinstance(value, str) or not isinstance(value, Iterable):
            yield path, value
        else:
            for index, item in enumerate(value):
                if hasattr(item, 'get_fields_and_field_types'):
                    yield from message_fields(item, f'{path}[{index}].')
                else:
                    yield f'{path}[{index}]', item.item() if hasattr(item, 'item') else item


def _same(recorded: object, replayed: object, tolerance: float) -> bool:
    if isinstance(recorded, float) and isinstance(replayed, float):
        if tolerance > 0.0 and math.isfinite(recorded) and math.isfinite(replayed):
            return abs(recorded - replayed) <= tolerance
        return struct.pack('<d', recorded) == struct.pack('<d', replayed)
    return type(recorded) is type(replayed) and recorded == replayed


def _first_difference(topic: str, stamp: int, recorded: Any, replayed: Any, tolerance: float) -> Difference | None:
    left, right = list(message_fields(recorded)), list(message_fields(replayed))
    for (path, a), (other, b) in zip(left, right):
        if path != other or not _same(a, b, tolerance):
            return Difference(topic, stamp, path, a, b)
    if len(left) != len(right):
        longer = left if len(left) > len(right) else right
        return Difference(topic, stamp, longer[min(len(left), len(right))][0] + ' (only in one)',
                          len(left), len(right))
    return None


def _in_turn(messages: Sequence[Stamped]) -> dict[tuple[int, int], Any]:
    """{(stamp, n): message}: the n-th message of each stamp."""
    seen: dict[int, int] = {}
    keyed = {}
    for stamp, message in messages:
        turn = seen.get(stamp, 0)
        seen[stamp] = turn + 1
        keyed[(stamp, turn)] = message
    return keyed


def compare_messages(recorded: Mapping[str, Sequence[Stamped]], replayed: Mapping[str, Sequence[Stamped]],
                     until_ns: int, tolerances: Mapping[str, float] | None = None) -> Comparison:
    """Each recorded message stamped up to ``until_ns`` against its replayed counterpart (a missing
    one is a difference at its field ``(message)``); ``tolerances``: absolute, by topic."""
    tolerances = tolerances or {}
    compared: dict[str, int] = {}
    differences: list[Difference] = []
    stamps: set[int] = set()
    for topic, messages in recorded.items():
        mine = _in_turn(replayed.get(topic, ()))
        count = 0
        for (stamp, turn), message in sorted(_in_turn(messages).items()):
            if stamp > until_ns:
                continue
            stamps.add(stamp)
            count += 1
            other = mine.get((stamp, turn))
            if other is None:
                differences.append(Difference(topic, stamp, '(message)', 'recorded', 'not replayed'))
                break
            difference = _first_difference(topic, stamp, message, other, tolerances.get(topic, 0.0))
            if difference is not None:
                differences.append(difference)
                break
        compared[topic] = count
    first = min(differences, key=lambda d: (d.stamp_ns, d.topic), default=None)
    below = [stamp for stamp in stamps if first is None or stamp < first.stamp_ns]
    return Comparison(compared, first, max(below, default=None))
