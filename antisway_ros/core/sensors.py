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
The crane's sensors as on a real crane: when each takes a reading, how late, how wrong.

One sensor per measurement of :data:`antisway_ros.core.sample.MEASUREMENTS`: the sway
angle (of the cable, at the trolley), the trolley velocity and position, the cable
length and, optionally, the sway rate.  Each sensor

* takes a reading at ``phase_s + k / rate_hz`` (k = 0, 1, ...; s on the control clock),
* delivers it ``latency_s`` later,
* stamps it with the instant it was taken (``stamped``: a JointState header from a good
  driver) or with its arrival (an unstamped Float64 topic, stamped on receipt),
* reads ``true (1 + scale_error) + bias + noise n``, n standard normal per reading.

:class:`SensorModel` keeps the flat fields of the first version (one rate for every
sensor, in step with control, no latency; noise and bias per measurement) as the
defaults: a sensor without its own section, and every field a section leaves out,
takes them.  :class:`Dropout` silences one sensor for a while; :class:`Glitch` replaces
one reading by an absurd value.  Units: s, Hz, and each measurement's own unit (rad,
m/s, m, m, rad/s).
"""

from dataclasses import dataclass
import math
from typing import Mapping, Optional, Tuple

from .errors import ParameterError
from .params import check_value, ParamSpec
from .sample import MEASUREMENTS, Reading

__all__ = ['SENSOR_PARAMETERS', 'sensor_parameters', 'SensorChannel', 'Sensor', 'SensorModel',
           'Dropout', 'Glitch', 'SensorReading', 'EDGE_S', 'FLAT_FIELDS', 'OPTIONAL_MEASUREMENTS']

SENSOR_PARAMETERS = (
    # Also the rate of every sensor without its own (SensorChannel.rate_hz None).
    ParamSpec('rate_hz', 100.0, 'Sampling (and control) rate', 'Hz', 1.0, 10000.0),
    ParamSpec('angle_noise_rad', 0.0005, 'Angle sensor noise (std)', 'rad', 0.0, 1.0),
    ParamSpec('angle_bias_rad', 0.0, 'Angle sensor bias', 'rad', -1.0, 1.0),
    ParamSpec('velocity_noise_mps', 0.002, 'Velocity sensor noise (std)', 'm/s', 0.0, 10.0),
    ParamSpec('position_noise_m', 0.0005, 'Position sensor noise (std)', 'm', 0.0, 10.0),
    ParamSpec('cable_length_noise_m', 0.005, 'Cable-length sensor noise (std)', 'm', 0.0, 10.0),
    ParamSpec('cable_length_scale_error', 0.0, 'Relative error of the cable-length reading '
              '(0.2 = reads 20 % long)', '', -0.9, 10.0),
)

#: Tolerance, s, on instants computed in different ways (k / rate sums and products, a
#: phase added): two instants this close are the same instant.
EDGE_S = 1e-9

#: Per measurement: its unit, the largest noise and bias a section may set, and the flat
#: fields of SensorModel its noise, bias and scale error default to (None: 0).
_MEASUREMENT_TABLE = {
    'sway_angle_rad': ('rad', 1.0, 1.0, ('angle_noise_rad', 'angle_bias_rad', None)),
    'trolley_velocity_mps': ('m/s', 10.0, 10.0, ('velocity_noise_mps', None, None)),
    'trolley_position_m': ('m', 10.0, 100.0, ('position_noise_m', None, None)),
    'cable_length_m': ('m', 10.0, 100.0, ('cable_length_noise_m', None,
                                          'cable_length_scale_error')),
    'sway_rate_radps': ('rad/s', 10.0, 10.0, (None, None, None)),
}
#: The sway-rate sensor is optional: the crane has one only if its section is given.
OPTIONAL_MEASUREMENTS = ('sway_rate_radps',)
#: Flat field of SensorModel -> (measurement, field of its SensorChannel) it defaults.
FLAT_FIELDS = {flat: (name, own) for name, (_, _, _, defaults) in _MEASUREMENT_TABLE.items()
               for flat, own in zip(defaults, ('noise', 'bias', 'scale_error'))
               if flat is not None}


def sensor_parameters(measurement: str) -> Tuple[ParamSpec, ...]:
    """
    Return the table of one sensor's own section (``sensors.<measurement>``).

    Every field is optional there; the defaults shown are those of a sensor of a
    :class:`SensorModel` with default flat fields.
    """
    unit, noise_max, bias_max, _ = _MEASUREMENT_TABLE[measurement]
    return (
        ParamSpec('rate_hz', 100.0, 'Sampling rate (default: sensors.rate_hz)', 'Hz',
                  1.0, 10000.0),
        ParamSpec('phase_s', 0.0, 'Offset of the sample instants: readings are taken at '
                  'phase_s + k / rate_hz (less than one period)', 's', 0.0, 10.0),
        ParamSpec('latency_s', 0.0, 'Delay from taking a reading to its delivery', 's',
                  0.0, 1.0),
        ParamSpec('stamped', True, 'The reading is stamped with the instant it was taken '
                  '(false: with its arrival, as an unstamped topic)'),
        ParamSpec('noise', 0.0, 'Noise (std) of a reading', unit, 0.0, noise_max),
        ParamSpec('bias', 0.0, 'Constant offset of the readings', unit, -bias_max, bias_max),
        ParamSpec('scale_error', 0.0, 'Relative error (0.2 = reads 20 % large)', '',
                  -0.9, 10.0),
    )


def _validate(obj, specs, where: str) -> None:
    """Check every field of a frozen dataclass against its table, coercing the type."""
    for spec in specs:
        object.__setattr__(obj, spec.name, check_value(spec, getattr(obj, spec.name),
                                                       where=where))


def _check_measurement(name, where: str) -> str:
    if name not in MEASUREMENTS:
        raise ParameterError(f'{where} must be one of {", ".join(MEASUREMENTS)}, got {name!r}')
    return name


@dataclass(frozen=True)
class SensorChannel:
    """
    One sensor's own settings, as a scenario's ``sensors.<measurement>`` section gives them.

    A field left None takes the :class:`SensorModel`'s value for it (its ``rate_hz``, or
    the flat noise, bias and scale error of the measurement; 0 where there is none).
    Units: Hz, s, and the measurement's unit for ``noise`` and ``bias``.
    """

    rate_hz: Optional[float] = None
    phase_s: float = 0.0
    latency_s: float = 0.0
    stamped: bool = True
    noise: Optional[float] = None
    bias: Optional[float] = None
    scale_error: Optional[float] = None

    @classmethod
    def from_mapping(cls, measurement: str, values: Mapping, where: str) -> 'SensorChannel':
        """Validate a section's fields (unknown names are an error, absent ones inherit)."""
        table = {spec.name: spec for spec in sensor_parameters(measurement)}
        unknown = sorted(set(values) - set(table))
        if unknown:
            raise ParameterError(f'{where}unknown parameter(s) {", ".join(map(str, unknown))}; '
                                 f'known: {", ".join(table)}')
        return cls(**{name: check_value(table[name], value, where=where)
                      for name, value in values.items()})


