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
The hook-and-load observer's Riccati solution against a closed form and scipy's QZ solver.

``filter_riccati`` solves the steady-state filter equation from the symplectic matrix's
stable eigenvectors (a tenth of the time of scipy's general solver in a control step).
Checked: a scalar equation's closed-form root, scipy's ``solve_discrete_are`` on the
rigged pendulum over cable lengths, riggings, mass ratios and steps, the equation's
own residual, and the error of an equation with no stabilising solution.
"""

import math

from antisway_ros.core.estimator import BlockObserver, filter_riccati
import numpy as np
import pytest
from scipy.linalg import solve_discrete_are


def test_the_scalar_equation_has_its_closed_form_root():
    # P = a^2 P r / (P + r) + q  <=>  P^2 + (r - a^2 r - q) P - q r = 0, the positive root.
    a, q, r = 0.97, 0.02, 0.5
    b = r - a * a * r - q
    expected = (-b + math.sqrt(b * b + 4.0 * q * r)) / 2.0
    p = filter_riccati(np.array([[a]]), np.array([1.0]), np.array([[q]]), r)
    assert p[0, 0] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize('length_m', [0.5, 2.0, 10.0, 50.0])
@pytest.mark.parametrize('rigging_m, ratio', [(0.5, 1.0), (1.5, 5.0), (3.0, 10.0)])
@pytest.mark.parametrize('dt_s', [0.001, 0.01, 0.2])
def test_the_rigged_observers_equation_matches_scipy(length_m, rigging_m, ratio, dt_s):
    f, c, q, r = BlockObserver(9.80665, rigging_m, ratio).filter_equation(length_m, dt_s)
    p = filter_riccati(f, c, q, r)
    reference = solve_discrete_are(f.T, c[:, None], q, np.array([[r]]))
    scale = np.max(np.abs(reference))
    assert np.max(np.abs(p - reference)) <= 1e-7 * scale
    fpc = f @ p @ c
    residual = f @ p @ f.T - np.outer(fpc, fpc) / (c @ p @ c + r) + q - p
    assert np.max(np.abs(residual)) <= 1e-8 * scale
    gain, reference_gain = (m @ c / (c @ m @ c + r) for m in (p, reference))
    assert np.max(np.abs(gain - reference_gain)) <= 1e-7 * np.max(np.abs(reference_gain))


def test_an_equation_without_a_stabilising_solution_is_an_error():
    # The second mode is on the unit circle, neither driven by the noise nor read.
    f = np.diag([0.9, 1.0])
    with pytest.raises(np.linalg.LinAlgError):
        filter_riccati(f, np.array([1.0, 0.0]), np.diag([1.0, 0.0]), 0.1)
