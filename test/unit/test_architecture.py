"""Dependencies point inward: tools -> nodes | offline -> sim -> io -> msg_adapters -> core.

STYLE.md point 1, for the whole package: each room imports only the rooms below it, and
``nodes`` and ``offline`` (the live graph and the analysis of bags) not each other.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FORBIDDEN_IN_CORE = ('rclpy', 'rosbags', 'msg_adapters', 'model_aided_nav.io',
                     'model_aided_nav.sim', 'model_aided_nav.nodes', 'model_aided_nav.offline',
                     'model_aided_nav.tools')


def imported_modules(source):
    """Top-level and nested imports of a Python source, as dotted names."""
    names = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
    return names


def forbidden(name, prefixes):
    return name.endswith('_msgs') or '_msgs.' in name or any(
        name == p or name.startswith(p + '.') for p in prefixes)


def violations(folder, prefixes):
    found = []
    for path in sorted((ROOT / folder).rglob('*.py')):
        for name in imported_modules(path.read_text()):
            if forbidden(name, prefixes):
                found.append(f'{path.relative_to(ROOT)} imports {name}')
    return found


def test_core_imports_no_ros_and_no_outer_layer():
    assert violations('model_aided_nav/core', FORBIDDEN_IN_CORE) == []


def test_adapters_read_messages_without_importing_them():
    # Duck-typed: no message package or rclpy import (kit.py resolves classes by name).
    assert violations('msg_adapters', ('rclpy', 'model_aided_nav.nodes',
                                       'model_aided_nav.tools')) == []


@pytest.mark.parametrize('source', ['import rclpy', 'from sensor_msgs.msg import Imu',
                                    'def f():\n    import nav_msgs.msg', 'import rosbags',
                                    'from msg_adapters import imu'])
def test_the_check_catches_each_kind_of_violation(source):
    assert any(forbidden(n, FORBIDDEN_IN_CORE) for n in imported_modules(source))


def test_core_is_plain_numpy():
    for path in (ROOT / 'model_aided_nav/core').rglob('*.py'):
        for name in imported_modules(path.read_text()):
            top = name.split('.')[0]
            assert top in {'numpy', 'scipy', 'yaml', 'model_aided_nav', 'dataclasses',
                           'typing', 'math', 'enum', 'functools', 'collections', 'bisect',
                           'json', 'difflib'}, \
                f'{path.name} imports {name}'


LAYERS = {'core': 0, 'msg_adapters': 1, 'io': 2, 'sim': 3, 'nodes': 4, 'offline': 4, 'tools': 5}
"""The rooms, lowest first: a module imports only from rooms of a lower rank (or its own)."""


def room(parts):
    """Return the room of a module, by its dotted name's parts; None outside the rooms."""
    if parts[0] == 'msg_adapters':
        return 'msg_adapters'
    if parts[0] == 'model_aided_nav' and len(parts) > 1 and parts[1] in LAYERS:
        return parts[1]
    return None


def upward(here, source):
    """Return the imports of ``source``, a module of room ``here``, into a room not below."""
    return [name for name in imported_modules(source)
            if room(name.split('.')) not in (None, here)
            and LAYERS[room(name.split('.'))] >= LAYERS[here]]


def test_every_room_is_in_a_layer():
    rooms = {p.name for p in (ROOT / 'model_aided_nav').iterdir()
             if p.is_dir() and (p / '__init__.py').exists()}
    assert rooms | {'msg_adapters'} == set(LAYERS)
    assert sorted(p.name for p in (ROOT / 'model_aided_nav').glob('*.py')) == ['__init__.py']


def test_no_room_imports_one_above_or_beside_it():
    found = []
    for path in sorted((ROOT / 'model_aided_nav').rglob('*.py')) + sorted(
            (ROOT / 'msg_adapters').rglob('*.py')):
        here = room(path.relative_to(ROOT).parts)
        if here is not None:
            found += [f'{path.relative_to(ROOT)} imports {name}'
                      for name in upward(here, path.read_text())]
    assert found == []


@pytest.mark.parametrize('here, source', [
    ('offline', 'from model_aided_nav.nodes.common import input_qos'),
    ('nodes', 'from model_aided_nav.offline import pipeline'),
    ('io', 'def f():\n    from model_aided_nav.sim import simulate'),
    ('msg_adapters', 'from model_aided_nav.io import topics'),
    ('core', 'import msg_adapters')])
def test_the_layer_check_catches_an_import_beside_or_up(here, source):
    assert upward(here, source) != []


def test_the_layer_check_lets_an_import_down_or_within_pass():
    assert upward('tools', 'from model_aided_nav.io import topics\nimport msg_adapters\n'
                  'from model_aided_nav.tools.errors import ToolError') == []