@dataclass(frozen=True)
class Sensor:
    """
    One sensor with every setting resolved (see the module docstring for the model).

    Attributes
    ----------
    measurement : str
        Which measurement (a name of :data:`~antisway_ros.core.sample.MEASUREMENTS`).
    rate_hz, phase_s, latency_s : float
        Readings are taken at ``phase_s + k / rate_hz`` and delivered ``latency_s`` later.
    stamped : bool
        Stamp = instant taken (True) or instant delivered (False).
    noise, bias, scale_error : float
        The reading is ``true (1 + scale_error) + bias + noise n``.

    """

    measurement: str
    rate_hz: float
    phase_s: float
    latency_s: float
    stamped: bool
    noise: float
    bias: float
    scale_error: float

    @property
    def period_s(self) -> float:
        """Return the time between two readings, s."""
        return 1.0 / self.rate_hz

    def instant(self, k: int) -> float:
        """Return the instant the k-th reading is taken, s."""
        # A product, not a running sum: instants do not drift, and with phase 0 they are
        # the control clock's own k * period.
        return self.phase_s + k * self.period_s

    def first_index_from(self, t: float) -> int:
        """Return the index of the first reading taken at or after ``t`` (s)."""
        return max(0, math.ceil((t - self.phase_s - EDGE_S) * self.rate_hz))

    def read(self, true_value: float, n: float) -> float:
        """Return the reading of ``true_value`` with the standard normal draw ``n``."""
        return true_value * (1.0 + self.scale_error) + self.bias + self.noise * n


