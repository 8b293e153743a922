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
ROS figures: controller-node latency and the speed of a lockstep run on sim time.

The simulated gantry (lockstep, publishing ``/clock``) and the controller node (on sim
time) run the reference scenario, either in one process with one
``SingleThreadedExecutor`` or in two processes talking over DDS.  Two intervals are
taken per sample with ``time.monotonic_ns`` (CLOCK_MONOTONIC):

* **in-node latency** — inside the controller: from the start of the callback of the
  reading that completes a sample to the return of the velocity command's ``publish``;
* **loop latency** — inside the simulator: from the start of a sample's publication
  (``/clock`` and the four readings) to the start of the callback of the command that
  answers it (DDS both ways, the executor, four callbacks and the law).

Both nodes are the project's, subclassed here only to take the time stamps.  The run
speed is simulated time over wall time between the first and the last answered sample.
A sample the controller missed (lost before discovery completed) is advanced by the
simulator's lockstep timeout and left out.
"""

import argparse
import json
import math
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time
from typing import List, Optional

import numpy as np

__all__ = ['ros_unavailable', 'run_ros_benchmarks']

#: Wall time the simulator waits for a command before advancing without one, s.
LOCKSTEP_TIMEOUT_S = 1.0
#: Longest wall time of one ROS run before it is abandoned, s.
RUN_DEADLINE_S = 300.0
#: The child stops when no reading has come for this long (wall), s.
CHILD_IDLE_S = 3.0
#: Wall time given to DDS endpoint matching before the first sample, s.
DISCOVERY_SETTLE_S = 0.5


def ros_unavailable() -> Optional[str]:
    """Return why the ROS figures cannot be taken, or None if they can."""
    try:
        import rclpy  # noqa: F401
        from ..nodes import controller, sim_gantry  # noqa: F401
    except ImportError as err:  # no ROS installation, or the nodes are not there
        return f'cannot import the ROS nodes ({err})'
    return None


def _stats_us(values_ns: List[int]) -> dict:
    arr = np.asarray(values_ns, dtype=float) * 1e-3
    if not arr.size:
        return {'count': 0}
    return {'count': int(arr.size), 'median': float(np.median(arr)),
            'p99': float(np.percentile(arr, 99)), 'max': float(np.max(arr)),
            'min': float(np.min(arr))}


def _node_classes():
    """Return the timed subclasses of the controller and simulated-gantry nodes."""
    from ..nodes.controller import ControllerNode
    from ..nodes.sim_gantry import SimGantryNode

    class _TimedPublisher:
        """Publish, then note the time since the reading that triggered the step."""

        def __init__(self, publisher, node):
            self._publisher, self._node = publisher, node

        def __getattr__(self, name):
            return getattr(self._publisher, name)

        def publish(self, msg) -> None:
            self._publisher.publish(msg)
            node = self._node
            if node.arrival_ns is not None:
                node.latency_ns.append(time.monotonic_ns() - node.arrival_ns)
                node.arrival_ns = None

    class TimedControllerNode(ControllerNode):
        """The controller node, noting reading arrival and command publication times."""

        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.latency_ns: List[int] = []
            self.arrival_ns: Optional[int] = None
            self._output.publisher = _TimedPublisher(self._output.publisher, self)

        def _on_reading(self) -> None:
            # The last reading before a publication is the one that completed the tick.
            self.arrival_ns = time.monotonic_ns()
            super()._on_reading()

    class TimedSimGantryNode(SimGantryNode):
        """The simulated gantry, noting sample publication and command arrival times."""

        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.loop_ns: List[int] = []
            self.answered_ns: List[int] = []
            self._sample_ns: Optional[int] = None

        def _publish_sample(self) -> None:
            self._sample_ns = time.monotonic_ns()
            super()._publish_sample()

        def _on_command(self, msg) -> None:
            now = time.monotonic_ns()
            if self._sample_ns is not None:
                self.loop_ns.append(now - self._sample_ns)
                self.answered_ns.append(now)
                self._sample_ns = None
            super()._on_command(msg)

    return TimedControllerNode, TimedSimGantryNode


def _controller_overrides(scenario_path: str) -> list:
    """Return the controller node's parameter overrides for a scenario, on sim time."""
    from rclpy.parameter import Parameter

    from ..core.config import CONTROLLER_PARAMETERS
    from ..core.scenario import Scenario

    scenario = Scenario.load(scenario_path)
    config = scenario.controller.as_dict()
    defaults = {s.name: s.default for s in CONTROLLER_PARAMETERS}
    return [Parameter('use_sim_time', value=True), Parameter('autostart', value=True),
            Parameter('control_rate_hz', value=float(scenario.plant.sensors.rate_hz))] + [
        Parameter(name, value=value) for name, value in config.items()
        if value != defaults[name]]


