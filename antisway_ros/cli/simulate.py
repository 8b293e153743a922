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
``simulate --scenario FILE [--json]``: run one scenario in the pure-core simulator.

Needs no running ROS.  Prints the run's metrics (see antisway_ros.core.metrics) as a
table, or with ``--json`` as one JSON object::

    {"scenario": name, "source": file, "controller": {parameters},
     "metrics": {distance_m, transfer_time_s, start_phase_s, cruise_phase_s,
                 braking_phase_s, max_sway_m, residual_sway_m, position_error_m,
                 switch_count, three_phase_time_s, zv_time_s, excess_over_three_phase,
                 settled},
     "rejected_commands": n}

NaN values (for example a run that never settles) are written as null.  Exit status:
0 on success, 2 for a bad scenario file or bad arguments.
"""

import argparse
import json
import math
import sys

from ..core.errors import AntiswayError
from ..core.scenario import Scenario
from ..core.simulator import run_scenario

__all__ = ['main', 'format_metrics', 'json_ready']


def json_ready(value):
    """Return value with NaN/inf floats replaced by None, recursively (strict JSON)."""
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if hasattr(value, 'item'):  # numpy scalar
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def format_metrics(name: str, metrics: dict) -> str:
    """Return a human-readable table of one run's metrics."""
    rows = [
        ('distance', metrics['distance_m'], 'm', '.3f'),
        ('transfer time', metrics['transfer_time_s'], 's', '.2f'),
        ('  three-phase time D/Vmax + 2.0215 tau0', metrics['three_phase_time_s'], 's', '.2f'),
        ('  excess over the three-phase time', 100.0 * metrics['excess_over_three_phase'], '%',
         '.2f'),
        ('start phase', metrics['start_phase_s'], 's', '.2f'),
        ('cruise phase', metrics['cruise_phase_s'], 's', '.2f'),
        ('braking phase', metrics['braking_phase_s'], 's', '.2f'),
        ('max sway during the move', 1000.0 * metrics['max_sway_m'], 'mm', '.1f'),
        ('residual sway after the stop', 1000.0 * metrics['residual_sway_m'], 'mm', '.1f'),
        ('position error', 1000.0 * metrics['position_error_m'], 'mm', '.1f'),
        ('relay switchings', metrics['switch_count'], '', 'd'),
    ]
    lines = [f'{name}: ' + ('settled' if metrics['settled'] else 'DID NOT SETTLE')]
    for label, value, unit, fmt in rows:
        text = 'n/a' if isinstance(value, float) and math.isnan(value) else format(value, fmt)
        lines.append(f'  {label:<30} {text:>10} {unit}')
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Entry point of ``ros2 run antisway_ros simulate``."""
    parser = argparse.ArgumentParser(
        prog='simulate', description='Run a scenario in the closed-loop simulator (no ROS '
        'needed) and print its metrics.')
    parser.add_argument('--scenario', required=True, metavar='FILE',
                        help='scenario YAML file, e.g. config/scenarios/nominal_20m.yaml')
    parser.add_argument('--json', action='store_true', help='print the metrics as JSON')
    args = parser.parse_args(argv)
    try:
        scenario = Scenario.load(args.scenario)
        record = run_scenario(scenario)
    except AntiswayError as e:
        print(f'simulate: {e}', file=sys.stderr)
        return 2
    metrics = record.metrics.as_dict()
    if args.json:
        print(json.dumps(json_ready({
            'scenario': scenario.name, 'source': scenario.source,
            'controller': scenario.controller.as_dict(), 'metrics': metrics,
            'rejected_commands': record.rejected_commands}), indent=2))
    else:
        print(format_metrics(scenario.name, metrics))
    return 0


if __name__ == '__main__':
    sys.exit(main())
