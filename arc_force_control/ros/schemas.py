"""
``ros2msg`` schema texts for MCAP, as rosbag2 writes them.

The text of a type is its ``.msg`` file followed by the ``.msg`` of every type it uses,
depth first and each once, each after a line of 80 ``=`` and ``MSG: pkg/Type``. The files
come from the installed packages through the ament index (``share/<pkg>/msg/<Type>.msg``);
with the PyPI wheels the index lives under the interpreter's prefix.
"""

from __future__ import annotations

import os
from pathlib import Path
import re
import sys

__all__ = ['message_definition', 'msg_file', 'PRIMITIVES']

PRIMITIVES = frozenset({'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
                        'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})
SEPARATOR = '=' * 80


def _share(package: str) -> Path:
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory(package))


def msg_file(type_name: str) -> Path:
    """Path of the .msg of 'pkg/msg/Type' (or 'pkg/Type')."""
    package, _, name = _split(type_name)
    return _share(package) / 'msg' / f'{name}.msg'


def _split(type_name: str) -> tuple[str, str, str]:
    parts = type_name.split('/')
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    if len(parts) == 2:
        return parts[0], 'msg', parts[1]
    raise ValueError(f'not a message type name: {type_name!r}')


def _dependencies(text: str, package: str) -> list[str]:
    """Field types of a .msg text that are messages, as 'pkg/Type', in order of appearance."""
    deps = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        if len(tokens) >= 2 and '=' in tokens[1]:
            continue  # a constant: TYPE NAME=value
        field_type = tokens[0]
        base = re.sub(r'\[.*\]$', '', field_type)
        base = re.sub(r'<=\d+$', '', base)
        if base in PRIMITIVES:
            continue
        deps.append(base if '/' in base else f'{package}/{base}')
    return deps


def message_definition(type_name: str) -> str:
    """
    Return the ros2msg text of ``type_name`` ('pkg/msg/Type') with its dependencies.

    Raises FileNotFoundError naming the .msg that the ament index does not provide.
    """
    package, _, _ = _split(type_name)
    top = msg_file(type_name).read_text()
    seen: list[str] = []
    order: list[tuple[str, str]] = []

    def visit(text: str, pkg: str) -> None:
        for dep in _dependencies(text, pkg):
            if dep in seen:
                continue
            seen.append(dep)
            dep_text = msg_file(dep).read_text()
            order.append((dep, dep_text))
            visit(dep_text, dep.split('/')[0])

    visit(top, package)
    parts = [top.rstrip('\n')]
    for dep, dep_text in order:
        parts.append(f'{SEPARATOR}\nMSG: {dep}\n{dep_text.rstrip(chr(10))}')
    return '\n'.join(parts) + '\n'
