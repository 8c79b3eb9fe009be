"""Write the README's parameter tables from the nodes' own parameter declarations.

    source env.sh && python tools/parameter_tables.py

Each node declares its parameters once, in a table of ``ParameterSpec``; the README shows those
tables between two markers, and ``tests/test_readme.py`` checks that it still does.
"""
from __future__ import annotations

import math
from pathlib import Path

from omnibase_bringup.declarations import DECLARED_PARAMETERS
from omnibase_ros.parameters import ParameterSpec


def _number(value: float | None) -> str:
    if value is None:
        return ''
    if value in (math.inf, -math.inf):
        return '∞' if value > 0 else '-∞'
    return f'{value:g}'


def _range(spec: ParameterSpec) -> str:
    if spec.choices:
        return ' \\| '.join(spec.choices)
    if spec.minimum is None and spec.maximum is None:
        return ''
    low = ('(' if spec.exclusive_minimum else '[') + _number(spec.minimum if spec.minimum is not None else -math.inf)
    return f'{low}, {_number(spec.maximum if spec.maximum is not None else math.inf)}]'


def _default(value: object) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return _number(value)
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_default(v) for v in value) + ']'
    return f"'{value}'" if isinstance(value, str) else str(value)


def table(specs: tuple[ParameterSpec, ...]) -> str:
    """A markdown table of the parameters: name, type, default, range, run-time change, meaning."""
    rows = ['| parameter | type | default | range | at run time | meaning |', '|---|---|---|---|---|---|']
    for spec in specs:
        kind = {float: 'double', int: 'int', bool: 'bool', str: 'string', list: 'double[]',
                tuple: 'string[]'}[spec.kind]
        rows.append(f'| `{spec.name}` | {kind} | `{_default(spec.default)}` | {_range(spec)} | '
                    f'{"read-only" if spec.read_only else "yes"} | {spec.description.replace("|", "/")} |')
    return '\n'.join(rows)


README = Path(__file__).resolve().parents[1] / 'README.md'
BEGIN, END = '<!-- parameter tables: begin -->', '<!-- parameter tables: end -->'


def readme_section() -> str:
    """The tables of every node, with a heading each, as the README shows them."""
    return '\n\n'.join(f'#### `{node}`\n\n{table(specs)}' for node, specs in DECLARED_PARAMETERS.items())


def current_section(text: str) -> str:
    """What the README holds between the markers now."""
    return text[text.index(BEGIN) + len(BEGIN):text.index(END)].strip()


if __name__ == '__main__':
    text = README.read_text()
    README.write_text(text[:text.index(BEGIN) + len(BEGIN)] + '\n' + readme_section() + '\n'
                      + text[text.index(END):])
