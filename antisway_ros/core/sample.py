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
What the law reads each control period: the latest reading of every measurement, stamped.

Sensors come at their own rates and latencies; the law runs on its own control clock.
A :class:`Reading` carries the time it was taken (a sensor's header stamp, or its
arrival time when the sensor sends no stamp), so the law knows each reading's age and
predicts it forward with its model.  A :class:`Sample` is what the control clock sees at
one instant: for every measurement the latest reading received, or None before the
first.  The same stamp is carried to the law's output, the state topic and the bags, so
nothing downstream has to guess which readings one decision used.
"""

from dataclasses import dataclass, fields
import math
from typing import Iterator, Optional, Tuple

__all__ = ['MEASUREMENTS', 'REQUIRED_MEASUREMENTS', 'Reading', 'Sample']

#: The measurements a sample may hold, in a fixed order (the paper's Fig. 3 sensors, and
#: the sway rate some angle sensors give as well).
MEASUREMENTS = ('sway_angle_rad', 'trolley_velocity_mps', 'trolley_position_m',
                'cable_length_m', 'sway_rate_radps')
#: The measurements the law cannot run without.
REQUIRED_MEASUREMENTS = MEASUREMENTS[:4]


@dataclass(frozen=True)
class Reading:
    """
    One reading of one measurement.

    Attributes
    ----------
    value : float
        The reading in the measurement's unit (rad, m/s, m, m, rad/s).
    stamp_s : float
        When it was taken, s, on the control clock: the sensor's stamp, or the time it
        arrived when the sensor sends none (a known sensor latency is then configured
        and subtracted by the law).

    """

    value: float
    stamp_s: float


@dataclass(frozen=True)
class Sample:
    """The latest reading of each measurement at one control instant (None: none yet)."""

    sway_angle_rad: Optional[Reading] = None
    trolley_velocity_mps: Optional[Reading] = None
    trolley_position_m: Optional[Reading] = None
    cable_length_m: Optional[Reading] = None
    sway_rate_radps: Optional[Reading] = None

    @classmethod
    def at(cls, t: float, sway_angle_rad: float, trolley_velocity_mps: float,
           trolley_position_m: float, cable_length_m: float,
           sway_rate_radps: Optional[float] = None) -> 'Sample':
        """
        Return a sample of readings all taken at ``t`` (s): sensors in step with the law.

        A NaN value means that sensor delivered nothing this time (no reading).
        """
        def reading(value):
            if value is None or (isinstance(value, float) and math.isnan(value)):
                return None
            return Reading(value, t)
        return cls(reading(sway_angle_rad), reading(trolley_velocity_mps),
                   reading(trolley_position_m), reading(cable_length_m),
                   reading(sway_rate_radps))

    def items(self) -> Iterator[Tuple[str, Optional[Reading]]]:
        """Yield (measurement name, reading or None) in :data:`MEASUREMENTS` order."""
        for f in fields(self):
            yield f.name, getattr(self, f.name)

    @property
    def stamp_s(self) -> float:
        """Return the newest stamp in the sample, s (NaN when it holds no reading)."""
        stamps = [r.stamp_s for _, r in self.items() if r is not None]
        return max(stamps) if stamps else math.nan
