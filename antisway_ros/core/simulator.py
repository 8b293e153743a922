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
The closed-loop simulator: the nonlinear gantry plant and a controller on its own clock.

The controller runs at ``control_rate_hz`` (default: the sensors' ``rate_hz``); each
sensor takes its readings at its own instants and delivers them after its latency
(:mod:`antisway_ros.core.sensors`).  At each control instant t_k = k / control_rate_hz:
the plant has held the last command up to t_k, taking the readings due meanwhile;
targets due by t_k are given to the controller; the readings delivered by t_k make the
:class:`~antisway_ros.core.sample.Sample` (the latest reading of each measurement); the
controller steps; the plant holds the new command until t_{k+1}.  With the default
sensors (all at the control rate, no latency) a sample holds the readings taken at
t_k, in the order the simulated-gantry ROS node publishes them, so a ROS run on sim time
reproduces a core run.
"""

from dataclasses import dataclass
import math
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from .errors import ParameterError, TargetRefused
from .law import AntiSwayController
from .metrics import compute_metrics, Metrics, RunSeries, stack
from .plant import GantryPlant, PlantConfig
from .sample import Reading, Sample
from .sensors import EDGE_S, SensorReading

__all__ = ['RunRecord', 'run_closed_loop', 'run_scenario']


@dataclass
class RunRecord:
    """
    Result of a simulated run: the series, its metrics and what the plant counted.

    ``readings_delivered`` counts the sensor readings that reached the controller, per
    measurement.
    """

    series: RunSeries
    metrics: Metrics
    rejected_commands: int
    readings_delivered: Dict[str, int]


class _FloatReading(Reading):
    """
    A reading that ``float()`` turns into its value.

    For the consumers of the simulator's samples written when a controller got
    Measurements (bench/compute.py's bag writer does ``float(sample.<field>)``); to go
    once they read ``.value``.
    """

    def __float__(self) -> float:
        return float(self.value)


class _Mailbox:
    """The readings on their way to the controller, and the latest delivered of each."""

    def __init__(self):
        self._in_flight: List[SensorReading] = []
        self.latest: Dict[str, Reading] = {}
        self.delivered: Dict[str, int] = {}

    def post(self, readings: Sequence[SensorReading]) -> None:
        self._in_flight += readings

    def deliver(self, t: float) -> Sample:
        """Return the sample at control time ``t`` (s): the latest delivered readings."""
        due = [r for r in self._in_flight if r.delivered_s <= t + EDGE_S]
        if due:
            self._in_flight = [r for r in self._in_flight if r.delivered_s > t + EDGE_S]
            # In delivery order; a reading delivered with another is newer if taken later.
            for r in sorted(due, key=lambda r: (r.delivered_s, r.taken_s)):
                self.latest[r.measurement] = _FloatReading(r.reading.value, r.reading.stamp_s)
                self.delivered[r.measurement] = self.delivered.get(r.measurement, 0) + 1
        return Sample(**self.latest)


def run_closed_loop(plant_config: PlantConfig, controller,
                    targets: Sequence[Tuple[float, float]], duration_s: float,
                    seed: Optional[int] = 0, *, v_max_mps: float,
                    control_rate_hz: Optional[float] = None,
                    position_tolerance_m: float = 0.01,
                    sway_tolerance_m: float = 0.02,
                    on_sample: Optional[Callable] = None) -> RunRecord:
    """
    Run a controller against the plant for ``duration_s`` seconds.

    ``controller`` has ``set_target(position_m, t)`` and ``step(sample, t)`` taking a
    :class:`~antisway_ros.core.sample.Sample` and returning an object with
    ``velocity_command_mps`` and ``mode`` (the law, or an input shaper of
    :mod:`antisway_ros.core.shapers`).  ``targets`` are (time s, position m).
    ``control_rate_hz`` None is the sensors' ``rate_hz``.  ``on_sample(t, state,
    output)`` is called every control instant.
    """
    rate = plant_config.sensors.rate_hz if control_rate_hz is None else control_rate_hz
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise ParameterError(f'control_rate_hz must be finite and > 0 Hz, got {rate!r}')
    plant = GantryPlant(plant_config, seed=seed)
    period = 1.0 / rate
    pending = sorted(targets)
    n = int(math.floor(duration_s / period + 1e-9)) + 1
    rows = []
    target = math.nan
    mailbox = _Mailbox()
    command = plant.state.command_mps
    for k in range(n):
        t = k * period
        mailbox.post(plant.run_to(command, t))
        while pending and pending[0][0] <= t + 1e-12:
            position = pending.pop(0)[1]
            try:
                controller.set_target(position, t)
            except TargetRefused:
                continue        # as an operator's HMI would: the crane keeps its target
            target = position
        state = plant.state
        out = controller.step(mailbox.deliver(t), t)
        command = out.velocity_command_mps
        rows.append({
            't': t, 'trolley_position_m': state.trolley_position_m,
            'trolley_velocity_mps': state.trolley_velocity_mps,
            'sway_angle_rad': state.sway_angle_rad, 'sway_rate_radps': state.sway_rate_radps,
            'cable_length_m': state.cable_length_m, 'cable_rate_mps': state.cable_rate_mps,
            'rigging_angle_rad': state.rigging_angle_rad,
            'rigging_rate_radps': state.rigging_rate_radps,
            'command_mps': command, 'mode': getattr(out.mode, 'value', out.mode),
            'target_position_m': target,
            'psi': getattr(out, 'psi', math.nan), 'phi': getattr(out, 'phi', math.nan),
            'switch_line_phi': getattr(out, 'switch_line_phi', math.nan),
            'braking_point_m': getattr(out, 'braking_point_m', math.nan)})
        if on_sample is not None:
            on_sample(t, state, out)
    rigging = plant_config.rigging
    series = stack(rows, plant_config.g_mps2, v_max_mps,
                   rigging_length_m=0.0 if rigging is None else rigging.length_m,
                   rigging_mass_ratio=math.nan if rigging is None else rigging.mass_ratio)
    return RunRecord(series, compute_metrics(series, position_tolerance_m, sway_tolerance_m),
                     plant.rejected_commands, dict(mailbox.delivered))


def run_scenario(scenario, controller=None) -> RunRecord:
    """Run a :class:`antisway_ros.core.scenario.Scenario` (with the law by default)."""
    if controller is None:
        controller = AntiSwayController(scenario.controller)
    return run_closed_loop(scenario.plant, controller, scenario.targets, scenario.duration_s,
                           scenario.seed, v_max_mps=scenario.controller.v_max_mps,
                           control_rate_hz=scenario.control_rate_hz,
                           position_tolerance_m=scenario.position_tolerance_m,
                           sway_tolerance_m=scenario.sway_tolerance_m)
