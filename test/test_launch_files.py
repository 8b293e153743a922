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
The launch files in launch/: what they name exists, and (where launch is) they run.

`launch` and `launch_ros` have no PyPI wheels, so most of this reads the files with
``ast`` instead of running them: every ``Node`` starts an executable of setup.py's
console_scripts in this package, every parameter it sets is in that node's parameter
table, every launch configuration it reads is declared, and every file it names in
the package share exists in the source tree (test_package_build.py checks that the
build installs them).  Where launch is importable and the package is installed (a
sourced colcon workspace), the last tests start them with ``launch.LaunchService``.
"""

import ast
from pathlib import Path
import threading
import time

from antisway_ros.nodes import controller, recorder, sim_gantry
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from test_package_build import CONSOLE_SCRIPTS

REPO_ROOT = Path(__file__).resolve().parent.parent
PACKAGE = 'antisway_ros'
LAUNCH_FILES = sorted((REPO_ROOT / 'launch').glob('*.launch.py'))
#: Executable -> the names of the parameters its node declares.
PARAMETER_NAMES = {
    'controller': {s.name for s in controller.PARAMETERS},
    'sim_gantry': {s.name for s in sim_gantry.PARAMETERS},
    'record': {s.name for s in recorder.RECORDER_PARAMETERS},
}
#: Declared by every rclpy node.
NODE_PARAMETERS = {'use_sim_time'}
# Generous guards against a hung launch, not performance limits.
LAUNCH_LIMIT_S = 60.0


def string_value(node, constants=None):
    """Return the text of a string constant (or of a module constant it names), or None."""
    if isinstance(node, ast.Name) and constants:
        node = constants.get(node.id)
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    return None


def module_constants(tree):
    """Return {name: value node} of the module-level assignments."""
    return {target.id: n.value for n in tree.body if isinstance(n, ast.Assign)
            for target in n.targets if isinstance(target, ast.Name)}


def call_name(call):
    func = call.func
    return func.attr if isinstance(func, ast.Attribute) else getattr(func, 'id', None)


def calls(tree, *names):
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and call_name(n) in names]


def keyword(call, name):
    return next((k.value for k in call.keywords if k.arg == name), None)


def read(path):
    source = path.read_text(encoding='utf-8')
    compile(source, str(path), 'exec')  # a syntax error fails here, with its line
    return ast.parse(source, filename=str(path))


def nodes_of(tree):
    """Return [(executable, {parameter names set in dicts})] of every Node action."""
    out = []
    constants = module_constants(tree)
    for call in calls(tree, 'Node', 'LifecycleNode'):
        assert string_value(keyword(call, 'package'), constants) == PACKAGE, ast.dump(call)
        executable = string_value(keyword(call, 'executable'))
        names = set()
        parameters = keyword(call, 'parameters')
        for item in (parameters.elts if parameters is not None else ()):
            if isinstance(item, ast.Dict):
                keys = [string_value(k) for k in item.keys]
                assert None not in keys, f'a parameter name is not a literal: {ast.dump(item)}'
                names.update(keys)
        out.append((executable, names))
    return out


def test_there_are_the_two_launch_files():
    assert [p.name for p in LAUNCH_FILES] == ['controller.launch.py', 'sim_crane.launch.py']


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_launch_file_starts_executables_of_this_package_with_their_parameters(path):
    tree = read(path)
    assert any(isinstance(n, ast.FunctionDef) and n.name == 'generate_launch_description'
               for n in tree.body)
    nodes = nodes_of(tree)
    assert nodes, 'starts no node'
    for executable, names in nodes:
        assert executable in CONSOLE_SCRIPTS, f'{executable!r} is not a console_script'
        unknown = names - PARAMETER_NAMES[executable] - NODE_PARAMETERS
        assert not unknown, f'{executable} declares no parameter {sorted(unknown)}'


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_launch_configurations_are_declared_with_valid_defaults(path):
    tree = read(path)
    declared = {}
    for call in calls(tree, 'DeclareLaunchArgument'):
        name = string_value(call.args[0])
        assert name and name not in declared, f'argument declared twice or unnamed: {name}'
        assert string_value(keyword(call, 'description')) or isinstance(
            keyword(call, 'description'), ast.AST), f'{name} has no description'
        declared[name] = call
        choices = keyword(call, 'choices')
        default = string_value(keyword(call, 'default_value'))
        if choices is not None and default is not None:
            if isinstance(choices, ast.Name):
                choices = module_constants(tree)[choices.id]
            options = ast.literal_eval(choices)
            assert default in options, f'{name}: default {default!r} not in {options}'
    used = {string_value(c.args[0]) for c in calls(tree, 'LaunchConfiguration')}
    assert used == set(declared), f'used {sorted(used)}, declared {sorted(declared)}'


def share_files_named(path):
    """Return the path parts of every file a launch file names in the package share."""
    # They are written os.path.join(share, 'config', 'controller.yaml').
    named = [[string_value(a) for a in c.args[1:]] for c in calls(read(path), 'join')]
    for parts in named:
        assert None not in parts, f'{path.name}: a share path that is not literal: {parts}'
    return named


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_files_named_in_the_share_exist(path):
    named = share_files_named(path)
    assert named, 'names no file in the share'
    for parts in named:
        assert (REPO_ROOT.joinpath(*parts)).is_file(), '/'.join(parts)


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_the_controller_starts_active_only_with_the_simulated_crane(path):
    for call in calls(read(path), 'Node'):
        if string_value(keyword(call, 'executable')) != 'controller':
            continue
        for item in keyword(call, 'parameters').elts:
            if isinstance(item, ast.Dict):
                values = dict(zip((string_value(k) for k in item.keys), item.values))
                autostart = values['autostart']
    if path.name == 'sim_crane.launch.py':
        assert isinstance(autostart, ast.Constant) and autostart.value is True
    else:  # an argument, default false: a real crane moves only when told
        assert 'LaunchConfiguration' in ast.dump(autostart)
        declaration = next(c for c in calls(read(path), 'DeclareLaunchArgument')
                           if string_value(c.args[0]) == 'autostart')
        assert string_value(keyword(declaration, 'default_value')) == 'false'


# -- running them: only where launch exists --------------------------------------------

def installed_launch_file(name):
    # launch.actions, not launch: the repository's launch/ folder is importable as a
    # namespace package named launch when the tests run from the repository root.
    pytest.importorskip('launch.actions', reason='launch (ROS 2) is not installed: it has no PyPI '
                        'wheel; the launch files were checked statically above')
    pytest.importorskip('launch_ros.actions', reason='launch_ros (ROS 2) is not installed')
    from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
    try:
        share = Path(get_package_share_directory(PACKAGE))
    except PackageNotFoundError:
        pytest.skip(f'{PACKAGE} is not installed in a sourced workspace (colcon build, '
                    'then source install/setup.bash)')
    return share / 'launch' / name


def parameter_of(watcher, node_name, name):
    """Return the value of a node's parameter through its get_parameters service."""
    from rcl_interfaces.srv import GetParameters
    client = watcher.create_client(GetParameters, f'{node_name}/get_parameters')
    assert client.wait_for_service(timeout_sec=LAUNCH_LIMIT_S)
    future = client.call_async(GetParameters.Request(names=[name]))
    executor = SingleThreadedExecutor(context=watcher.context)
    executor.add_node(watcher)
    executor.spin_until_future_complete(future, timeout_sec=LAUNCH_LIMIT_S)
    executor.remove_node(watcher)
    return future.result().values[0].double_value


