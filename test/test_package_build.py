# Copyright 2026 The antisway_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Build the package with colcon, as a ROS 2 workspace would, and check the install.

`ros2 run antisway_ros <exe>` finds the package prefix through the ament index and runs
``<prefix>/lib/antisway_ros/<exe>``; these tests resolve the same way from a freshly
built install space (in a temporary folder) and start every executable with --help.
The list of executables is read from setup.py's source, independently of what the
build produced.  The last tests follow the README's Ubuntu 24.04 recipe: a virtual
environment with ``--system-site-packages`` over the ROS underlay, colcon run by that
environment's Python.
"""

import ast
import configparser
import filecmp
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import sysconfig
import time

import pytest
import rclpy
from rclpy.context import Context

REPO_ROOT = Path(__file__).resolve().parent.parent
PACKAGE = 'antisway_ros'
# Generous guards against a hung process, not performance limits.
BUILD_TIMEOUT_S = 600
HELP_TIMEOUT_S = 120


def console_scripts_in_setup_py():
    """Return ``{name: 'module:function'}`` as written in setup.py's entry_points."""
    tree = ast.parse((REPO_ROOT / 'setup.py').read_text(encoding='utf-8'))
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == 'entry_points':
            specs = ast.literal_eval(node.value)['console_scripts']
            return dict(
                tuple(part.strip() for part in spec.split('=', 1)) for spec in specs)
    raise AssertionError('setup.py passes no entry_points to setup()')


CONSOLE_SCRIPTS = console_scripts_in_setup_py()


def tail(text, lines=40):
    """Return the last lines of a process's output, for assertion messages."""
    return '\n'.join(text.splitlines()[-lines:])


def run_sourced(install_base, *command, timeout_s=HELP_TIMEOUT_S):
    """Run command in a bash that has sourced the install space's setup.sh."""
    script = '. "$0/setup.sh" && exec "$@"'
    return subprocess.run(
        ['bash', '-c', script, str(install_base), *command],
        cwd=install_base.parent, capture_output=True, text=True, timeout=timeout_s,
        stdin=subprocess.DEVNULL)


