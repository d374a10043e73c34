# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""ros2msg schema text of a message type, built exactly as rosbag2 builds it.

rosbag2's LocalMessageDefinitionSource (the model here) writes the root type's installed
``.msg`` text, then, for each dependency in sorted order, depth-first and each type once, a
newline, a line of 80 ``=``, a line ``MSG: pkg/Type`` (the name as the field spells it,
unqualified names taken in the referring package) and that type's ``.msg`` text. The
leading newline keeps a file without a final newline from gluing onto the separator.
"""

from __future__ import annotations

import os
import re
import sys
from functools import cache
from pathlib import Path

from msm_ros.bag.errors import SchemaNotFoundError

__all__ = ['SEPARATOR', 'schema_text', 'msg_file', 'dependencies', 'share_prefixes']

SEPARATOR = '=' * 80
# A field type at the start of a line: "pkg/Type[] name" or "Type name" (rosbag2's regex).
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_PRIMITIVES = frozenset({'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8',
                         'int16', 'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string'})


def share_prefixes() -> list[Path]:
    """Install prefixes to search.

    AMENT_PREFIX_PATH (colcon/apt), then the interpreter's prefix (the PyPI wheels put
    ``share/<pkg>`` into the virtual environment).
    """
    prefixes = [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    return [*prefixes, Path(sys.prefix)]


def _split(type_name: str) -> tuple[str, str]:
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] == 'msg':
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise SchemaNotFoundError(f'message type {type_name!r} is not pkg/msg/Type or pkg/Type')


def msg_file(type_name: str) -> Path:
    """The installed ``share/<pkg>/msg/<Type>.msg`` of ``pkg/msg/Type`` or ``pkg/Type``."""
    package, name = _split(type_name)
    prefixes = share_prefixes()
    for prefix in prefixes:
        path = prefix / 'share' / package / 'msg' / f'{name}.msg'
        if path.is_file():
            return path
    raise SchemaNotFoundError(f'no {package}/msg/{name}.msg under share/ of '
                              + ', '.join(map(str, prefixes)))


@cache
def _msg_text(type_name: str) -> str:
    return msg_file(type_name).read_text(encoding='utf-8')


def dependencies(text: str, package: str) -> list[str]:
    """Sorted non-primitive field types of a .msg text, as ``pkg/Type``."""
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        name = match.group(1)
        if name not in _PRIMITIVES:
            found.add(name if '/' in name else f'{package}/{name}')
    return sorted(found)


def schema_text(type_name: str) -> str:
    """The full ros2msg definition of ``type_name`` (e.g. ``sensor_msgs/msg/Imu``)."""
    seen: set[str] = set()

    def append(name: str) -> str:
        text = _msg_text(name)
        out = [text]
        for dep in dependencies(text, _split(name)[0]):
            if dep not in seen:
                seen.add(dep)
                out.append(f'\n{SEPARATOR}\nMSG: {dep}\n{append(dep)}')
        return ''.join(out)

    return append(type_name)