def run_launch(path, arguments, node_names, query=None):
    """
    Run a launch file until the nodes are up (bounded).

    Returns (nodes seen, exit code, ``query(watcher node)`` asked once they are up).
    """
    import launch
    from launch.actions import IncludeLaunchDescription
    from launch.launch_description_sources import PythonLaunchDescriptionSource
    service = launch.LaunchService()
    service.include_launch_description(launch.LaunchDescription([IncludeLaunchDescription(
        PythonLaunchDescriptionSource(str(path)), launch_arguments=arguments.items())]))
    seen = set()
    answer = []

    def watch():
        context = Context()
        rclpy.init(context=context)
        watcher = rclpy.create_node('launch_watcher', context=context)
        try:
            deadline = time.monotonic() + LAUNCH_LIMIT_S
            while time.monotonic() < deadline and not set(node_names) <= seen:
                seen.update(f'{ns.rstrip("/")}/{n}'
                            for n, ns in watcher.get_node_names_and_namespaces())
                time.sleep(0.2)  # polling the graph, not waiting for a result
            if query is not None and set(node_names) <= seen:
                answer.append(query(watcher))
        finally:
            watcher.destroy_node()
            context.try_shutdown()
            service.shutdown()

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    code = service.run()
    thread.join(timeout=LAUNCH_LIMIT_S)
    return set(node_names) & seen, code, answer


def test_controller_launch_file_runs_namespaced_with_a_params_file(tmp_path):
    path = installed_launch_file('controller.launch.py')
    params = tmp_path / 'params.yaml'
    params.write_text('/**:\n  ros__parameters:\n    v_max_mps: 0.7\n')
    node = '/crane1/antisway_controller'
    seen, code, answer = run_launch(
        path, {'namespace': 'crane1', 'params_file': str(params)}, [node],
        query=lambda watcher: parameter_of(watcher, node, 'v_max_mps'))
    assert seen == {node}
    assert answer == [0.7]  # the file's value, not the default
    assert code == 0


def test_sim_crane_launch_file_runs_and_records(tmp_path):
    path = installed_launch_file('sim_crane.launch.py')
    names = ['/sim_gantry', '/antisway_controller', '/antisway_recorder']
    seen, code, _ = run_launch(path, {'output_dir': str(tmp_path), 'use_sim_clock': 'true'},
                               names)
    assert seen == set(names)
    assert code == 0
    bags = list(tmp_path.glob('*/metadata.yaml'))
    assert len(bags) == 1, bags
