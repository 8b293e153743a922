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
The README's reference tables (topics, parameters), generated from the code's tables.

``python -m antisway_ros.docs_tables`` prints them; test_readme.py checks that the
README holds exactly these, so the documentation cannot drift from the code.
"""

import math

from . import interfaces

__all__ = ['topics_table', 'parameter_table', 'all_tables']


def _qos(q: interfaces.QosSpec) -> str:
    words = ['reliable' if q.reliable else 'best effort']
    if q.transient_local:
        words.append('transient local')
    words.append(f'depth {q.depth}')
    return ', '.join(words)


def topics_table() -> str:
    """Return the markdown table of every topic: name, type, unit and sign, QoS."""
    rows = ['| topic | type | unit, sign convention | QoS |', '|---|---|---|---|']
    for t in interfaces.RECORDED_TOPICS + (interfaces.CLOCK,):
        rows.append(f'| `{t.name}` | `{t.type}` | {t.unit} | {_qos(t.qos)} |')
    return '\n'.join(rows)


def _range(spec) -> str:
    if spec.choices:
        return ', '.join(f'`{c}`' for c in spec.choices)
    if isinstance(spec.default, bool):
        return 'true / false'
    if isinstance(spec.default, str):
        return 'text'
    lo = '-inf' if spec.low is None else f'{spec.low:g}'
    hi = 'inf' if spec.high is None else f'{spec.high:g}'
    return f'{"(" if spec.low_open else "["}{lo}, {hi}]'


def _default(spec) -> str:
    d = spec.default
    if isinstance(d, bool):
        return 'true' if d else 'false'
    if isinstance(d, float):
        return 'inf' if math.isinf(d) else f'{d:g}'
    return f"'{d}'" if isinstance(d, str) else str(d)


def parameter_table(specs) -> str:
    """Return the markdown table of a parameter table: name, default, unit, range, meaning."""
    rows = ['| parameter | default | unit | range | run-time change | meaning |',
            '|---|---|---|---|---|---|']
    for s in specs:
        rows.append(f'| `{s.name}` | {_default(s)} | {s.unit} | {_range(s)} | '
                    f'{"yes" if s.runtime else "no"} | {s.description} |')
    return '\n'.join(rows)


def all_tables() -> dict:
    """Return {heading: markdown} of every generated table."""
    from .nodes import controller, recorder, replay, sim_gantry
    return {
        'topics': topics_table(),
        'controller parameters': parameter_table(controller.PARAMETERS),
        'sim_gantry parameters': parameter_table(sim_gantry.PARAMETERS),
        'record parameters': parameter_table(recorder.RECORDER_PARAMETERS),
        'replay parameters': parameter_table(replay.REPLAY_PARAMETERS),
    }


def results_table(paths) -> str:
    """Run scenario files in the simulator; return a markdown table of their metrics."""
    from .core.scenario import Scenario
    from .core.simulator import run_scenario

    def num(value, scale=1.0, fmt='.2f'):
        return 'n/a' if math.isnan(value) else format(value * scale, fmt)

    rows = ['| scenario | law | transfer time s | bound s | excess | residual sway mm | '
            'position error mm | switchings |', '|---|---|---|---|---|---|---|---|']
    for path in paths:
        scenario = Scenario.load(path)
        m = run_scenario(scenario).metrics
        c = scenario.controller
        law = ('drive-aware' if c.drive_compensation else 'paper (ideal relay)') + \
            f', {c.switch_line.replace("_", "-")} lines'
        rows.append(f'| `{scenario.name}` | {law} | {num(m.transfer_time_s)} | '
                    f'{num(m.bound_s)} | {num(m.excess_over_bound, 100, ".1f")} % | '
                    f'{num(m.residual_sway_m, 1000, ".1f")} | '
                    f'{num(m.position_error_m, 1000, ".1f")} | {m.switch_count} |')
    return '\n'.join(rows)


if __name__ == '__main__':
    import sys
    if sys.argv[1:2] == ['--results']:
        print(results_table(sys.argv[2:]))
    else:
        for heading, table in all_tables().items():
            print(f'<!-- {heading} -->\n{table}\n')
