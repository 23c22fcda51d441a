"""Dependencies point inward: nodes -> msg_adapters -> core (STYLE.md point 1)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FORBIDDEN_IN_CORE = ('rclpy', 'rosbags', 'msg_adapters', 'model_aided_nav.nodes',
                     'model_aided_nav.tools', 'model_aided_nav.bagio')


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
