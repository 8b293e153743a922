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
"""The cable-length tracker: a hoist that starts or stops is followed within a second."""

from antisway_ros.core.estimator import CableLengthFilter
import numpy as np
import pytest


def track(rate_hz, noise_m, seed, length):
    """Run the tracker on readings of ``length(t)`` plus noise; return (t, rate) arrays."""
    tracker, rng = CableLengthFilter(), np.random.default_rng(seed)
    times = np.arange(0.0, 8.0, 1.0 / rate_hz)
    rates = []
    for t in times:
        tracker.update(length(t) + noise_m * rng.standard_normal(), t)
        rates.append(tracker.rate)
    return times, np.array(rates), tracker


def followed_after(times, rates, since_s, until_s, true_mps):
    """Return how long after ``since_s`` the rate stays within 0.05 m/s of the truth, s."""
    off = np.nonzero((times >= since_s) & (times < until_s)
                     & (np.abs(rates - true_mps) > 0.05))[0]
    return times[off[-1]] - since_s if len(off) else 0.0


@pytest.mark.parametrize('seed', range(6))
@pytest.mark.parametrize('rate_hz', [10.0, 20.0, 50.0, 100.0])
def test_a_hoist_that_starts_and_stops_is_followed_within_a_second(
        rate_hz, seed):
    # Issue 8 (hoisting during the braking): the tracker, a critically damped
    # alpha-beta of 0.3 s, took 1.4-1.6 s to follow a hoist that stopped, and the braking
    # was planned meanwhile for a hoist going on.  Hoisting 10 -> 7 m at 1 m/s from 2 s
    # to 5 s, read with 5 mm of noise.
    def length(t):
        return 10.0 - min(max(t - 2.0, 0.0), 3.0)

    times, rates, tracker = track(rate_hz, 0.005, seed, length)
    assert followed_after(times, rates, 2.0, 5.0, -1.0) < 1.0   # started (1.4-1.6 s before)
    assert followed_after(times, rates, 5.0, 8.0, 0.0) < 1.0    # stopped
    assert tracker.manoeuvres >= 2


@pytest.mark.parametrize('seed', range(4))
@pytest.mark.parametrize('rate_hz', [5.0, 10.0, 100.0])
def test_sensor_noise_alone_is_no_manoeuvre(rate_hz, seed, monkeypatch):
    # 5 mm of noise on a still cable for 8 s: the rate is the slow tracker's, bit for bit.
    times, rates, tracker = track(rate_hz, 0.005, seed, lambda t: 10.0)
    assert tracker.manoeuvres == 0
    monkeypatch.setattr(CableLengthFilter, 'MANOEUVRE_SIGMAS', np.inf)
    assert np.array_equal(track(rate_hz, 0.005, seed, lambda t: 10.0)[1], rates)


def test_a_steady_hoist_is_tracked_without_lag():
    # A second-order tracker follows a ramp with no steady error: after 8 s of hoisting
    # at 0.4 m/s (no noise) its length and rate are the ramp's.
    times, rates, tracker = track(100.0, 0.0, 0, lambda t: 10.0 - 0.4 * t)
    assert tracker.rate == pytest.approx(-0.4, abs=1e-9)
    assert tracker.length == pytest.approx(10.0 - 0.4 * times[-1], abs=1e-9)
