"""The package builds with colcon as on a full ROS install, laid out as ``ros2 run`` expects."""

import configparser
import importlib.util
from pathlib import Path
import shutil
import subprocess
import sys
import types

import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
IGNORE = shutil.ignore_patterns('.venv', '.git', 'build', 'install', 'log', '__pycache__',
                                '*.egg-info', '.pytest_cache', '.ruff_cache')


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    ws = tmp_path_factory.mktemp('colcon_ws')
    shutil.copytree(ROOT, ws / 'src' / 'model_aided_nav', ignore=IGNORE)
    result = subprocess.run([str(BIN / 'colcon'), 'build', '--event-handlers',
                             'console_direct-'], cwd=ws, capture_output=True, text=True,
                            timeout=600, env={'PATH': f'{BIN}:/usr/bin:/bin', 'HOME': str(ws)})
    assert result.returncode == 0, result.stdout + result.stderr
    return ws


def registered_scripts(ws):
    (egg_info,) = (ws / 'install/model_aided_nav/lib').glob(
        'python3*/site-packages/model_aided_nav-*.egg-info')
    entry_points = configparser.ConfigParser()
    entry_points.read(egg_info / 'entry_points.txt')
    return sorted(entry_points['console_scripts'])


def test_executables_are_where_ros2_run_looks(workspace):
    lib = workspace / 'install/model_aided_nav/lib/model_aided_nav'
    scripts = registered_scripts(workspace)
    assert 'model-aided-nav' in scripts
    assert sorted(p.name for p in lib.iterdir()) == scripts
    assert all((lib / name).stat().st_mode & 0o111 for name in scripts)


def test_ament_index_marker_and_package_xml_are_installed(workspace):
    share = workspace / 'install/model_aided_nav/share'
    assert (share / 'ament_index/resource_index/packages/model_aided_nav').is_file()
    assert (share / 'model_aided_nav/package.xml').read_text() == \
        (ROOT / 'package.xml').read_text()


def test_installed_tool_runs_from_the_install_space(workspace):
    lib = workspace / 'install/model_aided_nav/lib/model_aided_nav'
    script = (f'source {workspace}/install/setup.bash && '
              f'{lib}/model-aided-nav --help && '
              'python3 -c "import model_aided_nav; print(model_aided_nav.__file__)"')
    result = subprocess.run(['bash', '-c', script], cwd='/', capture_output=True, text=True,
                            timeout=120, env={'PATH': f'{BIN}:/usr/bin:/bin'})
    assert result.returncode == 0, result.stderr
    assert 'usage: model-aided-nav' in result.stdout
    assert str(workspace / 'install') in result.stdout.splitlines()[-1]


def test_launch_file_starts_registered_executables(workspace, monkeypatch):
    """launch/ cannot run here (no launch_ros): run it on stand-ins that record each Node."""
    launched = []

    def node(**kwargs):
        launched.append((kwargs['executable'], 'condition' in kwargs))
        return kwargs

    def module(name, **names):
        stand_in = types.ModuleType(name)
        stand_in.__dict__.update(names)
        monkeypatch.setitem(sys.modules, name, stand_in)
    anything = lambda *args, **kwargs: (args, kwargs)  # noqa: E731
    module('launch', LaunchDescription=anything)
    module('launch.actions', DeclareLaunchArgument=anything)
    module('launch.conditions', IfCondition=anything)
    module('launch.substitutions', LaunchConfiguration=anything)
    module('launch_ros')
    module('launch_ros.actions', Node=node)
    launch = workspace / 'install/model_aided_nav/share/model_aided_nav/launch/nav.launch.py'
    spec = importlib.util.spec_from_file_location('nav_launch', launch)
    description = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(description)
    description.generate_launch_description()
    names = [name for name, conditional in launched if not conditional]
    optional = {name for name, conditional in launched if conditional}
    assert set(names) <= set(registered_scripts(workspace))
    assert {'fusion_node', 'ins_node', 'aiding_switch_node'} <= set(names)
    assert optional == {'surge_estimator_node'}
    assert optional <= set(registered_scripts(workspace))


def test_the_shipped_surge_network_is_installed(workspace):
    share = workspace / 'install/model_aided_nav/share/model_aided_nav'
    assert (share / 'models/surge_default.npz').read_bytes() == \
        (ROOT / 'models/surge_default.npz').read_bytes()
