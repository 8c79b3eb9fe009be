"""Parameter overrides a node does not declare, named at start with the closest declared names.

rclpy keeps every override given to a node (``-p``, the sections of ``--params-file`` files whose key
matches the node, what launch passes, which arrives as such a file) and silently ignores those the
node never declares: a mistyped gain or radius runs with the default.  :func:`check_parameters`
compares them with what the node declared once it is built, and warns once per unknown name, saying
where it came from and what the user probably meant; with ``strict_parameters`` it refuses to start
(the entry point turns the ValueError into one line and exit code 2).
"""
from __future__ import annotations

import difflib
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml
from rclpy.node import Node

from .parameters import ParameterSpec, declare_parameters

__all__ = ['STRICT_PARAMETERS', 'check_parameters', 'file_section_applies', 'override_sources',
           'unknown_parameter_lines']

STRICT_PARAMETERS = ParameterSpec(
    'strict_parameters', bool, False,
    'refuse to start (exit code 2) when an override names a parameter this node does not declare; '
    'false: one warning per unknown name', read_only=True)
"""Declared on every omnibase node by the entry point; bringup's launch file and the demo set it."""

_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)  # libyaml where PyYAML has it (faster)
_PARAMS = ('-p', '--param')
_PARAMS_FILE = '--params-file'


def file_section_applies(key: str, fully_qualified_name: str) -> bool:
    """Whether a params-file section ``key`` (``/**``, ``/**/name``, ``/ns/name``, ``name``, with rcl's
    ``*`` for one name token and ``**`` for any number) applies to the node ``fully_qualified_name``."""
    pattern = ''.join('(/[^/]+)*' if token == '**' else '/[^/]+' if token == '*' else '/' + re.escape(token)
                      for token in key.strip('/').split('/') if token)
    return re.fullmatch(pattern or '/', fully_qualified_name) is not None


def _flattened(values: Mapping[str, Any], prefix: str = '') -> list[str]:
    """Parameter names of a ``ros__parameters`` mapping, nested mappings joined with '.' as rcl does."""
    names = []
    for key, value in values.items():
        name = f'{prefix}{key}'
        names += _flattened(value, name + '.') if isinstance(value, Mapping) else [name]
    return names


def _ros_arguments(args: Sequence[str]) -> list[str]:
    """The tokens between each ``--ros-args`` and the next ``--``."""
    tokens, inside = [], False
    for token in args:
        if token == '--ros-args':
            inside = True
        elif token == '--':
            inside = False
        elif inside:
            tokens.append(token)
    return tokens


def override_sources(args: Sequence[str], node_name: str, fully_qualified_name: str) -> dict[str, str]:
    """Parameter name -> where the command line ``args`` gave it to this node (``-p`` or a params file
    and its section); files that cannot be read are passed over (rcl reports them itself)."""
    sources: dict[str, str] = {}
    tokens = _ros_arguments(args)
    for option, value in zip(tokens, tokens[1:]):
        if option in _PARAMS and ':=' in value:
            target, _, name = value.partition(':=')[0].rpartition(':')
            if target in ('', node_name, fully_qualified_name):
                sources.setdefault(name, f'-p {value.partition(":=")[0]}')
        elif option == _PARAMS_FILE:
            try:
                document = yaml.load(Path(value).read_text(), Loader=_LOADER)
            except (OSError, yaml.YAMLError):
                continue
            for key, section in (document.items() if isinstance(document, Mapping) else ()):
                if isinstance(section, Mapping) and isinstance(section.get('ros__parameters'), Mapping) \
                        and file_section_applies(str(key), fully_qualified_name):
                    for name in _flattened(section['ros__parameters']):
                        sources.setdefault(name, f'params file {value} ({key})')
    return sources


def unknown_parameter_lines(node: Node, args: Sequence[str]) -> list[str]:
    """One line per override ``node`` does not declare: its name, its source, the closest declared names."""
    declared = list(node.get_parameters_by_prefix(''))
    # rclpy keeps the overrides it was given but offers no public way to read them
    unknown = sorted(name for name in node._parameter_overrides if not node.has_parameter(name))  # noqa: SLF001
    if not unknown:
        return []
    sources = override_sources(args, node.get_name(), node.get_fully_qualified_name())
    lines = []
    for name in unknown:
        close = difflib.get_close_matches(name, declared, n=3, cutoff=0.6)
        hint = f"did you mean {', '.join(close[:-1])} or {close[-1]}?" if len(close) > 1 else \
            f'did you mean {close[0]}?' if close else 'no declared parameter is close.'
        lines.append(f"{node.get_fully_qualified_name()}: unknown parameter '{name}' (from "
                     f"{sources.get(name, 'an override, such as a launch file')}); {hint}")
    return lines


def check_parameters(node: Node, args: Sequence[str]) -> None:
    """Declare ``strict_parameters`` on ``node`` and check its overrides (see the module docstring).

    Raises ValueError with the lines of :func:`unknown_parameter_lines` when ``strict_parameters`` is
    true; otherwise logs each as a warning.
    """
    strict = declare_parameters(node, (STRICT_PARAMETERS,))[STRICT_PARAMETERS.name]
    lines = unknown_parameter_lines(node, args)
    if lines and strict:
        raise ValueError(' | '.join(lines) + ' Not starting (strict_parameters).')
    for line in lines:
        node.get_logger().warning(line + ' It is ignored.')
