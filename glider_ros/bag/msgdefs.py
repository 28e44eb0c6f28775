"""Message definitions of installed interfaces, in the form rosbag2 stores them.

rosbag2 (Jazzy) stores a schema as the type's ``.msg`` text followed, for each dependency
(depth first, each once), by a line of 80 ``=``, a line ``MSG: pkg/Type`` and that file's
text. The ``.msg`` and ``.json`` (type description with RIHS01 hashes) files of an installed
interface package lie under ``<prefix>/share/<pkg>/msg/``.

The topics of an action carry types of its own (``pkg/action/Name_FeedbackMessage`` on
``<action>/_action/feedback``): their text is built from the installed ``.action`` file
(under ``share/<pkg>/action/``, its goal, result and feedback sections between ``---``
lines) as rosidl generates them: ``Name_FeedbackMessage`` is ``unique_identifier_msgs/UUID
goal_id`` and ``Name_Feedback feedback``. A dependency on an action's own type is written
``MSG: pkg/action/Name_Part`` (the field names it relative, ``Name_Part``, which rosbags,
mcap_ros2 and Foxglove's parser all resolve to it); the hash is the one of the action's
``.json``.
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
    """Split ``pkg/msg/Type``, ``pkg/Type`` or ``pkg/action/Name_Part`` into ``(pkg, Type)``
    (an action's type keeps its ``Name_Part``)."""
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] in ('msg', 'action'):
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise MessageDefinitionError(f'not a message type name: {type_name!r}')


#: the parts of an action that are messages, and the section of the .action of each
_ACTION_SECTIONS = {'Goal': 0, 'Result': 1, 'Feedback': 2}


def action_part(type_name: str) -> tuple[str, str, str] | None:
    """``(pkg, Name, Part)`` of an action's type ``pkg/action/Name_Part``, else None."""
    parts = type_name.split('/')
    if len(parts) != 3 or parts[1] != 'action' or '_' not in parts[2]:
        return None
    name, part = parts[2].split('_', 1)
    if part not in (*_ACTION_SECTIONS, 'FeedbackMessage'):
        raise MessageDefinitionError(f'{type_name}: not a message of an action (Goal, '
                                     'Result, Feedback, FeedbackMessage)')
    return parts[0], name, part


def _prefixes() -> list[Path]:
    paths = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    paths.append(sys.prefix)
    return [Path(p) for p in dict.fromkeys(paths)]


def _interface_file(pkg: str, kind: str, name: str, suffix: str) -> Path:
    for prefix in _prefixes():
        path = prefix / 'share' / pkg / kind / f'{name}{suffix}'
        if path.is_file():
            return path
    raise MessageDefinitionError(
        f'{pkg}/{kind}/{name}{suffix} not found under share/ of '
        f'{[str(p) for p in _prefixes()]}')


@functools.cache
def msg_file(pkg: str, name: str) -> Path:
    """Path of the installed ``<pkg>/msg/<name>.msg`` file."""
    return _interface_file(pkg, 'msg', name, '.msg')


@functools.cache
def action_file(pkg: str, name: str) -> Path:
    """Path of the installed ``<pkg>/action/<name>.action`` file."""
    return _interface_file(pkg, 'action', name, '.action')


def _definition(pkg: str, name: str, kind: str = 'msg') -> str:
    """The ``.msg``-form text of ``pkg/kind/name`` (an action's part: module docstring)."""
    if kind == 'msg':
        return msg_file(pkg, name).read_text()
    found = action_part(f'{pkg}/action/{name}')
    assert found is not None
    _, action, part = found
    if part == 'FeedbackMessage':
        return f'unique_identifier_msgs/UUID goal_id\n{action}_Feedback feedback\n'
    sections = re.split(r'^---[ \t]*$', action_file(pkg, action).read_text(), flags=re.M)
    if len(sections) != 3:
        raise MessageDefinitionError(f'{action_file(pkg, action)}: not three sections')
    return sections[_ACTION_SECTIONS[part]].strip('\n') + '\n'


def _dependencies(pkg: str, text: str, action: str | None = None
                  ) -> list[tuple[str, str, str]]:
    """Non-primitive field types of a ``.msg`` text, in order of appearance, as (pkg, Type,
    kind): a bare ``<action>_Part`` in the text of an action's type is that action's."""
    deps: list[tuple[str, str, str]] = []
    for raw in text.splitlines():
        line = raw.split('#', 1)[0].strip()
        if not line:
            continue
        field_type = line.split()[0]  # constants have primitive types: skipped below
        base = _BOUND.sub('', _ARRAY.sub('', field_type))
        if base in _PRIMITIVES:
            continue
        if '/' in base:
            dep = (*split_type(base), 'msg')
        elif base == 'Header':
            dep = ('std_msgs', 'Header', 'msg')
        elif action is not None and base.startswith(f'{action}_'):
            dep = (pkg, base, 'action')
        else:
            dep = (pkg, base, 'msg')
        if dep not in deps:
            deps.append(dep)
    return deps


@functools.cache
def schema_text(type_name: str) -> str:
    """rosbag2's ``ros2msg`` schema text for ``pkg/msg/Type`` (with dependency texts), or
    for an action's ``pkg/action/Name_Part`` (module docstring)."""
    found = action_part(type_name)
    pkg, name = split_type(type_name)
    kind = 'msg' if found is None else 'action'
    parts = [_definition(pkg, name, kind)]
    seen = {(pkg, name, kind)}

    def visit(pkg: str, text: str, kind: str, name: str) -> None:
        action = name.split('_', 1)[0] if kind == 'action' else None
        for dep in _dependencies(pkg, text, action):
            if dep in seen:
                continue
            seen.add(dep)
            dep_text = _definition(*dep)
            shown = f'{dep[0]}/action/{dep[1]}' if dep[2] == 'action' else f'{dep[0]}/{dep[1]}'
            parts.append(f'{SEPARATOR}\nMSG: {shown}\n{dep_text}')
            visit(dep[0], dep_text, dep[2], dep[1])

    visit(pkg, parts[0], kind, name)
    return '\n'.join(parts)


@functools.cache
def type_hash(type_name: str) -> str:
    """RIHS01 type-description hash of ``pkg/msg/Type`` (or an action's
    ``pkg/action/Name_Part``) from its installed ``.json``."""
    found = action_part(type_name)
    pkg, name = split_type(type_name)
    if found is None:
        path, full = msg_file(pkg, name).with_suffix('.json'), f'{pkg}/msg/{name}'
    else:
        path, full = action_file(pkg, found[1]).with_suffix('.json'), type_name
    try:
        for entry in json.loads(path.read_text())['type_hashes']:
            if entry['type_name'] == full:
                return str(entry['hash_string'])
    except (OSError, KeyError, ValueError) as err:
        raise MessageDefinitionError(f'no type hash for {full} in {path}: {err}') from err
    raise MessageDefinitionError(f'no type hash for {full} in {path}')
