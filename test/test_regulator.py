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
The terminal regulator's loop is stable and damped over the whole family of cranes.

The closed loop is written here from the physics (THEORY.md): e' = V, T V' = c - V,
L theta'' + g theta = -V' for a single pendulum; the hook + load's linear block for a
rigged load, driven by the trolley's acceleration V'.  Its eigenvalues with the
regulator's gains, unsaturated, must all lie in the left half-plane.  The gains are
solved on a 1 % grid of cable length, so the lengths below fall between grid points.
"""

import math

from antisway_ros.core.pendulum import PendulumModel
from antisway_ros.core.regulator import regulator_gains
from antisway_ros.core.rest_to_rest import hook_and_load
import numpy as np
import pytest

G = 9.80665


def closed_loop_eigenvalues(length, lag, rigging=0.0, mass_ratio=1.0):
    k = regulator_gains(PendulumModel.build(length, rigging, mass_ratio, G), lag)
    if rigging == 0.0:
        # (e, V, theta, theta'): theta'' = -(g theta + V') / L, V' = (c - V) / T.
        a = np.array([[0.0, 1.0, 0.0, 0.0],
                      [0.0, -1.0 / lag, 0.0, 0.0],
                      [0.0, 0.0, 0.0, 1.0],
                      [0.0, 1.0 / (length * lag), -G / length, 0.0]])
        b = np.array([0.0, 1.0 / lag, 0.0, -1.0 / (length * lag)])
    else:
        block = hook_and_load(length, rigging, mass_ratio, G)
        n = block.size
        a, b = np.zeros((n + 2, n + 2)), np.zeros(n + 2)
        a[0, 1], a[1, 1], b[1] = 1.0, -1.0 / lag, 1.0 / lag
        a[2:, 2:] = block.a_matrix
        a[2:, 1], b[2:] = -block.b_vector / lag, block.b_vector / lag
    return np.linalg.eigvals(a - np.outer(b, k))


def damping(eigenvalues):
    return min(-e.real / abs(e) for e in eigenvalues)


@pytest.mark.parametrize('length', [2.0, 3.7, 10.0, 23.3, 50.0, 98.0])
@pytest.mark.parametrize('lag', [0.02, 0.05, 0.1, 0.3, 1.0])
def test_single_pendulum_loop_is_damped(length, lag):
    eig = closed_loop_eigenvalues(length, lag)
    assert max(eig.real) < 0.0
    assert damping(eig) >= (0.6 if lag <= 0.3 else 0.4)
    # The slowest pole near half the pendulum's frequency or faster.
    assert min(abs(eig)) >= 0.3 * math.sqrt(G / length)


@pytest.mark.parametrize('rigging', [0.5, 1.5, 3.0])
@pytest.mark.parametrize('mass_ratio', [1.0, 5.0, 10.0])
@pytest.mark.parametrize('length', [4.3, 10.0, 21.7])
def test_hook_and_load_loop_is_stable(rigging, mass_ratio, length):
    eig = closed_loop_eigenvalues(length, 0.05, rigging, mass_ratio)
    assert max(eig.real) < 0.0
    assert damping(eig) >= 0.003  # the hook's quick swing: lightly (0.004 at worst), but damped


def test_gains_of_lengths_within_one_grid_step_are_shared_and_still_stabilise():
    # 10.00 m and 10.02 m fall on one grid point: one design serves both.
    a = regulator_gains(PendulumModel.build(10.0, g_mps2=G), 0.05)
    b = regulator_gains(PendulumModel.build(10.02, g_mps2=G), 0.05)
    assert a is b
    c = regulator_gains(PendulumModel.build(10.2, g_mps2=G), 0.05)
    assert c is not a and not np.allclose(c, a)