def _sim_overrides(scenario_path: str) -> list:
    from rclpy.parameter import Parameter
    return [Parameter('scenario', value=str(scenario_path)),
            Parameter('use_sim_clock', value=True), Parameter('lockstep', value=True),
            Parameter('lockstep_timeout_s', value=LOCKSTEP_TIMEOUT_S)]


def _target_node(ctx, position_m: float):
    """Return a node that publishes the target once the controller listens (volatile)."""
    from rclpy.node import Node
    from std_msgs.msg import Float64

    from .. import interfaces
    from ..nodes.ros_common import publish_when_matched, qos_profile

    node = Node('bench_target', context=ctx)
    publisher = node.create_publisher(Float64, interfaces.TARGET_POSITION.name,
                                      qos_profile(interfaces.TARGET_POSITION.qos))
    publish_when_matched(node, publisher, Float64(data=float(position_m)))
    return node


def _speed(sim, period_s: float) -> dict:
    answered = sim.answered_ns
    if len(answered) < 2:
        return {'real_time_factor': math.nan, 'answered_samples': len(answered)}
    wall = (answered[-1] - answered[0]) * 1e-9
    simulated = (len(answered) - 1) * period_s
    return {'real_time_factor': simulated / wall, 'answered_samples': len(answered),
            'samples_published': sim.samples_published, 'wall_s': wall,
            'simulated_s': simulated}


def _in_process(scenario_path: str, target_m: float, samples: int,
                record: bool = False) -> dict:
    """Run controller + gantry in one executor (with the recorder if ``record``)."""
    import tempfile

    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    controller_cls, sim_cls = _node_classes()
    ctx = Context()
    rclpy.init(context=ctx)
    nodes = []
    try:
        executor = SingleThreadedExecutor(context=ctx)
        controller = controller_cls(context=ctx,
                                    parameter_overrides=_controller_overrides(scenario_path))
        nodes.append(controller)
        nodes.append(_target_node(ctx, target_m))
        sim = sim_cls(context=ctx, parameter_overrides=_sim_overrides(scenario_path))
        nodes.append(sim)
        if record:
            # The recorder in the control loop's own executor: the worst case for the
            # loop (in a deployment it is a process of its own).
            from ..nodes.recorder import RecorderNode
            out_dir = tempfile.mkdtemp(prefix='antisway_bench_bag_')
            nodes.append(RecorderNode(context=ctx, parameter_overrides=[
                Parameter('use_sim_time', value=True),
                Parameter('output_dir', value=out_dir)]))
        for node in nodes:
            executor.add_node(node)
        deadline = time.monotonic() + RUN_DEADLINE_S
        while sim.samples_published <= samples and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        return {
            'in_node_latency_us': _stats_us(controller.latency_ns),
            'loop_latency_us': _stats_us(sim.loop_ns),
            'speed': _speed(sim, sim.period_s),
            'final_trolley_position_m': sim.plant.state.trolley_position_m,
            'final_mode': controller.mode,
        }
    finally:
        for node in nodes:
            node.destroy_node()
        ctx.try_shutdown()


