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
The closed-loop simulator: the nonlinear gantry plant and a controller, sample by sample.

At each sample k (period 1 / sensors.rate_hz): targets due by t_k are given to the
controller, the sensors are sampled, the controller steps, and the plant holds the
command for one period.  The simulated-gantry ROS node follows exactly this order, so
a ROS run on sim time reproduces a core run.
"""

from dataclasses import dataclass
import math
from typing import Callable, Optional, Sequence, Tuple

from .law import AntiSwayController
from .metrics import compute_metrics, Metrics, RunSeries, stack
from .plant import GantryPlant, PlantConfig

__all__ = ['RunRecord', 'run_closed_loop', 'run_scenario']


@dataclass
class RunRecord:
    """Result of a simulated run: the series and its metrics."""

    series: RunSeries
    metrics: Metrics
    rejected_commands: int


def run_closed_loop(plant_config: PlantConfig, controller,
                    targets: Sequence[Tuple[float, float]], duration_s: float,
                    seed: Optional[int] = 0, *, v_max_mps: float,
                    position_tolerance_m: float = 0.01,
                    sway_tolerance_m: float = 0.02,
                    on_sample: Optional[Callable] = None) -> RunRecord:
    """
    Run a controller against the plant for ``duration_s`` seconds.

    ``controller`` has ``set_target(position_m, t)`` and ``step(measurements, t)``
    returning an object with ``velocity_command_mps`` and ``mode`` (the law, or an
    input shaper of :mod:`antisway_ros.core.shapers`).  ``targets`` are
    (time s, position m).  ``on_sample(t, state, output)`` is called every sample.
    """
    plant = GantryPlant(plant_config, seed=seed)
    period = 1.0 / plant_config.sensors.rate_hz
    pending = sorted(targets)
    n = int(math.floor(duration_s / period + 1e-9)) + 1
    rows = []
    target = math.nan
    for k in range(n):
        t = k * period
        while pending and pending[0][0] <= t + 1e-12:
            target = pending.pop(0)[1]
            controller.set_target(target, t)
        state = plant.state
        out = controller.step(plant.measure(), t)
        rows.append({
            't': t, 'trolley_position_m': state.trolley_position_m,
            'trolley_velocity_mps': state.trolley_velocity_mps,
            'sway_angle_rad': state.sway_angle_rad, 'sway_rate_radps': state.sway_rate_radps,
            'cable_length_m': state.cable_length_m, 'cable_rate_mps': state.cable_rate_mps,
            'command_mps': out.velocity_command_mps, 'mode': getattr(out.mode, 'value', out.mode),
            'target_position_m': target,
            'psi': getattr(out, 'psi', math.nan), 'phi': getattr(out, 'phi', math.nan),
            'switch_line_phi': getattr(out, 'switch_line_phi', math.nan),
            'braking_point_m': getattr(out, 'braking_point_m', math.nan)})
        if on_sample is not None:
            on_sample(t, state, out)
        if k < n - 1:
            plant.advance(out.velocity_command_mps, period)
    series = stack(rows, plant_config.g_mps2, v_max_mps)
    return RunRecord(series, compute_metrics(series, position_tolerance_m, sway_tolerance_m),
                     plant.rejected_commands)


def run_scenario(scenario, controller=None) -> RunRecord:
    """Run a :class:`antisway_ros.core.scenario.Scenario` (with the law by default)."""
    if controller is None:
        controller = AntiSwayController(scenario.controller)
    return run_closed_loop(scenario.plant, controller, scenario.targets, scenario.duration_s,
                           scenario.seed, v_max_mps=scenario.controller.v_max_mps,
                           position_tolerance_m=scenario.position_tolerance_m,
                           sway_tolerance_m=scenario.sway_tolerance_m)
