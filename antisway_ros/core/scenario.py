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
Scenarios as data: one YAML file describes a run of the closed-loop simulator.

Fields (every one optional except where noted; units in the names)::

    name: nominal_20m                  # defaults to the file name
    description: free text
    duration_s: 30.0                   # simulated time, s
    seed: 1                            # sensor-noise seed (same seed, same run)
    control_rate_hz: 100               # the controller's clock (default: sensors.rate_hz)
    targets:                           # required: (time, position) set-points
      - {time_s: 0.5, position_m: 20.0}
    plant:                             # the simulated gantry, see PLANT_PARAMETERS
      cable_length_m: 10.0
      drive: {lag_s: 0.05, accel_limit_mps2: 3.0, jerk_limit_mps3: 8.0}  # DRIVE_PARAMETERS
      rigging: {length_m: 1.5, mass_ratio: 5.0}          # hook + load, RIGGING_PARAMETERS
      sensors:                         # SENSOR_PARAMETERS: defaults of every sensor
        rate_hz: 100
        angle_noise_rad: 0.0005
        sway_angle_rad:                # one sensor's own settings, sensor_parameters()
          {rate_hz: 50, phase_s: 0.004, latency_s: 0.06, stamped: false}
        sway_rate_radps: {noise: 0.002}                  # adds a sway-rate sensor
      hoist: [{start_s: 3.0, to_m: 4.0, speed_mps: 0.5}] # cable-length profile
      gusts: [{start_s: 12.0, duration_s: 2.0, force_n: 800.0}]
      dropouts:                        # a sensor silent (default: the angle sensor)
        - {start_s: 6.0, duration_s: 0.5, measurement: trolley_position_m}
      glitches:                        # one absurd reading
        - {time_s: 8.0, measurement: sway_angle_rad, value: 3.0}
    controller: {v_max_mps: 1.0}       # CONTROLLER_PARAMETERS overrides
    tolerances: {position_m: 0.01, sway_m: 0.02}         # for transfer_time_s

A sensor's section (``plant.sensors.<measurement>``, one of
:data:`~antisway_ros.core.sample.MEASUREMENTS`) may set ``rate_hz``, ``phase_s``,
``latency_s``, ``stamped``, ``noise``, ``bias`` and ``scale_error``; what it leaves out
comes from the flat fields (a noise or bias set both ways is an error).  A glitch's
``value`` may be any number, ``.nan`` and ``.inf`` included (YAML reads an exponent
without a dot and a sign, ``1e9``, as text: write ``1.0e+9``).