@pytest.fixture(scope='module')
def install_base(tmp_path_factory):
    """Build the repository with colcon into a temporary workspace; its install base."""
    colcon = Path(sys.executable).with_name('colcon')
    if not colcon.exists():
        pytest.fail(
            f'colcon is not installed next to {sys.executable}: run `make venv` and '
            'test with .venv/bin/python')
    workspace = tmp_path_factory.mktemp('colcon_ws')
    env = dict(os.environ)
    env['PATH'] = str(colcon.parent) + os.pathsep + env.get('PATH', '')
    env['COLCON_HOME'] = str(workspace / 'colcon_home')
    result = subprocess.run(
        [str(colcon), '--log-base', str(workspace / 'log'), 'build',
         '--paths', str(REPO_ROOT),
         '--build-base', str(workspace / 'build'),
         '--install-base', str(workspace / 'install'),
         '--event-handlers', 'console_direct+'],
        cwd=workspace, env=env, capture_output=True, text=True,
        timeout=BUILD_TIMEOUT_S, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, \
        f'colcon build failed ({result.returncode}):\n{tail(result.stdout + result.stderr)}'
    return workspace / 'install'


@pytest.fixture(scope='module')
def package_prefix(install_base):
    return install_base / PACKAGE


def test_ament_index_resolves_package(install_base, package_prefix):
    marker = package_prefix / 'share/ament_index/resource_index/packages' / PACKAGE
    assert marker.is_file(), f'{marker} missing: ros2 run would not find {PACKAGE}'
    result = run_sourced(
        install_base, sys.executable, '-c',
        'from ament_index_python.packages import get_package_prefix; '
        f'print(get_package_prefix({PACKAGE!r}))')
    assert result.returncode == 0, tail(result.stderr)
    assert Path(result.stdout.strip()) == package_prefix


def test_share_holds_package_xml_and_config(package_prefix):
    share = package_prefix / 'share' / PACKAGE
    assert filecmp.cmp(share / 'package.xml', REPO_ROOT / 'package.xml', shallow=False)
    source_configs = sorted(str(path.relative_to(REPO_ROOT / 'config'))
                            for path in (REPO_ROOT / 'config').glob('**/*.yaml'))
    installed_configs = sorted(str(path.relative_to(share / 'config'))
                               for path in (share / 'config').glob('**/*.yaml'))
    assert installed_configs == source_configs
    assert any(name.startswith('scenarios/') for name in source_configs)
    for name in source_configs:
        assert filecmp.cmp(
            share / 'config' / name, REPO_ROOT / 'config' / name, shallow=False), name


def test_share_holds_the_launch_files_and_the_files_they_name(package_prefix):
    from test_launch_files import LAUNCH_FILES, share_files_named
    share = package_prefix / 'share' / PACKAGE
    installed = sorted(p.name for p in (share / 'launch').glob('*'))
    assert installed == [p.name for p in LAUNCH_FILES]
    for path in LAUNCH_FILES:
        assert filecmp.cmp(share / 'launch' / path.name, path, shallow=False), path.name
        for parts in share_files_named(path):
            assert share.joinpath(*parts).is_file(), f'{path.name}: {"/".join(parts)}'


def test_installed_metadata_lists_the_setup_py_executables(package_prefix):
    # python -m antisway_ros dispatches through this metadata.
    egg_infos = list(package_prefix.glob(f'lib/python*/site-packages/{PACKAGE}-*.egg-info'))
    assert len(egg_infos) == 1, egg_infos
    entry_points = configparser.ConfigParser(delimiters=('=',))
    entry_points.read(egg_infos[0] / 'entry_points.txt', encoding='utf-8')
    assert dict(entry_points['console_scripts']) == CONSOLE_SCRIPTS


def test_package_imports_from_install_space(install_base, package_prefix):
    result = run_sourced(
        install_base, sys.executable, '-c', f'import {PACKAGE}; print({PACKAGE}.__file__)')
    assert result.returncode == 0, tail(result.stderr)
    module_file = Path(result.stdout.strip())
    assert package_prefix in module_file.parents, \
        f'{PACKAGE} was imported from {module_file}, not from the install space'


@pytest.mark.parametrize('name', sorted(CONSOLE_SCRIPTS))
def test_executable_starts_with_help(install_base, package_prefix, name):
    executable = package_prefix / 'lib' / PACKAGE / name
    assert executable.is_file(), f'{executable} was not installed'
    assert os.access(executable, os.X_OK), f'{executable} is not executable'
    result = run_sourced(install_base, str(executable), '--help')
    assert result.returncode == 0, (
        f'`ros2 run {PACKAGE} {name} --help` ({CONSOLE_SCRIPTS[name]}) exited '
        f'{result.returncode}:\n{tail(result.stderr)}')
    assert result.stdout.strip(), f'{name} --help printed no usage'


def node_names_seen(names, limit_s=30.0):
    """Wait (bounded) until every node name is in the ROS graph; return those seen."""
    context = Context()
    rclpy.init(context=context)
    watcher = rclpy.create_node('package_build_watcher', context=context)
    try:
        deadline = time.monotonic() + limit_s
        seen = set()
        while time.monotonic() < deadline and not set(names) <= seen:
            seen = set(watcher.get_node_names())
            time.sleep(0.2)  # polling the graph, not waiting for a result
        return set(names) & seen
    finally:
        watcher.destroy_node()
        context.try_shutdown()


@pytest.mark.parametrize('name,node,args', [
    ('controller', 'antisway_controller', []),
    ('sim_gantry', 'sim_gantry', []),
    ('record', 'antisway_recorder', ['--ros-args', '-p', 'output_dir:={tmp}']),
])
def test_installed_node_runs_and_stops_cleanly_on_ctrl_c(install_base, package_prefix,
                                                         tmp_path, name, node, args):
    executable = package_prefix / 'lib' / PACKAGE / name
    script = '. "$0/setup.sh" && exec "$@"'
    args = [a.replace('{tmp}', str(tmp_path)) for a in args]
    # A name of its own: a node of the default name that an earlier test killed stays in
    # the graph until its lease runs out, and Ctrl-C would then reach this process
    # while it still imports.
    node = f'{node}_{os.getpid()}_{name}'
    if '--ros-args' not in args:
        args = args + ['--ros-args']
    args = args + ['-r', f'__node:={node}']
    proc = subprocess.Popen(['bash', '-c', script, str(install_base), str(executable), *args],
                            cwd=install_base.parent, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    try:
        assert node_names_seen([node]) == {node}, f'{name} did not come up'
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, tail(err)
    assert 'Traceback' not in err, tail(err)


def test_installed_simulate_runs_an_installed_scenario(install_base, package_prefix):
    scenario = package_prefix / 'share' / PACKAGE / 'config' / 'scenarios' / 'short_move_1m.yaml'
    result = run_sourced(install_base, str(package_prefix / 'lib' / PACKAGE / 'simulate'),
                         '--scenario', str(scenario), '--json', timeout_s=120)
    assert result.returncode == 0, tail(result.stderr)
    assert json.loads(result.stdout)['metrics']['settled'] is True


# -- the README's Ubuntu 24.04 recipe ---------------------------------------------------

#: The recipe's commands, as the README gives them (run from the workspace).
VENV_RECIPE = ('python3 -m venv --system-site-packages venv',
               'touch venv/COLCON_IGNORE',
               'venv/bin/python -m pip install mcap rosbags',
               'venv/bin/python -m colcon build --paths src/antisway_ros')


def test_readme_gives_the_virtual_environment_recipe():
    readme = (REPO_ROOT / 'README.md').read_text(encoding='utf-8')
    for command in VENV_RECIPE:
        assert f'\n{command}\n' in readme, f'README no longer says: {command}'


@pytest.fixture(scope='module')
def venv_workspace(tmp_path_factory):
    """
    Follow the recipe in a temporary workspace; return (workspace, environment).

    The Python running the tests plays Ubuntu's: its site-packages (rclpy, the
    messages, colcon, numpy, mcap, rosbags) go on PYTHONPATH, as sourcing
    /opt/ros/jazzy/setup.bash puts ROS's there; so the pip step has nothing to add
    and is left out (it needs the network).
    """
    workspace = tmp_path_factory.mktemp('venv_ws')
    (workspace / 'src').mkdir()
    (workspace / 'src' / PACKAGE).symlink_to(REPO_ROOT, target_is_directory=True)
    env = dict(os.environ)
    env['PYTHONPATH'] = sysconfig.get_paths()['purelib']
    env['COLCON_HOME'] = str(workspace / 'colcon_home')
    base_python = getattr(sys, '_base_executable', sys.executable)
    for command in (VENV_RECIPE[0].replace('python3', base_python, 1), VENV_RECIPE[1],
                    VENV_RECIPE[3]):
        result = subprocess.run(command.split(), cwd=workspace, env=env, capture_output=True,
                                text=True, timeout=BUILD_TIMEOUT_S, stdin=subprocess.DEVNULL)
        assert result.returncode == 0, f'{command}:\n{tail(result.stdout + result.stderr)}'
    return workspace, env


def test_venv_build_runs_the_executables_with_the_venv_python(venv_workspace):
    workspace, env = venv_workspace
    venv_python = workspace / 'venv' / 'bin' / 'python'
    bin_dir = workspace / 'install' / PACKAGE / 'lib' / PACKAGE
    for name in sorted(CONSOLE_SCRIPTS):
        first_line = (bin_dir / name).read_text(encoding='utf-8').splitlines()[0]
        # The venv's Python, which holds what pip installed: not the one colcon ran from.
        assert first_line == f'#!{venv_python}', f'{name}: {first_line}'
    script = '. "$0/setup.sh" && exec "$@"'
    result = subprocess.run(
        ['bash', '-c', script, str(workspace / 'install'), str(bin_dir / 'analyze'), '--help'],
        cwd=workspace, env=env, capture_output=True, text=True, timeout=HELP_TIMEOUT_S,
        stdin=subprocess.DEVNULL)
    assert result.returncode == 0, tail(result.stderr)
    check = ('import antisway_ros, antisway_ros.bag.writer, antisway_ros.nodes.sim_gantry; '
             'print(antisway_ros.__file__)')
    result = subprocess.run(['bash', '-c', script, str(workspace / 'install'), str(venv_python),
                             '-c', check], cwd=workspace, env=env, capture_output=True,
                            text=True, timeout=HELP_TIMEOUT_S, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, tail(result.stderr)
    assert (workspace / 'install' / PACKAGE) in Path(result.stdout.strip()).parents
