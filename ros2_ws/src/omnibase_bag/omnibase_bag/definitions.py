"""Message definition text for MCAP schemas, built as rosbag2 builds it.

rosbag2 (rosbag2_cpp ``LocalMessageDefinitionSource``, used by ``ros2 bag record`` with the MCAP
storage) stores, as the schema of type ``pkg/msg/Type``, the installed ``share/pkg/msg/Type.msg``
followed by every dependency's ``.msg``, each after a line of 80 ``=`` and a line
``MSG: dep_pkg/DepType``.  The dependencies of a text are its non-primitive field types (a type
without a package takes the package of the text), visited in sorted order, depth first, each
once.  A type without a ``.msg`` file falls back to its ``.idl`` files (encoding ``ros2idl``,
``IDL:`` lines); a type with neither gets an empty definition, as rosbag2 does.  Texts given as
``fallback_texts`` stand in for ``.msg`` files that are not installed (the live view's derived
/tf: tf2_msgs is not among the PyPI wheels, its dependencies are).
"""
from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import NamedTuple

__all__ = ['DELIMITER', 'DefinitionSource', 'MessageDefinition', 'package_share']

DELIMITER = '=' * 80 + '\n'
_TYPE_NAME = re.compile(r'^([a-zA-Z0-9_]+)/(?:msg/|srv/)?([a-zA-Z0-9_]+)$')
_MSG_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_IDL_INCLUDE = re.compile(r'(?:^|\n)#include\s+(?:"|<)([a-zA-Z0-9_/]+)\.idl(?:"|>)')
_PRIMITIVE_TYPES = frozenset({'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
                              'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string'})
_MAX_DEPTH = 50  # rosbag2's ROSBAG2_CPP_LOCAL_MESSAGE_DEFINITION_SOURCE_MAX_RECURSION_DEPTH

ShareLocator = Callable[[str], Path]
"""Package name -> its installed share directory; raises LookupError for an unknown package."""


class MessageDefinition(NamedTuple):
    """A schema's encoding (``ros2msg``, ``ros2idl``, ``''`` when none was found) and text."""

    encoding: str
    text: str


class _DefinitionNotFound(Exception):
    pass


def package_share(package: str) -> Path:
    """The share directory of an installed ROS package (ament index)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    try:
        return Path(get_package_share_directory(package))
    except PackageNotFoundError as error:
        raise LookupError(package) from error


class DefinitionSource:
    """Builds and caches the full definition text of message types from installed files."""

    def __init__(self, share_directory: ShareLocator = package_share,
                 fallback_texts: Mapping[str, str] | None = None) -> None:
        self._share_directory = share_directory
        self._fallback_texts = dict(fallback_texts or {})  # 'pkg/msg/Type' -> .msg text
        self._specs: dict[tuple[str, str], tuple[str, list[str]]] = {}

    def definition(self, type_name: str) -> MessageDefinition:
        """The schema of ``type_name`` (``pkg/msg/Type``) as rosbag2 writes it."""
        if not _TYPE_NAME.match(type_name):
            return MessageDefinition('unknown', '')
        try:
            return MessageDefinition('ros2msg', self._full_text(type_name, 'msg'))
        except _DefinitionNotFound:
            pass
        try:
            return MessageDefinition('ros2idl', _delimiter(type_name, 'idl') + self._full_text(type_name, 'idl'))
        except _DefinitionNotFound:
            return MessageDefinition('', '')

    def _full_text(self, root: str, extension: str) -> str:
        seen: set[str] = set()

        def append(type_name: str, depth: int) -> str:
            if depth <= 0:
                raise _DefinitionNotFound(f'{root}: dependencies nest deeper than {_MAX_DEPTH}')
            text, dependencies = self._spec(type_name, extension)
            parts = [text]
            for dependency in dependencies:
                if dependency not in seen:
                    seen.add(dependency)
                    parts += ['\n', _delimiter(dependency, extension), append(dependency, depth - 1)]
            return ''.join(parts)

        return append(root, _MAX_DEPTH)

    def _spec(self, type_name: str, extension: str) -> tuple[str, list[str]]:
        key = (type_name, extension)
        if key not in self._specs:
            match = _TYPE_NAME.match(type_name)
            if match is None:
                raise _DefinitionNotFound(type_name)
            package, name = match.groups()
            try:
                path = self._share_directory(package) / 'msg' / f'{name}.{extension}'
                text = path.read_text()
            except (LookupError, OSError) as error:
                text = self._fallback_texts.get(f'{package}/msg/{name}') if extension == 'msg' else None
                if text is None:
                    raise _DefinitionNotFound(type_name) from error
            self._specs[key] = (text, _dependencies(text, package, extension))
        return self._specs[key]


def _dependencies(text: str, package: str, extension: str) -> list[str]:
    if extension == 'idl':
        return sorted(set(_IDL_INCLUDE.findall(text)))
    found = set()
    for field_type in _MSG_FIELD_TYPE.findall(text):
        if field_type not in _PRIMITIVE_TYPES:
            found.add(field_type if '/' in field_type else f'{package}/{field_type}')
    return sorted(found)


def _delimiter(type_name: str, extension: str) -> str:
    return f'{DELIMITER}{"MSG" if extension == "msg" else "IDL"}: {type_name}\n'