Unless the controller section sets them, the controller's drive model
(``drive_lag_s``, ``drive_accel_limit_mps2``, ``drive_jerk_limit_mps3``) is the plant's
drive: a controller configured for the drive it runs on.  Its sensor latencies are not
taken from the plant: a controller knows a latency only if told (and a stamped sensor
needs none).  A malformed file raises ScenarioError naming the field and the allowed
range.
"""

from dataclasses import dataclass, field, replace
import math
import os
from typing import Any, Mapping, Optional, Tuple

import yaml

from .config import ControllerConfig
from .drive import DRIVE_PARAMETERS, DriveModel
from .errors import ParameterError, ScenarioError
from .metrics import POSITION_TOLERANCE, SWAY_TOLERANCE
from .params import check_mapping, check_value, ParamSpec
from .plant import (CableProfile, Dropout, Glitch, Gust, HoistMove, PLANT_PARAMETERS,
                    PlantConfig, Rigging, RIGGING_PARAMETERS, SENSOR_PARAMETERS, SensorModel)
from .sample import MEASUREMENTS
from .sensors import FLAT_FIELDS, SensorChannel

__all__ = ['Scenario', 'PLANT_PARAMETERS', 'DRIVE_PARAMETERS', 'SENSOR_PARAMETERS',
           'RIGGING_PARAMETERS', 'CONTROL_RATE']

_HOIST = (ParamSpec('start_s', 0.0, 'Hoisting starts', 's', 0.0, 1.0e5),
          ParamSpec('to_m', 10.0, 'Cable length to reach', 'm', 0.0, 1000.0, low_open=True),
          ParamSpec('speed_mps', 0.5, 'Hoisting speed', 'm/s', 0.0, 100.0, low_open=True))
_GUST = (ParamSpec('start_s', 0.0, 'Gust starts', 's', 0.0, 1.0e5),
         ParamSpec('duration_s', 1.0, 'Gust duration', 's', 0.0, 1.0e5),
         ParamSpec('force_n', 0.0, 'Horizontal force on the load (+x)', 'N', -1.0e7, 1.0e7))
_DROPOUT = (ParamSpec('start_s', 0.0, 'The sensor goes silent', 's', 0.0, 1.0e5),
            ParamSpec('duration_s', 0.0, 'How long it delivers nothing', 's', 0.0, 1.0e5),
            ParamSpec('measurement', 'sway_angle_rad', 'Which sensor', choices=MEASUREMENTS))
# A glitch's value is any number (checked by Glitch), so it has no row here.
_GLITCH = (ParamSpec('time_s', 0.0, 'The first reading taken from then on is replaced', 's',
                     0.0, 1.0e5),
           ParamSpec('measurement', 'sway_angle_rad', 'Which sensor', choices=MEASUREMENTS))
_TARGET = (ParamSpec('time_s', 0.0, 'When the target is sent', 's', 0.0, 1.0e5),
           ParamSpec('position_m', 0.0, 'Target trolley position', 'm', -1.0e4, 1.0e4))
_TOP = (ParamSpec('duration_s', 30.0, 'Simulated time', 's', 0.0, 1.0e5, low_open=True),
        ParamSpec('seed', 0, 'Noise seed', '', 0, 2 ** 31 - 1))
#: The controller's clock; absent = the sensors' rate_hz.
CONTROL_RATE = ParamSpec('control_rate_hz', 100.0, 'Control rate (default: '
                         'plant.sensors.rate_hz)', 'Hz', 1.0, 10000.0)
# The file's short names for the metrics' settling tolerances.
_TOLERANCES = (replace(POSITION_TOLERANCE, name='position_m'),
               replace(SWAY_TOLERANCE, name='sway_m'))
_KEYS = ('name', 'description', 'duration_s', 'seed', 'control_rate_hz', 'targets', 'plant',
         'controller', 'tolerances')


@dataclass(frozen=True)
class Scenario:
    """
    One simulated run: plant, controller configuration, targets, duration, seed.

    ``control_rate_hz`` None runs the controller at the plant's ``sensors.rate_hz``.
    """

    name: str
    plant: PlantConfig
    controller: ControllerConfig
    targets: Tuple[Tuple[float, float], ...]
    duration_s: float = 30.0
    seed: int = 0
    position_tolerance_m: float = 0.01
    sway_tolerance_m: float = 0.02
    description: str = ''
    source: str = field(default='', compare=False)
    control_rate_hz: Optional[float] = None

    @classmethod
    def load(cls, path: str) -> 'Scenario':
        """Read and validate a scenario YAML file."""
        try:
            with open(path, encoding='utf-8') as f:
                data = yaml.safe_load(f)
        except OSError as e:
            raise ScenarioError(f'{path}: cannot read scenario file ({e.strerror})') from None
        except yaml.YAMLError as e:
            mark = getattr(e, 'problem_mark', None)
            where = f' at line {mark.line + 1}' if mark is not None else ''
            raise ScenarioError(f'{path}: not valid YAML{where}') from None
        default_name = os.path.splitext(os.path.basename(path))[0]
        try:
            return cls.from_dict(data, default_name=default_name, source=path)
        except ScenarioError as e:
            raise ScenarioError(f'{path}: {e}') from None

    @classmethod
    def from_dict(cls, data: Any, *, default_name: str = 'scenario',
                  source: str = '') -> 'Scenario':
        """Validate a scenario given as a mapping (see the module docstring)."""
        if not isinstance(data, Mapping):
            raise ScenarioError('a scenario must be a mapping of fields, got '
                                f'{type(data).__name__}')
        unknown = sorted(set(data) - set(_KEYS))
        if unknown:
            raise ScenarioError(f'unknown field(s) {", ".join(map(str, unknown))}; known: '
                                f'{", ".join(_KEYS)}')
        try:
            top = _checked(_TOP, {k: data[k] for k in ('duration_s', 'seed') if k in data}, '')
            rate = (check_value(CONTROL_RATE, data['control_rate_hz'])
                    if 'control_rate_hz' in data else None)
            plant = _plant(data.get('plant', {}))
            controller = _controller(data.get('controller', {}), plant.drive)
            targets = _targets(data.get('targets'), controller)
            tol = _checked(_TOLERANCES, _mapping(data.get('tolerances', {}), 'tolerances'),
                           'tolerances.')
        except ParameterError as e:
            raise ScenarioError(str(e)) from None
        name = data.get('name', default_name)
        return cls(name=str(name), plant=plant, controller=controller, targets=targets,
                   duration_s=top['duration_s'], seed=top['seed'],
                   position_tolerance_m=tol['position_m'], sway_tolerance_m=tol['sway_m'],
                   description=str(data.get('description', '')), source=source,
                   control_rate_hz=rate)


def _mapping(value: Any, where: str) -> Mapping:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ScenarioError(f'{where} must be a mapping, got {type(value).__name__}')
    return value


def _checked(specs, values: Mapping, where: str) -> dict:
    return check_mapping(specs, dict(values), where=where)


def _items(value: Any, where: str, specs, *, optional=(), extra=()) -> list:
    """
    Validate a list of mappings against ``specs``.

    Every field is required but those in ``optional`` (which get their defaults);
    ``extra`` names required fields the caller checks itself (passed through as given).
    """
    if value is None:
        return []
    if not isinstance(value, list):
        raise ScenarioError(f'{where} must be a list, got {type(value).__name__}')
    required = tuple(s.name for s in specs if s.name not in optional) + tuple(extra)
    out = []
    for i, item in enumerate(value):
        item = dict(_mapping(item, f'{where}[{i}]'))
        missing = [k for k in required if k not in item]
        if missing:
            raise ScenarioError(f'{where}[{i}] needs {", ".join(missing)}')
        passed = {k: item.pop(k) for k in extra}
        out.append({**_checked(specs, item, f'{where}[{i}].'), **passed})
    return out


def _sensors(value: Any) -> SensorModel:
    section = dict(_mapping(value, 'plant.sensors'))
    flat_names = tuple(s.name for s in SENSOR_PARAMETERS)
    unknown = sorted(set(section) - set(flat_names) - set(MEASUREMENTS), key=str)
    if unknown:
        raise ScenarioError(f'plant.sensors: unknown parameter(s) {", ".join(map(str, unknown))}'
                            f'; known: {", ".join(flat_names)}, and a section per sensor: '
                            f'{", ".join(MEASUREMENTS)}')
    channels = {}
    for name in MEASUREMENTS:
        if name in section:
            where = f'plant.sensors.{name}'
            channels[name] = SensorChannel.from_mapping(
                name, _mapping(section.pop(name), where), f'{where}.')
    for flat, (name, own) in FLAT_FIELDS.items():
        if flat in section and getattr(channels.get(name), own, None) is not None:
            raise ScenarioError(f'plant.sensors.{flat} and plant.sensors.{name}.{own} both set '
                                f'the {own.replace("_", " ")} of the {name} sensor; give one')
    flat = _checked(SENSOR_PARAMETERS, section, 'plant.sensors.')
    return SensorModel(**flat, channels=channels)


def _rigging(value: Any) -> Optional[Rigging]:
    if value is None:
        return None
    section = dict(_mapping(value, 'plant.rigging'))
    table = {s.name: s for s in RIGGING_PARAMETERS}
    unknown = sorted(set(section) - set(table), key=str)
    if unknown:
        raise ScenarioError(f'plant.rigging: unknown parameter(s) {", ".join(map(str, unknown))}'
                            f'; known: {", ".join(table)}')
    missing = [k for k in ('length_m', 'mass_ratio') if k not in section]
    if missing:
        raise ScenarioError(f'plant.rigging needs {", ".join(missing)}')
    return Rigging(**{k: check_value(table[k], v, where='plant.rigging.')
                      for k, v in section.items()})


def _plant(value: Any) -> PlantConfig:
    plant = dict(_mapping(value, 'plant'))
    drive = _checked(DRIVE_PARAMETERS, _mapping(plant.pop('drive', {}), 'plant.drive'),
                     'plant.drive.')
    try:
        sensors = _sensors(plant.pop('sensors', {}))
    except ParameterError as e:   # SensorModel's own checks name sensors.<field>
        raise ScenarioError(f'plant.{e}') from None
    rigging = _rigging(plant.pop('rigging', None))
    hoist = [HoistMove(**h) for h in _items(plant.pop('hoist', None), 'plant.hoist', _HOIST)]
    gusts = [Gust(**g) for g in _items(plant.pop('gusts', None), 'plant.gusts', _GUST)]
    dropouts = [Dropout(**d) for d in _items(plant.pop('dropouts', None), 'plant.dropouts',
                                             _DROPOUT, optional=('measurement',))]
    glitches = [Glitch(**g) for g in _items(plant.pop('glitches', None), 'plant.glitches',
                                            _GLITCH, extra=('value',))]
    fields = _checked(PLANT_PARAMETERS, plant, 'plant.')
    try:
        config = PlantConfig(drive=DriveModel(**drive), sensors=sensors, rigging=rigging,
                             hoist=tuple(hoist), gusts=tuple(gusts), dropouts=tuple(dropouts),
                             glitches=tuple(glitches), **fields)
        CableProfile(config.cable_length_m, config.hoist)  # overlapping hoisting moves
    except ParameterError as e:
        raise ScenarioError(f'plant.{e}') from None
    return config


def _controller(value: Any, drive: DriveModel) -> ControllerConfig:
    overrides = dict(_mapping(value, 'controller'))
    overrides.setdefault('drive_lag_s', drive.lag_s)
    overrides.setdefault('drive_jerk_limit_mps3', drive.jerk_limit_mps3)
    if not math.isinf(drive.accel_limit_mps2):
        overrides.setdefault('drive_accel_limit_mps2', drive.accel_limit_mps2)
    else:
        overrides.setdefault('drive_accel_limit_mps2', 1.0e6)
    return ControllerConfig.from_mapping(overrides)


def _targets(value: Any, controller: ControllerConfig) -> Tuple[Tuple[float, float], ...]:
    if value is None:
        raise ScenarioError('targets is required: a list of {time_s, position_m}')
    items = _items(value, 'targets', _TARGET)
    if not items:
        raise ScenarioError('targets must hold at least one {time_s, position_m}')
    out = []
    for i, item in enumerate(items):
        x = item['position_m']
        if not controller.rail_min_m <= x <= controller.rail_max_m:
            raise ScenarioError(f'targets[{i}].position_m = {x:g} m is outside the rail limits '
                                f'[{controller.rail_min_m:g}, {controller.rail_max_m:g}] m '
                                '(controller.rail_min_m/rail_max_m)')
        out.append((item['time_s'], x))
    return tuple(sorted(out))
