"""Python classes of ROS message types by name (``pkg/msg/Type``), without rosidl_runtime_py."""
from __future__ import annotations

import functools
import importlib
import re
from typing import Any

from .errors import BagError
from .reader import BagMessage

__all__ = ['decode', 'message_class']

_TYPE_NAME = re.compile(r'^([a-zA-Z0-9_]+)/(msg|srv|action)/([a-zA-Z0-9_]+)$')


@functools.cache
def message_class(type_name: str) -> type:
    """The generated class of ``type_name``; LookupError when it is not installed here."""
    match = _TYPE_NAME.match(type_name)
    if match is None:
        raise LookupError(f"'{type_name}' is not a ROS 2 type name (pkg/msg/Type)")
    package, kind, name = match.groups()
    try:
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ImportError, AttributeError):
        raise LookupError(f'message type {type_name} is not installed') from None


def decode(message: BagMessage) -> Any:
    """The decoded message of a recorded one (rclpy's deserializer).

    BagError naming the topic when the type is not installed or the bytes are not such a message.
    """
    from rclpy.serialization import deserialize_message
    try:
        return deserialize_message(message.data, message_class(message.type))
    except LookupError as error:
        raise BagError(f'{message.topic}: {error}') from None
    except RuntimeError:
        raise BagError(f'{message.topic}: bytes that are not a {message.type}') from None
