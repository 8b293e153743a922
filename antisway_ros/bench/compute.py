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
Computational figures: law step time, simulator speed, bag throughput (no ROS here).

* **Law step** — the targets and sensor samples a law received in a real run of the
  reference move are replayed into a fresh law, each ``step()`` timed on its own with
  ``time.perf_counter_ns``; the garbage collector stays on, as in a real node.
* **Simulator** — simulated seconds per wall second of ``run_scenario`` (plant + law)
  and of the plant alone driven by the run's recorded commands.
* **Bags** — the reference run as a bag (the four measurements, command, controller
  state, mode, target and true state per sample): CDR serialisation, writing with
  :class:`~antisway_ros.bag.writer.BagWriter`, reading back with
  :func:`~antisway_ros.bag.reader.read_bag`, and the analysis of the ``analyze`` command
  (:func:`~antisway_ros.cli.analyze.analyze_bag`: read, rebuild the run, metrics), each
  as messages per second.
"""

import math
from pathlib import Path
import statistics
import tempfile
import time
from typing import Dict, List, Sequence

import numpy as np

from .alternatives import method, RecordingController, replay_step_times
from .common import finite_or_none, percentile_summary
from ..core.plant import GantryPlant
from ..core.scenario import Scenario
from ..core.simulator import run_closed_loop, run_scenario
from ..decisions import RECORD_FIELDS, state_record

__all__ = ['time_law_steps', 'simulator_speed', 'bag_throughput']


def time_law_steps(events: Sequence[tuple], scenario: Scenario, key: str,
                   replays: int) -> dict:
    """
    Replay a run's recorded law inputs into fresh laws; return the step-time statistics.

    ``events`` are RecordingController events; ``key`` is the method (its law
    configuration).  Wall times in microseconds, pooled over ``replays`` replays, and
    per mode the law was in after the step.
    """
    times, modes = replay_step_times(
        events, lambda: method(key).build(scenario.controller), replays)
    per_step = [float(v) for v in times.ravel()]
    per_mode: Dict[str, List[float]] = {}
    for row in times:
        for mode, elapsed in zip(modes, row):
            per_mode.setdefault(mode, []).append(float(elapsed))
    return {
        'method': key, 'replays': replays, 'steps_per_replay': len(per_step) // max(replays, 1),
        'step_us': percentile_summary(per_step),
        'by_mode_us': {mode: {'count': len(v), 'median': statistics.median(v),
                              'p99': float(np.percentile(v, 99))}
                       for mode, v in sorted(per_mode.items())},
    }


def simulator_speed(scenario: Scenario, repeats: int) -> dict:
    """Return simulated seconds per wall second of the closed loop and of the plant alone."""
    closed, plant_only = [], []
    commands = None
    for _ in range(repeats):
        law = method('law_exact').build(scenario.controller)
        start = time.perf_counter()
        record = run_scenario(scenario, law)
        closed.append(time.perf_counter() - start)
        commands = record.series.command_mps
    period = 1.0 / scenario.plant.sensors.rate_hz
    for _ in range(repeats):
        plant = GantryPlant(scenario.plant, seed=scenario.seed)
        start = time.perf_counter()
        for command in commands[:-1]:
            plant.measure()
            plant.advance(float(command), period)
        plant_only.append(time.perf_counter() - start)
    simulated = (len(commands) - 1) * period
    return {
        'scenario': scenario.name, 'simulated_s': simulated, 'repeats': repeats,
        'rate_hz': scenario.plant.sensors.rate_hz,
        'integration_step_s': scenario.plant.integration_step_s,
        'closed_loop_wall_s': closed,
        'closed_loop_real_time_factor': simulated / statistics.median(closed),
        'plant_only_wall_s': plant_only,
        'plant_only_real_time_factor': simulated / statistics.median(plant_only),
    }


def _bag_messages(scenario: Scenario) -> tuple:
    """Run the reference move once; return ([(topic spec, message), ...], metrics)."""
    from ..bag.writer import TYPESTORE
    from .. import interfaces as itf

    types = TYPESTORE.types
    f64 = types['std_msgs/msg/Float64']
    header, stamp = types['std_msgs/msg/Header'], types['builtin_interfaces/msg/Time']
    joint_state = types['sensor_msgs/msg/JointState']
    array, layout = types['std_msgs/msg/Float64MultiArray'], types['std_msgs/msg/MultiArrayLayout']
    dimension = types['std_msgs/msg/MultiArrayDimension']
    string = types['std_msgs/msg/String']
    recorder = RecordingController(method('law_exact').build(scenario.controller))
    rows = []

    def on_sample(t, state, out):
        rows.append((t, state, out))

    record = run_closed_loop(scenario.plant, recorder, scenario.targets, scenario.duration_s,
                             scenario.seed, v_max_mps=scenario.controller.v_max_mps,
                             position_tolerance_m=scenario.position_tolerance_m,
                             sway_tolerance_m=scenario.sway_tolerance_m, on_sample=on_sample)
    samples = [p for kind, _, p in recorder.events if kind == 'step']
    targets = [(t, p) for kind, t, p in recorder.events if kind == 'target']
    dim = [dimension(label=','.join(RECORD_FIELDS), size=len(RECORD_FIELDS),
                     stride=len(RECORD_FIELDS))]
    messages = []
    mode = None
    for (t, state, out), sample in zip(rows, samples):
        t_ns = int(round(t * 1e9))
        while targets and targets[0][0] <= t + 1e-12:
            messages.append((t_ns, itf.TARGET_POSITION, f64(data=float(targets.pop(0)[1]))))
        sec, nsec = divmod(t_ns, 1_000_000_000)
        messages.append((t_ns, itf.TRUE_STATE, joint_state(
            header=header(stamp=stamp(sec=sec, nanosec=nsec), frame_id=''),
            name=['trolley', 'hoist', 'sway'],
            position=np.array([state.trolley_position_m, state.cable_length_m,
                               state.sway_angle_rad]),
            velocity=np.array([state.trolley_velocity_mps, state.cable_rate_mps,
                               state.sway_rate_radps]),
            effort=np.array([], dtype=float))))
        for topic, value in zip(itf.MEASUREMENT_TOPICS,
                                (sample.sway_angle_rad, sample.trolley_velocity_mps,
                                 sample.trolley_position_m, sample.cable_length_m)):
            messages.append((t_ns + 1000, topic, f64(data=float(value))))
        # The command answers the sample: received after it, before the next one.
        messages.append((t_ns + 2000, itf.VELOCITY_COMMAND,
                         f64(data=float(out.velocity_command_mps))))
        # Its record: made on the sample completed at t_ns + 1000, published with it.
        messages.append((t_ns + 2000, itf.CONTROLLER_STATE, array(
            layout=layout(dim=dim, data_offset=0),
            data=np.array(state_record(out, t_ns + 1000, t_ns + 2000), dtype=float))))
        if out.mode.value != mode:
            mode = out.mode.value
            messages.append((t_ns + 2000, itf.CONTROLLER_MODE, string(data=mode)))
    return messages, record.metrics


def _same(a: dict, b: dict) -> bool:
    """Tell whether two metrics dicts are equal, NaN equal to NaN."""
    return a.keys() == b.keys() and all(
        a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
        for k in a)


def bag_throughput(scenario: Scenario) -> dict:
    """Return messages per second of serialising, writing, reading and analysing a run's bag."""
    from ..bag.reader import read_bag, resolve_topic
    from ..bag.writer import BagWriter, TYPESTORE
    from ..cli.analyze import ANALYSIS_TOPICS, analyze_bag

    messages, core_metrics = _bag_messages(scenario)
    start = time.perf_counter()
    serialized = [(t, spec, TYPESTORE.serialize_cdr(msg, spec.type))
                  for t, spec, msg in messages]
    serialize_s = time.perf_counter() - start
    specs = list({spec.name: spec for _, spec, _ in messages}.values())
    with tempfile.TemporaryDirectory(prefix='antisway_bench_') as tmp:
        path = Path(tmp) / 'reference_run'
        start = time.perf_counter()
        with BagWriter(path, custom_data={'scenario': scenario.name}) as writer:
            handles = {spec.name: writer.add_topic(resolve_topic(spec.name), spec.type, spec.qos)
                       for spec in specs}
            for t, spec, data in serialized:
                writer.write(handles[spec.name], data, t)
        write_s = time.perf_counter() - start
        size = sum(f.stat().st_size for f in path.iterdir())
        start = time.perf_counter()
        bag = read_bag(path, specs)
        read_s = time.perf_counter() - start
        read_count = sum(len(v) for v in bag.messages.values())
        start = time.perf_counter()
        metrics = analyze_bag(path, v_max_mps=scenario.controller.v_max_mps,
                              g_mps2=scenario.plant.g_mps2,
                              position_tolerance_m=scenario.position_tolerance_m,
                              sway_tolerance_m=scenario.sway_tolerance_m).metrics
        analysis_s = time.perf_counter() - start
        names = {spec.name for spec in ANALYSIS_TOPICS}
        analysis_count = sum(len(v) for k, v in bag.messages.items() if k in names)
    n = len(serialized)
    return {
        'messages': n, 'topics': [s.name for s in specs], 'bag_bytes': size,
        'serialize_msgs_per_s': n / serialize_s,
        'write_msgs_per_s': n / write_s, 'write_s': write_s,
        'read_msgs_per_s': read_count / read_s, 'read_s': read_s,
        'analysis_msgs_per_s': analysis_count / analysis_s, 'analysis_s': analysis_s,
        'analysis_messages': analysis_count,
        'analysis_matches_core': _same(metrics.as_dict(), core_metrics.as_dict()),
        'transfer_time_from_bag_s': finite_or_none(metrics.transfer_time_s),
        'transfer_time_core_s': finite_or_none(core_metrics.transfer_time_s),
    }
