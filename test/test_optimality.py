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
"""The exact-line relay on the linear model is time-optimal (THEORY.md Sec. 4)."""

import math

from antisway_ros.core.minimum_time import minimum_time
from antisway_ros.core.phase_relay import relay_transfer
from antisway_ros.core.switch_lines import SwitchLine
import numpy as np
import pytest

NOMINAL = math.acos(0.25) + math.acos(0.875)   # 1.8235 tau0


def test_start_from_rest_takes_the_closed_form_time():
    run = relay_transfer(SwitchLine('exact', 'start'), 0.0, 0.0)
    assert run.reached and run.switches == 1
    assert run.time == pytest.approx(NOMINAL, rel=5e-3)


def test_braking_from_cruise_takes_the_closed_form_time():
    run = relay_transfer(SwitchLine('exact', 'braking'), 1.0, 0.0)
    assert run.reached and run.switches == 1
    assert run.time == pytest.approx(NOMINAL, rel=5e-3)


@pytest.mark.parametrize('mode,target', [('start', (1.0, 0.0)), ('braking', (0.0, 0.0))])
def test_random_states_reach_the_target_in_the_lp_minimum_time(mode, target):
    # A second method (LP on the discretised system) knows nothing of switch lines.
    rng = np.random.default_rng(7)
    line = SwitchLine('exact', mode)
    checked = 0
    for psi0, phi0 in rng.uniform(-2.0, 2.5, size=(8, 2)):
        if math.hypot(psi0 - target[0], phi0 - target[1]) < 0.2:
            continue  # the arrival tolerance would dominate the time
        reference = minimum_time(psi0, phi0, target=target, tol=1e-4)
        run = relay_transfer(line, psi0, phi0)
        assert run.reached
        assert run.time == pytest.approx(reference, rel=1e-2), (psi0, phi0)
        checked += 1
    assert checked >= 5


@pytest.mark.parametrize('mode,start', [('start', (0.0, 0.0)), ('braking', (1.0, 0.0))])
def test_piecewise_linear_lines_within_ten_percent_on_the_nominal_moves(mode, start):
    run = relay_transfer(SwitchLine('piecewise_linear', mode), *start)
    assert run.reached
    assert run.time <= 1.10 * NOMINAL