def _across_processes(scenario_path: str, target_m: float, samples: int) -> dict:
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from .. import interfaces

    _, sim_cls = _node_classes()
    with tempfile.TemporaryDirectory(prefix='antisway_bench_ros_') as tmp:
        out = Path(tmp) / 'controller.json'
        child = subprocess.Popen([sys.executable, '-m', 'antisway_ros.bench.ros_bench',
                                  '--child', str(out), '--steps', str(samples),
                                  '--scenario', str(scenario_path)], env=dict(os.environ))
        ctx = Context()
        rclpy.init(context=ctx)
        nodes = []
        try:
            target = _target_node(ctx, target_m)
            nodes.append(target)
            # Start the samples only once the controller listens to all four sensors.
            names = ['/' + t.name for t in interfaces.MEASUREMENT_TOPICS]
            deadline = time.monotonic() + 60.0
            while (not all(target.count_subscribers(n) for n in names)
                   and child.poll() is None and time.monotonic() < deadline):
                time.sleep(0.05)
            executor = SingleThreadedExecutor(context=ctx)
            executor.add_node(target)
            sim = sim_cls(context=ctx, parameter_overrides=_sim_overrides(scenario_path))
            nodes.append(sim)
            # The first sample goes out on the first spin: wait until the controller's
            # command publisher is known here, then give its side time to match too.
            command = '/' + interfaces.VELOCITY_COMMAND.name
            while (not sim.count_publishers(command) and child.poll() is None
                   and time.monotonic() < deadline):
                time.sleep(0.05)
            time.sleep(DISCOVERY_SETTLE_S)
            executor.add_node(sim)
            deadline = time.monotonic() + RUN_DEADLINE_S
            while (sim.samples_published <= samples and child.poll() is None
                   and time.monotonic() < deadline):
                executor.spin_once(timeout_sec=0.1)
            result = {'loop_latency_us': _stats_us(sim.loop_ns),
                      'speed': _speed(sim, sim.period_s),
                      'final_trolley_position_m': sim.plant.state.trolley_position_m}
        finally:
            for node in nodes:
                node.destroy_node()
            ctx.try_shutdown()
        try:
            child.wait(timeout=CHILD_IDLE_S + 30.0)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
        if out.exists():
            data = json.loads(out.read_text(encoding='utf-8'))
            result['in_node_latency_us'] = _stats_us(data['latency_ns'])
            result['final_mode'] = data['mode']
        else:
            result['in_node_latency_us'] = {'count': 0}
            result['error'] = f'the controller process ended with status {child.returncode}'
        return result


def run_ros_benchmarks(scenario_path: str, samples: int) -> dict:
    """Run the in-process and the two-process lockstep runs; return the JSON section."""
    from ..core.scenario import Scenario

    scenario = Scenario.load(scenario_path)
    target_m = scenario.targets[0][1]
    return {
        'scenario': scenario.name, 'samples': samples,
        'rate_hz': scenario.plant.sensors.rate_hz,
        'ros_domain_id': os.environ.get('ROS_DOMAIN_ID'),
        'rmw_implementation': os.environ.get('RMW_IMPLEMENTATION', 'default (Fast DDS)'),
        'in_process': _in_process(scenario_path, target_m, samples),
        'in_process_recording': _in_process(scenario_path, target_m, samples, record=True),
        'across_processes': _across_processes(scenario_path, target_m, samples),
    }


def _child(out: str, steps: int, scenario_path: str) -> int:
    """Run the timed controller node alone until ``steps`` steps or silence; write its times."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    controller_cls, _ = _node_classes()
    ctx = Context()
    rclpy.init(context=ctx)
    node = controller_cls(context=ctx, parameter_overrides=_controller_overrides(scenario_path))
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    start = last = time.monotonic()
    seen = 0
    try:
        while len(node.latency_ns) < steps and time.monotonic() - start < RUN_DEADLINE_S:
            executor.spin_once(timeout_sec=0.1)
            now = time.monotonic()
            if len(node.latency_ns) != seen:
                seen, last = len(node.latency_ns), now
            elif seen and now - last > CHILD_IDLE_S:
                break
        Path(out).write_text(json.dumps({'latency_ns': node.latency_ns, 'mode': node.mode}),
                             encoding='utf-8')
    finally:
        node.destroy_node()
        ctx.try_shutdown()
    return 0


def main(argv=None) -> int:
    """Entry point of the controller process of the two-process run (internal)."""
    parser = argparse.ArgumentParser(prog='antisway_ros.bench.ros_bench')
    parser.add_argument('--child', required=True, metavar='OUT')
    parser.add_argument('--steps', type=int, required=True)
    parser.add_argument('--scenario', required=True)
    args = parser.parse_args(argv)
    return _child(args.child, args.steps, args.scenario)


if __name__ == '__main__':
    sys.exit(main())
