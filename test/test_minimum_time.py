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
The LP minimum time against closed forms of the time-optimal oscillator.

Every expected time is derived here from circle geometry (u = +-1 arcs are clockwise
unit-speed circles about (u, 0)); none is taken from the code under test.
"""

import math

from antisway_ros.core.errors import ParameterError
from antisway_ros.core.minimum_time import minimum_time, minimum_time_bounds, minimum_times
from antisway_ros.core.switch_lines import SwitchLine
import numpy as np
import pytest

TOL = 1e-4

#: From rest to (1, 0): a u = +1 arc to (3/4, sqrt(15)/4), then u = -1 (THEORY section 4).
START_FROM_REST = math.acos(1.0 / 4.0) + math.acos(7.0 / 8.0)


def clockwise_angle(centre, start, end):
    """Angle (rad) swept clockwise about ``centre`` from ``start`` to ``end``."""
    a0 = math.atan2(start[1] - centre[1], start[0] - centre[0])
    a1 = math.atan2(end[1] - centre[1], end[0] - centre[0])
    return (a0 - a1) % (2.0 * math.pi)


def three_arc_start_time(psi0):
    """
    Minimum time from (psi0, 0), 1 < psi0 < 3, to the start target (1, 0).

    The state lies above the start switch line, so u = -1 first (circle about (-1, 0),
    radius psi0 + 1) until it meets the lower semicircle about (3, 0), radius 2; there
    u = +1 for half a period, which is a point reflection through (1, 0) onto the last
    arc (upper semicircle about (-1, 0), radius 2), then u = -1 into (1, 0).
    """
    r1 = psi0 + 1.0
    # (x + 1)^2 + y^2 = r1^2 and (x - 3)^2 + y^2 = 4  =>  8 x - 8 = r1^2 - 4
    x = 1.0 + (r1 * r1 - 4.0) / 8.0
    y = -math.sqrt(r1 * r1 - (x + 1.0) ** 2)
    first = clockwise_angle((-1.0, 0.0), (psi0, 0.0), (x, y))
    landing = (2.0 - x, -y)
    assert math.hypot(landing[0] + 1.0, landing[1]) == pytest.approx(2.0)
    last = clockwise_angle((-1.0, 0.0), landing, (1.0, 0.0))
    return first + math.pi + last


def assert_brackets(psi0, phi0, target, expected, tol=TOL):
    lo, hi = minimum_time_bounds(psi0, phi0, target, tol)
    # The bracket is certified: the exact time must lie inside it (1e-9 for rounding).
    assert lo - 1e-9 <= expected <= hi + 1e-9
    assert hi - lo <= 2.0 * tol * hi
    assert minimum_time(psi0, phi0, target, tol) == pytest.approx(expected, rel=tol)


@pytest.mark.parametrize('tol', [1e-3, TOL])
def test_start_from_rest_matches_closed_form(tol):
    assert START_FROM_REST == pytest.approx(1.8235, abs=1e-4)
    assert_brackets(0.0, 0.0, 'start', START_FROM_REST, tol)
    assert_brackets(0.0, 0.0, (1.0, 0.0), START_FROM_REST, tol)


def test_braking_from_cruise_matches_closed_form():
    # (1, 0) -> (0, 0) is the start move mirrored: u = -1 then u = +1, same time.
    assert_brackets(1.0, 0.0, 'braking', START_FROM_REST)


@pytest.mark.parametrize('target', ['start', 'braking'])
def test_state_at_target_takes_no_time(target):
    psi_t = 1.0 if target == 'start' else 0.0
    assert minimum_time(psi_t, 0.0, target) == 0.0
    assert minimum_time_bounds(psi_t, 0.0, target) == (0.0, 0.0)


def test_start_from_overspeed_needs_three_arcs():
    expected = three_arc_start_time(1.5)
    assert expected == pytest.approx(0.42144 + math.pi + 0.53675, abs=1e-4)
    assert_brackets(1.5, 0.0, 'start', expected)


@pytest.mark.parametrize('angle', [0.3, math.pi / 2, 3.1])
def test_state_on_last_braking_arc_takes_the_arc_angle(angle):
    # Last arcs into (0, 0): u = -1 about (-1, 0) from above, u = +1 about (1, 0) from
    # below, both of radius 1; running an arc of angle a takes time a.
    assert_brackets(-1.0 + math.cos(angle), math.sin(angle), 'braking', angle)
    assert_brackets(1.0 - math.cos(angle), -math.sin(angle), 'braking', angle)


def test_braking_time_is_symmetric_under_mirroring():
    # (psi, phi, u) -> (-psi, -phi, -u) maps the problem onto itself for target (0, 0).
    lo, hi = minimum_time_bounds(0.7, 1.9, 'braking')
    lo_m, hi_m = minimum_time_bounds(-0.7, -1.9, 'braking')
    assert max(lo, lo_m) <= min(hi, hi_m)


def two_arc_time_from_rest(level):
    """
    Minimum time from rest (0, 0) to the equilibrium (level, 0), 0 < level <= 1.

    u = +1 about (1, 0) (radius 1) up to where it meets the circle about (-1, 0)
    through the target (radius 1 + level), then u = -1 along that into the target.
    """
    # (x - 1)^2 + y^2 = 1 and (x + 1)^2 + y^2 = (1 + level)^2  =>  4 x = (1 + level)^2 - 1
    x = ((1.0 + level) ** 2 - 1.0) / 4.0
    switch = (x, math.sqrt(1.0 - (x - 1.0) ** 2))
    return (clockwise_angle((1.0, 0.0), (0.0, 0.0), switch)
            + clockwise_angle((-1.0, 0.0), switch, (level, 0.0)))


def test_minimum_time_to_an_intermediate_level():
    # The same construction at level 1 must give THEORY's start time.
    assert two_arc_time_from_rest(1.0) == pytest.approx(START_FROM_REST, rel=1e-12)
    assert_brackets(0.0, 0.0, (0.5, 0.0), two_arc_time_from_rest(0.5))


def relay_arrival_time(psi0, phi0, mode, step=2e-4, radius=2e-3):
    """
    Time for the ideal relay on the exact switch line to come within ``radius``.

    Each sample holds the relay's u and rotates the phase point exactly about (u, 0).
    """
    line = SwitchLine('exact', mode)
    target = complex(*line.target)
    z, t = complex(psi0, phi0), 0.0
    turn = complex(math.cos(step), -math.sin(step))
    while abs(z - target) > radius and t < 20.0:
        u = line.relay(z.real, z.imag)
        z = u + (z - u) * turn
        t += step
    return t


@pytest.mark.parametrize('mode, psi0, phi0', [
    ('start', -2.49, -1.58), ('start', 1.81, 0.49), ('start', -0.17, 1.64),
    ('braking', 2.35, 0.51), ('braking', -1.21, -1.12), ('braking', 0.96, 2.59),
])
def test_exact_switch_lines_are_time_optimal(mode, psi0, phi0):
    # A second, independent method for the switch lines of THEORY section 4: the relay
    # must arrive in the LP's minimum time.  It stops short by an arc of length
    # ``radius`` on the last circle (radius 2 for the start, 1 for braking), which takes
    # radius / R; the sampled relay adds up to a step per switch.
    last_radius = 2.0 if mode == 'start' else 1.0
    arrival = relay_arrival_time(psi0, phi0, mode) + 2e-3 / last_radius
    lo, hi = minimum_time_bounds(psi0, phi0, mode)
    assert lo - 1e-3 <= arrival <= hi + 1e-3


@pytest.mark.parametrize('workers', [1, 2])
def test_batch_matches_closed_forms(workers):
    times = minimum_times([(0.0, 0.0), (1.5, 0.0), (1.0, 0.0)], 'start', workers=workers)
    expected = [START_FROM_REST, three_arc_start_time(1.5), 0.0]
    np.testing.assert_allclose(times, expected, rtol=TOL, atol=1e-12)


def test_state_next_to_last_start_arc_is_reported_or_nan():
    # 1e-7 outside the last arc into (1, 0): the minimum time jumps by about pi there,
    # and no finite step resolves it; the function says so instead of guessing.
    a = 1.0
    psi0, phi0 = -1.0 + 2.0000001 * math.cos(a), 2.0000001 * math.sin(a)
    with pytest.raises(ParameterError, match='psi0, phi0'):
        minimum_time(psi0, phi0, 'start', tol=1e-2)
    times = minimum_times([(psi0, phi0), (0.0, 0.0)], 'start', tol=1e-2, strict=False)
    assert math.isnan(times[0])
    assert times[1] == pytest.approx(START_FROM_REST, rel=1e-2)


@pytest.mark.parametrize('kwargs, field', [
    ({'psi0': math.nan}, 'psi0'),
    ({'phi0': math.inf}, 'phi0'),
    ({'psi0': 'fast'}, 'psi0'),
    ({'target': 'cruise'}, 'target'),
    ({'target': (0.5, 0.2)}, 'target'),
    ({'target': (1.5, 0.0)}, 'target'),
    ({'target': (math.nan, 0.0)}, 'target psi'),
    ({'target': 3.0}, 'target'),
    ({'tol': 0.0}, 'tol'),
    ({'tol': 0.5}, 'tol'),
    ({'tol': math.nan}, 'tol'),
])
def test_bad_input_names_the_field(kwargs, field):
    args = {'psi0': 0.0, 'phi0': 0.0, 'target': 'start', 'tol': TOL, **kwargs}
    with pytest.raises(ParameterError, match=field):
        minimum_time(**args)


@pytest.mark.parametrize('kwargs, field', [
    ({'states': [0.0, 0.0]}, 'states'),
    ({'states': [(0.0, 0.0, 0.0)]}, 'states'),
    ({'workers': 0}, 'workers'),
    ({'workers': 1.5}, 'workers'),
    ({'target': 'nowhere'}, 'target'),
    ({'states': [(0.0, math.nan)]}, 'phi0'),
])
def test_batch_bad_input_names_the_field(kwargs, field):
    args = {'states': [(0.0, 0.0)], 'target': 'start', **kwargs}
    with pytest.raises(ParameterError, match=field):
        minimum_times(**args)
