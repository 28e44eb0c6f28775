"""Message definitions of installed interfaces, in the form rosbag2 stores them.

rosbag2 (Jazzy) stores a schema as the type's ``.msg`` text followed, for each dependency
(depth first, each once), by a line of 80 ``=``, a line ``MSG: pkg/Type`` and that file's
text. The ``.msg`` and ``.json`` (type description with RIHS01 hashes) files of an installed
interface package lie under ``<prefix>/share/<pkg>/msg/``.
"""

from __future__ import annotations

import functools
import json
import os
import re
import sys
from pathlib import Path

SEPARATOR = '=' * 80

_PRIMITIVES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring',
})
_ARRAY = re.compile(r'\[[^\]]*\]$')
_BOUND = re.compile(r'<=\d+$')


class MessageDefinitionError(LookupError):
    """An interface's ``.msg`` file cannot be found or parsed."""


def split_type(type_name: str) -> tuple[str, str]:
    """Split ``pkg/msg/Type`` or ``pkg/Type`` into ``(pkg, Type)``."""
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] == 'msg':
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise MessageDefinitionError(f'not a message type name: {type_name!r}')


def _prefixes() -> list[Path]:
    paths = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    paths.append(sys.prefix)
    return [Path(p) for p in dict.fromkeys(paths)]


@functools.cache
def msg_file(pkg: str, name: str) -> Path:
    """Path of the installed ``<pkg>/msg/<name>.msg`` file."""
    for prefix in _prefixes():
        path = prefix / 'share' / pkg / 'msg' / f'{name}.msg'
        if path.is_file():
            return path
    raise MessageDefinitionError(
        f'{pkg}/msg/{name}.msg not found under share/ of {[str(p) for p in _prefixes()]}')


def _dependencies(pkg: str, text: str) -> list[tuple[str, str]]:
    """Non-primitive field types of a ``.msg`` text, in order of appearance."""
    deps: list[tuple[str, str]] = []
    for raw in text.splitlines():
        line = raw.split('#', 1)[0].strip()
        if not line:
            continue
        field_type = line.split()[0]  # constants have primitive types: skipped below
        base = _BOUND.sub('', _ARRAY.sub('', field_type))
        if base in _PRIMITIVES:
            continue
        if '/' in base:
            dep = split_type(base)
        elif base == 'Header':
            dep = ('std_msgs', 'Header')
        else:
            dep = (pkg, base)
        if dep not in deps:
            deps.append(dep)
    return deps


@functools.cache
def schema_text(type_name: str) -> str:
    """rosbag2's ``ros2msg`` schema text for ``pkg/msg/Type`` (with dependency texts)."""
    root = split_type(type_name)
    parts = [msg_file(*root).read_text()]
    seen = {root}

    def visit(pkg: str, text: str) -> None:
        for dep in _dependencies(pkg, text):
            if dep in seen:
                continue
            seen.add(dep)
            dep_text = msg_file(*dep).read_text()
            parts.append(f'{SEPARATOR}\nMSG: {dep[0]}/{dep[1]}\n{dep_text}')
            visit(dep[0], dep_text)

    visit(root[0], parts[0])
    return '\n'.join(parts)


@functools.cache
def type_hash(type_name: str) -> str:
    """RIHS01 type-description hash of ``pkg/msg/Type`` from its installed ``.json``."""
    pkg, name = split_type(type_name)
    path = msg_file(pkg, name).with_suffix('.json')
    full = f'{pkg}/msg/{name}'
    try:
        for entry in json.loads(path.read_text())['type_hashes']:
            if entry['type_name'] == full:
                return str(entry['hash_string'])
    except (OSError, KeyError, ValueError) as err:
        raise MessageDefinitionError(f'no type hash for {full} in {path}: {err}') from err
    raise MessageDefinitionError(f'no type hash for {full} in {path}')
