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
One-process demo: controller, simulated gantry and recorder in one executor, on sim time.

``ros2 run antisway_ros demo [--scenario FILE] [--no-record] [--bag-name NAME] [--json]``

The simulated gantry runs in lockstep with the controller, so the run is the core
simulator's run (same plant, seed and sample timing) carried over ROS topics; a sensor
dropout of the scenario is the exception, see :mod:`antisway_ros.nodes.sim_gantry`.
An operator node sends the scenario's targets at their sample and keeps the true state
and the controller state of every sample; the run ends once the controller reports
settled after the last target (plus ``--hold`` seconds, to see the residual sway) or
at the scenario's duration.  The summary uses :func:`antisway_ros.core.metrics.
compute_metrics` on the kept series.  Unless ``--no-record`` is given the recorder node
writes every topic into a bag under ``--output-dir`` (``bags/``), stamped with sim
time; the summary ends with the bag's path and the ``analyze`` command for it.

Ctrl-C and SIGTERM end the run between two executor turns: the gantry stops, the
recorder takes in what is on its way and closes the bag, and ``demo`` exits with
128 + the signal number, saying where the bag is.  More signals while it winds down
change nothing.
"""

import argparse
import bisect
from dataclasses import dataclass, replace
import importlib.util
import json
import math
from pathlib import Path
import signal
import sys
import time
from typing import Callable, List, Optional

import numpy as np
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray

from .. import interfaces
from ..bag.writer import COMPRESSIONS
from ..core.errors import AntiswayError, BagError
from ..core.law import Mode
from ..core.metrics import compute_metrics, Metrics, RunSeries
from ..core.scenario import Scenario
from ..decisions import Decisions, run_series_from
from ..nodes.controller import ControllerNode
from ..nodes.ros_common import init_error, publish_when_matched, qos_profile
from ..nodes.sim_gantry import SimGantryNode

__all__ = ['RunObserver', 'InProcessRun', 'RunInterrupted', 'run_in_process',
           'default_scenario_path', 'main']

SCENARIO_NAME = 'nominal_20m.yaml'
#: Lockstep timeout, s of wall time: in one process the controller always answers, so
#: this only guards against a stalled executor.
LOCKSTEP_TIMEOUT_S = 30.0
#: Draining the executor after the gantry stopped: spins of at most DRAIN_SPIN_S (wall
#: s) until DRAIN_IDLE_SPINS in a row brought the recorder no message.
DRAIN_SPIN_S = 0.01
DRAIN_IDLE_SPINS = 10


def default_scenario_path() -> Path:
    """Return config/scenarios/nominal_20m.yaml of the installed package, else of the tree."""
    try:
        from ament_index_python.packages import get_package_share_directory
        shared = Path(get_package_share_directory('antisway_ros'))
        candidate = shared / 'config' / 'scenarios' / SCENARIO_NAME
        if candidate.exists():
            return candidate
    except (ImportError, LookupError, OSError, ValueError):
        pass
    return Path(__file__).resolve().parents[2] / 'config' / 'scenarios' / SCENARIO_NAME


class RunObserver(Node):
    """
    The operator and the observer of an in-process run (node ``antisway_demo``).

    Sends each target of the scenario so that the controller has it before stepping
    the first sample at or after its time (the core simulator's rule), and keeps the
    true state of every sample and the controller's decision records, which say which
    sample each decision was made on (:mod:`antisway_ros.decisions`): a sample the
    controller did not decide on (a sensor dropout left it incomplete) holds the last
    decision before it, as the drive does.
    """

    def __init__(self, scenario: Scenario, **kwargs):
        super().__init__('antisway_demo', **kwargs)
        self.period_s = 1.0 / scenario.plant.sensors.rate_hz
        self._pending = sorted(scenario.targets)
        self.states: List[JointState] = []
        self.targets_by_sample: List[tuple] = []    # (first sample, position m)
        self._records: List[Float64MultiArray] = []
        self._record_stamps: List[int] = []         # sample stamp of each record, ns
        self._record_modes: List[str] = []
        self._state_stamps: List[int] = []          # header stamp of each true state, ns
        self._target_pub = self.create_publisher(
            Float64, interfaces.TARGET_POSITION.name, qos_profile(interfaces.TARGET_POSITION.qos))
        self.create_subscription(JointState, interfaces.TRUE_STATE.name, self._on_true_state,
                                 qos_profile(interfaces.TRUE_STATE.qos))
        self.create_subscription(Float64MultiArray, interfaces.CONTROLLER_STATE.name,
                                 self._on_record, qos_profile(interfaces.CONTROLLER_STATE.qos))
        self._send_targets_due(0)

    @property
    def targets_pending(self) -> bool:
        """Return True while some target of the scenario has not been sent."""
        return bool(self._pending)

    @property
    def samples_done(self) -> int:
        """
        Return the number of leading samples whose true state and decision are known.

        Decisions come in the order of their samples, so every sample stamped at or
        before the newest decision's sample has all it will get.
        """
        if not self._record_stamps:
            return 0
        return bisect.bisect_right(self._state_stamps, self._record_stamps[-1])

    def _send_targets_due(self, sample: int) -> None:
        t = sample * self.period_s
        while self._pending and self._pending[0][0] <= t + 1e-12:
            position = self._pending.pop(0)[1]
            self.targets_by_sample.append((sample, position))
            if sample == 0:
                # Sent before the controller is matched: the target topic is volatile.
                publish_when_matched(self, self._target_pub, Float64(data=float(position)))
            else:
                self._target_pub.publish(Float64(data=float(position)))

    def _on_true_state(self, msg: JointState) -> None:
        self.states.append(msg)
        self._state_stamps.append(msg.header.stamp.sec * 1_000_000_000
                                  + msg.header.stamp.nanosec)
        # Sample k is out and the controller is stepping it: a target due at sample
        # k + 1 sent now is taken before that sample is stepped.
        self._send_targets_due(len(self.states))

    def _on_record(self, msg: Float64MultiArray) -> None:
        decision = Decisions.from_messages([msg], where='antisway/state')
        self._records.append(msg)
        self._record_stamps.append(int(decision.stamp_ns[0]))
        self._record_modes.append(str(decision.modes[0]))

    def mode_at(self, sample: int) -> str:
        """Return the controller's mode after ``sample`` ('' before its first decision)."""
        # The last decision made on this sample or before: stamped before the next one.
        if sample + 1 < len(self._state_stamps):
            held = bisect.bisect_left(self._record_stamps, self._state_stamps[sample + 1]) - 1
        else:
            held = len(self._record_stamps) - 1
        return self._record_modes[held] if held >= 0 else ''

    def series(self, samples: int, g_mps2: float, v_max_mps: float) -> RunSeries:
        """
        Return the first ``samples`` samples as a RunSeries (true state + decisions).

        The target is the one sent, from its sample on, as the core simulator has it.
        """
        series = run_series_from(self.states[:samples],
                                 Decisions.from_messages(self._records, where='antisway/state'),
                                 v_max_mps=v_max_mps, g_mps2=g_mps2)
        target = np.full(samples, math.nan)
        for first, position in self.targets_by_sample:
            target[first:] = position
        return replace(series, target_position_m=target)


@dataclass
class InProcessRun:
    """Result of :func:`run_in_process`."""

    scenario: Scenario
    series: RunSeries
    metrics: Metrics
    settled: bool
    bag_path: Optional[Path] = None


class RunInterrupted(Exception):
    """A run ended early on request; its bag (if recorded) is closed."""

    def __init__(self, bag_path: Optional[Path], samples: int):
        super().__init__(f'run interrupted after {samples} samples')
        self.bag_path = bag_path
        self.samples = samples


def recorder_available() -> bool:
    """Return True if the recorder node module is installed."""
    return importlib.util.find_spec('antisway_ros.nodes.recorder') is not None


def _drain(executor, nodes, idle_spins: int = DRAIN_IDLE_SPINS) -> None:
    """Spin until ``idle_spins`` spins in a row change no node's message count."""
    counts, idle = None, 0
    while idle < idle_spins:
        executor.spin_once(timeout_sec=DRAIN_SPIN_S)
        now = [node.message_count for node in nodes]
        idle = idle + 1 if now == counts else 0
        counts = now


def run_in_process(scenario_path, *, context: Context, until_settled: bool = True,
                   hold_s: float = 2.0, record: bool = False, output_dir: str = 'bags',
                   bag_name: str = '', compression: str = 'none',
                   marker_every: Optional[int] = None,
                   lockstep_timeout_s: float = LOCKSTEP_TIMEOUT_S,
                   wall_limit_s: Optional[float] = None,
                   stop_requested: Callable[[], bool] = lambda: False) -> InProcessRun:
    """
    Run a scenario with the controller and sim_gantry nodes in one executor.

    ``context`` must be initialised.  With ``until_settled`` the run ends ``hold_s``
    after the controller settles on the last target, else it runs for the scenario's
    duration, the exact sample count of
    :func:`antisway_ros.core.simulator.run_scenario`.  ``record`` adds the recorder node
    (``antisway_ros.nodes.recorder``) on sim time, writing a bag ``bag_name`` (empty:
    ``<YYYYmmdd-HHMMSS>_<scenario>``) under ``output_dir`` with the MCAP chunk
    ``compression`` (``bag.writer.COMPRESSIONS``); the gantry stops first and
    the recorder takes in everything still on its way, so the bag holds the samples of
    the returned series (in a full-duration run possibly one more).  ``marker_every``
    overrides the gantry's marker rate.  ``wall_limit_s`` is a safety net for tests:
    TimeoutError if the run takes longer in wall time.  ``stop_requested()`` is asked
    between executor turns: once it is True the run winds down as at its end (the bag
    closed) and RunInterrupted is raised.  A recording that fails (a full disk) ends
    the run too, with BagError saying what the bag kept.
    """
    scenario = Scenario.load(str(scenario_path))
    period = 1.0 / scenario.plant.sensors.rate_hz
    samples = int(math.floor(scenario.duration_s / period + 1e-9)) + 1
    executor = SingleThreadedExecutor(context=context)
    sim_time = Parameter('use_sim_time', value=True)
    deadline = math.inf if wall_limit_s is None else time.monotonic() + wall_limit_s
    nodes = []
    interrupted = False
    try:
        controller = ControllerNode(context=context, parameter_overrides=[
            sim_time, Parameter('autostart', value=True),
            Parameter('control_rate_hz', value=float(scenario.plant.sensors.rate_hz))] + [
            Parameter(k, value=v) for k, v in scenario.controller.as_dict().items()])
        observer = RunObserver(scenario, context=context)
        nodes += [controller, observer]
        recorder = None
        if record:
            if not recorder_available():
                raise AntiswayError('recording needs antisway_ros.nodes.recorder, which is '
                                    'not installed (--no-record runs without it)')
            from ..nodes.recorder import RecorderNode
            recorder = RecorderNode(context=context, parameter_overrides=[
                sim_time, Parameter('scenario', value=scenario.name),
                Parameter('output_dir', value=str(output_dir)),
                Parameter('bag_name', value=bag_name),
                Parameter('compression', value=compression)])
            nodes.append(recorder)
        for node in nodes:
            executor.add_node(node)
        # A target due at t = 0 must be in before the first sample is stepped.
        first = observer.targets_by_sample[-1][1] if observer.targets_by_sample else None
        while first is not None and controller.target_position_m != first:
            if stop_requested():
                raise RunInterrupted(recorder.bag_path if recorder else None, 0)
            if time.monotonic() > deadline:
                raise TimeoutError('the controller did not take the first target')
            executor.spin_once(timeout_sec=0.1)
        sim_parameters = [
            Parameter('scenario', value=str(scenario_path)),
            Parameter('use_sim_clock', value=True), Parameter('lockstep', value=True),
            Parameter('lockstep_timeout_s', value=float(lockstep_timeout_s))]
        if marker_every is not None:
            sim_parameters.append(Parameter('marker_every', value=int(marker_every)))
        sim = SimGantryNode(context=context, parameter_overrides=sim_parameters)
        nodes.append(sim)
        executor.add_node(sim)

        settled_at = None
        hold = int(round(hold_s / period))
        while True:
            done = observer.samples_done
            if done >= samples:
                break
            if stop_requested():
                interrupted = True
                break
            if recorder is not None and recorder.failure is not None:
                break  # the bag is closed with what was on disk: nothing more to record
            if until_settled and done and not observer.targets_pending:
                if settled_at is None and observer.mode_at(done - 1) == Mode.SETTLED.value:
                    settled_at = done
                if settled_at is not None and done >= settled_at + hold:
                    break
            if time.monotonic() > deadline:
                raise TimeoutError(f'in-process run of {scenario.name} still at sample '
                                   f'{done} of {samples} after {wall_limit_s:g} s wall time')
            executor.spin_once(timeout_sec=1.0)
        # No sample after this one; the answers to the samples out are still taken in.
        executor.remove_node(sim)
        nodes.remove(sim)
        sim.destroy_node()
        if recorder is not None:
            _drain(executor, [recorder])
        done = observer.samples_done if until_settled else min(observer.samples_done, samples)
        bag_path = recorder.bag_path if recorder is not None else None
        if not interrupted:
            series = observer.series(done, scenario.plant.g_mps2,
                                     scenario.controller.v_max_mps)
    finally:
        executor.shutdown()
        for node in reversed(nodes):
            node.destroy_node()
    if interrupted:
        raise RunInterrupted(bag_path, done)
    if recorder is not None and recorder.failure is not None:
        raise BagError(f'recording failed: {recorder.failure}')
    metrics = compute_metrics(series, scenario.position_tolerance_m, scenario.sway_tolerance_m)
    return InProcessRun(scenario, series, metrics, settled_at is not None, bag_path)


def summary_text(run: InProcessRun) -> str:
    """Return the human-readable summary of a run."""
    m = run.metrics
    lines = [
        f'scenario {run.scenario.name}: {m.distance_m:g} m move, '
        f'{len(run.series.t)} samples ({run.series.t[-1]:.2f} s sim time)',
        f'  transfer time    {m.transfer_time_s:8.3f} s   (three-phase time D/Vmax + '
        f'2.0215 tau0 = {m.three_phase_time_s:.3f} s, ZV shaper {m.zv_time_s:.3f} s)',
        f'  start phase      {m.start_phase_s:8.3f} s',
        f'  cruise phase     {m.cruise_phase_s:8.3f} s',
        f'  braking phase    {m.braking_phase_s:8.3f} s',
        f'  max sway         {m.max_sway_m:8.4f} m',
        f'  residual sway    {m.residual_sway_m:8.4f} m',
        f'  position error   {m.position_error_m:8.4f} m',
        f'  switches         {m.switch_count:8d}',
        f'  settled          {"yes" if m.settled else "no"}',
    ]
    if run.bag_path is not None:
        lines += [f'  bag              {run.bag_path}', analyze_hint(run.bag_path)]
    return '\n'.join(lines)


def analyze_hint(bag_path) -> str:
    """Return the line telling how to analyse a recorded bag."""
    return (f'analyse it with: python -m antisway_ros analyze {bag_path}   '
            f'(ROS: ros2 run antisway_ros analyze {bag_path})')


def json_report(run: InProcessRun, scenario_path) -> dict:
    """
    Return the ``--json`` report of a run (strict JSON: NaN as None).

    The metrics at the top level, then ``scenario``, ``scenario_file``, ``samples``,
    ``duration_s`` (sim time of the last sample), ``bag`` (None without recording), the
    settings the metrics need (``v_max_mps``, ``g_mps2``, ``position_tolerance_m``,
    ``sway_tolerance_m``) and ``controller``: the law's parameters the run used.
    """
    report = {k: _json_value(v) for k, v in run.metrics.as_dict().items()}
    scenario = run.scenario
    report.update(
        scenario=scenario.name, scenario_file=str(scenario_path), samples=len(run.series.t),
        duration_s=float(run.series.t[-1]), bag=str(run.bag_path) if run.bag_path else None,
        v_max_mps=scenario.controller.v_max_mps, g_mps2=scenario.plant.g_mps2,
        position_tolerance_m=scenario.position_tolerance_m,
        sway_tolerance_m=scenario.sway_tolerance_m,
        controller={k: 'inf' if v == math.inf else _json_value(v)
                    for k, v in scenario.controller.as_dict().items()})
    return report


def _json_value(value):
    if hasattr(value, 'item'):  # numpy scalar
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f'must be a whole number >= 1, got {text}')
    return value


def _non_negative(text: str) -> float:
    value = float(text)
    if not value >= 0.0 or math.isinf(value):
        raise argparse.ArgumentTypeError(f'must be a finite number >= 0, got {text}')
    return value


def main(args=None) -> int:
    """Run the demo; print the summary (``--json``: the metrics as JSON)."""
    parser = argparse.ArgumentParser(
        prog='demo', description='Controller, simulated gantry and recorder in one process, '
        'on sim time, for one scenario; prints transfer time, phases, sway and position '
        'error, and where the bag of the run is.')
    parser.add_argument('--scenario', type=Path, default=None, metavar='FILE',
                        help=f'scenario YAML file (default: config/scenarios/{SCENARIO_NAME})')
    parser.add_argument('--record', action=argparse.BooleanOptionalAction, default=True,
                        help='record every topic into a bag (default; --no-record: do not)')
    parser.add_argument('--output-dir', default='bags', metavar='DIR',
                        help='folder the bag is created in (default: bags)')
    parser.add_argument('--bag-name', default='', metavar='NAME',
                        help='bag folder name (default: <YYYYmmdd-HHMMSS>_<scenario>); an '
                        'existing bag is never overwritten')
    parser.add_argument('--compression', choices=COMPRESSIONS, default='none',
                        help='MCAP chunk compression of the bag (default: none)')
    parser.add_argument('--marker-every', type=_positive_int, default=None, metavar='N',
                        help="publish the gantry's markers every N-th sample (default: the "
                        "gantry's 5)")
    parser.add_argument('--json', action='store_true', help='print the metrics as JSON')
    parser.add_argument('--hold', type=_non_negative, default=2.0, metavar='S',
                        help='sim seconds to go on after settling (residual sway), default 2')
    parser.add_argument('--full', action='store_true',
                        help="run the scenario's whole duration instead of stopping once "
                        'settled')
    options, ros_args = parser.parse_known_args(sys.argv[1:] if args is None else args)
    scenario_path = options.scenario or default_scenario_path()
    # A stop signal is only noted, and the run loop winds down at its next turn: raised
    # as an exception it could land inside a bag write or the bag's closing.
    signals: List[int] = []
    previous = {signum: signal.signal(signum, lambda signum, _: signals.append(signum))
                for signum in (signal.SIGINT, signal.SIGTERM)}
    context = Context()
    try:
        # rclpy's own start-up error (a params file, a --ros-args flag) in one line.
        error = init_error(['demo'] + ros_args, context=context)
        if error is not None:
            print(error, file=sys.stderr)
            return 2
        run = run_in_process(scenario_path, context=context, until_settled=not options.full,
                             hold_s=options.hold, record=options.record,
                             output_dir=options.output_dir, bag_name=options.bag_name,
                             compression=options.compression,
                             marker_every=options.marker_every,
                             stop_requested=lambda: bool(signals))
    except AntiswayError as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    except RunInterrupted as stopped:
        name = signal.Signals(signals[0]).name
        where = f'; bag {stopped.bag_path} closed' if stopped.bag_path else ''
        print(f'interrupted by {name} after {stopped.samples} samples{where}', file=sys.stderr)
        return 128 + signals[0]
    except (KeyboardInterrupt, ExternalShutdownException):
        print('interrupted', file=sys.stderr)
        return 130
    finally:
        context.try_shutdown()
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    if options.json:
        print(json.dumps(json_report(run, scenario_path), indent=2))
        if run.bag_path is not None:
            print(analyze_hint(run.bag_path), file=sys.stderr)
    else:
        print(summary_text(run))
    return 0