@dataclass(frozen=True)
class SensorModel:
    """
    The crane's sensors: the flat defaults and each sensor's own settings.

    The flat fields are those of SENSOR_PARAMETERS (noise terms are standard deviations
    per reading; ``cable_length_scale_error`` 0.2 reads 20 % long).  ``channels`` maps a
    measurement to its :class:`SensorChannel` (given as a mapping or as pairs); a
    channel for ``sway_rate_radps`` gives the crane a sway-rate sensor.  With no
    channels every sensor reads at ``rate_hz`` from t = 0, stamped, without latency.
    """

    rate_hz: float = 100.0
    angle_noise_rad: float = 0.0005
    angle_bias_rad: float = 0.0
    velocity_noise_mps: float = 0.002
    position_noise_m: float = 0.0005
    cable_length_noise_m: float = 0.005
    cable_length_scale_error: float = 0.0
    channels: Tuple[Tuple[str, SensorChannel], ...] = ()

    def __post_init__(self):
        _validate(self, SENSOR_PARAMETERS, 'sensors.')
        given = self.channels.items() if isinstance(self.channels, Mapping) else self.channels
        given = dict(given)
        for name, channel in given.items():
            _check_measurement(name, 'sensors channel')
            if not isinstance(channel, SensorChannel):
                raise ParameterError(f'sensors.{name} must be a SensorChannel, got '
                                     f'{type(channel).__name__}')
        # A fixed order (MEASUREMENTS'), so equal models compare equal.
        object.__setattr__(self, 'channels', tuple(
            (name, given[name]) for name in MEASUREMENTS if name in given))
        for sensor in self.sensors():
            if not sensor.phase_s < sensor.period_s:
                raise ParameterError(
                    f'sensors.{sensor.measurement}.phase_s = {sensor.phase_s:g} s must be '
                    f'less than one period (1 / rate_hz = {sensor.period_s:g} s)')

    def has(self, measurement: str) -> bool:
        """Return True if the crane has a sensor for ``measurement``."""
        return (measurement not in OPTIONAL_MEASUREMENTS
                or any(name == measurement for name, _ in self.channels))

    def sensor(self, measurement: str) -> Sensor:
        """Return the resolved sensor of ``measurement`` (ParameterError if it has none)."""
        _check_measurement(measurement, 'measurement')
        if not self.has(measurement):
            raise ParameterError(f'the crane has no {measurement} sensor (give it a '
                                 f'sensors.{measurement} section)')
        channel = dict(self.channels).get(measurement, SensorChannel())
        flat = [0.0 if name is None else getattr(self, name)
                for name in _MEASUREMENT_TABLE[measurement][3]]
        own = (channel.noise, channel.bias, channel.scale_error)
        noise, bias, scale = (f if o is None else o for o, f in zip(own, flat))
        return Sensor(measurement,
                      self.rate_hz if channel.rate_hz is None else channel.rate_hz,
                      channel.phase_s, channel.latency_s, channel.stamped, noise, bias, scale)

    def sensors(self) -> Tuple[Sensor, ...]:
        """Return every sensor of the crane, in MEASUREMENTS order."""
        return tuple(self.sensor(name) for name in MEASUREMENTS if self.has(name))

    @property
    def in_step(self) -> bool:
        """Return True if every sensor reads at ``rate_hz`` from t = 0 without latency."""
        return all(s.rate_hz == self.rate_hz and s.phase_s == 0.0 and s.latency_s == 0.0
                   for s in self.sensors())


@dataclass(frozen=True)
class Dropout:
    """
    The sensor of ``measurement`` delivers nothing from ``start_s`` for ``duration_s`` (s).

    A reading taken at time t falls into the dropout when ``start_s <= t < start_s +
    duration_s`` (to 1 ns, so that sample times summed from the period do not move a
    sample across an edge); a zero duration drops nothing.  The default measurement is
    the sway angle.
    """

    start_s: float
    duration_s: float
    measurement: str = 'sway_angle_rad'

    def covers(self, t: float) -> bool:
        """Return True if the reading taken at ``t`` (s) falls into the dropout."""
        return self.start_s - EDGE_S <= t < self.start_s + self.duration_s - EDGE_S

    def check(self, where: str) -> None:
        """Raise ParameterError naming ``where`` unless the dropout is well formed."""
        if not (math.isfinite(self.start_s) and math.isfinite(self.duration_s)
                and self.duration_s >= 0):
            raise ParameterError(f'{where} needs finite start_s (s) and finite '
                                 f'duration_s >= 0 s, got {self!r}')
        _check_measurement(self.measurement, f'{where}.measurement')


@dataclass(frozen=True)
class Glitch:
    """
    One absurd reading, as a faulty driver may send it.

    ``value`` replaces the first reading of ``measurement`` taken at or after ``time_s``
    (s) that the sensor delivers (not one lost in a dropout).  Any value goes, NaN and
    infinities included.
    """

    time_s: float
    measurement: str
    value: float

    def check(self, where: str) -> None:
        """Raise ParameterError naming ``where`` unless the glitch is well formed."""
        if not (isinstance(self.time_s, (int, float)) and math.isfinite(self.time_s)
                and self.time_s >= 0):
            raise ParameterError(f'{where}.time_s must be a finite time >= 0 s, got '
                                 f'{self.time_s!r}')
        _check_measurement(self.measurement, f'{where}.measurement')
        if isinstance(self.value, bool) or not isinstance(self.value, (int, float)):
            hint = (' (YAML reads an exponent without a dot and a sign, like 1e9, as text: '
                    'write 1.0e+9)'
                    if isinstance(self.value, str) else '')
            raise ParameterError(f'{where}.value must be a number (NaN and inf allowed), '
                                 f'got {self.value!r}{hint}')


@dataclass(frozen=True)
class SensorReading:
    """
    One reading a sensor produced: what, its value and stamp, when taken and delivered.

    ``reading.stamp_s`` is ``taken_s`` for a stamped sensor, ``delivered_s`` otherwise
    (s, control clock).
    """

    measurement: str
    reading: Reading
    taken_s: float
    delivered_s: float
