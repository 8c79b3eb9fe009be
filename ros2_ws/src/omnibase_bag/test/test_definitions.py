"""Schema text: the installed .msg files in rosbag2's order, checked against the message classes."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from omnibase_bag.definitions import DELIMITER, DefinitionSource, MessageDefinition, package_share

SUITE_TYPES = [
    'sensor_msgs/msg/JointState', 'nav_msgs/msg/Odometry', 'rosgraph_msgs/msg/Clock',
    'geometry_msgs/msg/Twist', 'geometry_msgs/msg/TwistStamped', 'geometry_msgs/msg/WrenchStamped',
    'omnibase_msgs/msg/WheelTorqueCommand', 'omnibase_msgs/msg/EnergyState',
    'omnibase_msgs/msg/RollingForces', 'omnibase_msgs/msg/ControllerState',
]


def _nested_types(type_name: str) -> set[str]:
    """Every message type nested in ``type_name`` (as pkg/Type), from the generated Python classes."""
    pytest.importorskip('rclpy')
    from omnibase_bag.message_types import message_class

    found: set[str] = set()
    pending = [type_name]
    while pending:
        cls = message_class(pending.pop())
        for field_type in cls.get_fields_and_field_types().values():
            inner = re.sub(r'^sequence<(.*?)(, \d+)?>$', r'\1', field_type).split('[')[0]
            if '/' in inner and inner not in found:
                found.add(inner)
                package, name = inner.split('/')
                pending.append(f'{package}/msg/{name}')
    return found


def _sections(text: str) -> tuple[str, dict[str, str]]:
    """The root text and {pkg/Type: text} of each dependency section."""
    parts = text.split('\n' + DELIMITER)
    sections = {}
    for part in parts[1:]:
        header, _, body = part.partition('\n')
        assert header.startswith('MSG: ')
        sections[header[len('MSG: '):]] = body
    return parts[0], sections


@pytest.mark.parametrize('type_name', SUITE_TYPES, ids=[t.rsplit('/', 1)[-1] for t in SUITE_TYPES])
def test_schema_is_the_installed_files_of_the_type_and_every_dependency(type_name: str) -> None:
    pytest.importorskip('ament_index_python')
    definition = DefinitionSource().definition(type_name)
    assert definition.encoding == 'ros2msg'
    root, sections = _sections(definition.text)
    package, _, name = type_name.split('/')
    assert root == (package_share(package) / 'msg' / f'{name}.msg').read_text()
    assert set(sections) == _nested_types(type_name)
    for dependency, body in sections.items():
        dep_package, dep_name = dependency.split('/')
        assert body == (package_share(dep_package) / 'msg' / f'{dep_name}.msg').read_text()


def _fake_share(root: Path, files: dict[str, str]):
    for path, text in files.items():
        (root / path).parent.mkdir(parents=True, exist_ok=True)
        (root / path).write_text(text)

    def locate(package: str) -> Path:
        if not (root / package).is_dir():
            raise LookupError(package)
        return root / package
    return locate


def test_dependencies_sorted_depth_first_each_once_local_names_take_the_package(tmp_path: Path) -> None:
    locate = _fake_share(tmp_path, {
        'a/msg/Top.msg': '# top\nb/Leaf[] leaves\nMid mid  # same package\nuint8 K=1\nstring<=5 s\n',
        'a/msg/Mid.msg': 'b/Leaf leaf\nb/Other other\n',
        'b/msg/Leaf.msg': 'int32 x\n',
        'b/msg/Other.msg': 'float64[3] y\n',
    })
    bar = '=' * 80
    expected = ('# top\nb/Leaf[] leaves\nMid mid  # same package\nuint8 K=1\nstring<=5 s\n'
                f'\n{bar}\nMSG: a/Mid\nb/Leaf leaf\nb/Other other\n'
                f'\n{bar}\nMSG: b/Leaf\nint32 x\n'
                f'\n{bar}\nMSG: b/Other\nfloat64[3] y\n')
    assert DefinitionSource(locate).definition('a/msg/Top') == MessageDefinition('ros2msg', expected)


def test_idl_fallback_and_empty_definition_when_nothing_is_installed(tmp_path: Path) -> None:
    locate = _fake_share(tmp_path, {
        'c/msg/OnlyIdl.idl': '#include "c/msg/Part.idl"\nmodule c {};\n',
        'c/msg/Part.idl': 'module c { module msg { struct Part { long x; }; }; };\n',
    })
    bar = '=' * 80
    definition = DefinitionSource(locate).definition('c/msg/OnlyIdl')
    assert definition == MessageDefinition('ros2idl', (
        f'{bar}\nIDL: c/msg/OnlyIdl\n#include "c/msg/Part.idl"\nmodule c {{}};\n'
        f'\n{bar}\nIDL: c/msg/Part\nmodule c {{ module msg {{ struct Part {{ long x; }}; }}; }};\n'))
    assert DefinitionSource(locate).definition('nowhere_msgs/msg/Thing') == MessageDefinition('', '')
    assert DefinitionSource(locate).definition('not a type') == MessageDefinition('unknown', '')
