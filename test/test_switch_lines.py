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
"""Switch lines against the closed-form numbers of THEORY.md Sec. 4 and 5."""

import math

from antisway_ros.core.errors import ParameterError
from antisway_ros.core.model import phase_from_physical
from antisway_ros.core.switch_lines import nominal_switch_point, SwitchLine
import numpy as np
import pytest

ROOT15 = math.sqrt(15.0)


def semicircle(psi, centre, radius, upper):
    """Independent reference: one semicircle of the chain, written out directly."""
    value = math.sqrt(radius ** 2 - (psi - centre) ** 2)
    return value if upper else -value


@pytest.mark.parametrize('psi,centre,upper', [
    (-0.5, -1.0, True), (-1.0, -1.0, True), (-1.7, -1.0, True), (-2.5, -3.0, True),
    (-4.2, -5.0, True), (0.3, 1.0, False), (1.9, 1.0, False), (2.6, 3.0, False),
    (5.5, 5.0, False)])
def test_braking_line_is_the_semicircle_chain(psi, centre, upper):
    line = SwitchLine('exact', 'braking')
    assert line.phi_f(psi) == pytest.approx(semicircle(psi, centre, 1.0, upper), abs=1e-12)


@pytest.mark.parametrize('psi,centre,upper', [
    (0.0, -1.0, True), (-2.2, -1.0, True), (-3.5, -5.0, True), (-8.0, -9.0, True),
    (1.5, 3.0, False), (4.9, 3.0, False), (6.0, 7.0, False), (11.5, 11.0, False)])
def test_start_line_is_the_radius_two_chain(psi, centre, upper):
    line = SwitchLine('exact', 'start')
    assert line.phi_f(psi) == pytest.approx(semicircle(psi, centre, 2.0, upper), abs=1e-12)


def test_lines_pass_through_targets_and_joints():
    braking, start = SwitchLine('exact', 'braking'), SwitchLine('exact', 'start')
    for psi in (0.0, -2.0, -4.0, 2.0, 4.0):
        assert braking.phi_f(psi) == pytest.approx(0.0, abs=1e-12)
    for psi in (1.0, -3.0, -7.0, 5.0, 9.0):
        assert start.phi_f(psi) == pytest.approx(0.0, abs=1e-12)


def test_nominal_switch_points_are_the_closed_form_ones():
    # THEORY.md Sec. 4: start switch at (3/4, +sqrt(15)/4), braking at (3/4, -sqrt(15)/4).
    assert nominal_switch_point('start') == pytest.approx((0.75, ROOT15 / 4))
    assert nominal_switch_point('braking') == pytest.approx((0.75, -ROOT15 / 4))
    # ... and both exact lines pass through them.
    assert SwitchLine('exact', 'start').phi_f(0.75) == pytest.approx(ROOT15 / 4)
    assert SwitchLine('exact', 'braking').phi_f(0.75) == pytest.approx(-ROOT15 / 4)


def test_piecewise_linear_lines_horizontal_parts_and_slopes():
    start = SwitchLine('piecewise_linear', 'start')
    braking = SwitchLine('piecewise_linear', 'braking')
    # Horizontal parts at |phi| = 2 (start) and 1 (braking), far from the target.
    assert start.phi_f(-3.0) == 2.0 and start.phi_f(5.0) == -2.0
    assert braking.phi_f(-3.0) == 1.0 and braking.phi_f(3.0) == -1.0
    # Central slopes through the nominal switch points: sqrt(15) and sqrt(15)/3.
    assert start.slope == pytest.approx(ROOT15)
    assert braking.slope == pytest.approx(ROOT15 / 3)
    assert start.phi_f(0.75) == pytest.approx(ROOT15 / 4)
    assert braking.phi_f(0.75) == pytest.approx(-ROOT15 / 4)
    assert start.phi_f(1.0) == 0.0 and braking.phi_f(0.0) == 0.0


def test_horizontal_parts_scale_with_cable_length():
    # Sec. 5: |L theta| = 2 Vmax sqrt(L/g) (start) and Vmax sqrt(L/g) (braking).
    g, v_max = 9.80665, 1.3
    for length in (2.0, 10.0, 20.0):
        for horizontal, factor in ((2.0, 2.0), (1.0, 1.0)):
            theta = -factor * v_max * math.sqrt(length / g) / length
            _, phi = phase_from_physical(0.0, theta, length, v_max, g)
            assert phi == pytest.approx(horizontal)


def test_relay_sign_rule():
    line = SwitchLine('exact', 'braking')
    assert line.relay(-1.0, 0.5) == 1.0    # under the line
    assert line.relay(-1.0, 1.0) == 1.0    # on it
    assert line.relay(-1.0, 1.2) == -1.0   # over it


def test_vectorised_evaluation_matches_scalar():
    line = SwitchLine('exact', 'start')
    psi = np.linspace(-6, 8, 57)
    assert np.allclose(line.phi_f(psi), [line.phi_f(float(p)) for p in psi])


def test_bad_kind_mode_and_radius_are_named():
    with pytest.raises(ParameterError, match='switch_line'):
        SwitchLine('spline', 'start')
    with pytest.raises(ParameterError, match='mode'):
        SwitchLine('exact', 'cruise')
    with pytest.raises(ParameterError, match='radius'):
        SwitchLine('exact', 'braking', radius=0.5)
