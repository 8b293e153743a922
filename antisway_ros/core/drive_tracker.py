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
The drive tracker: the drive's state from the commands sent, its parameters from its speed.

The ramp generator's output is not measured, yet the terminal planner needs the whole
drive state (r, r', V).  The tracker runs the drive model (:class:`~antisway_ros.core.
drive.Drive`) on the commands the law sent and corrects its speed by the measured one.

Online identification
---------------------
A data sheet may be wrong, and an S-curve may not be on it.  The drive's acceleration
limit ``a``, its lag ``T`` and its rounding time ``x = a/j`` (j the jerk limit; 0: a
linear ramp) are identified from commanded against measured velocity:

* A **window** opens when the command changes while the drive is settled, and closes
  when the model says it has settled again (or after :data:`WINDOW_S`).  It holds the
  commands and the measured speeds (at their measurement times, the velocity sensor's
  latency taken off).
* The parameters ``p = (1/a, T, x)`` minimise the squared difference between measured
  and modelled speed over the open window plus a Gaussian prior: the data sheet's values
  at first, then what the closed windows taught (their posterior), so the estimate
  converges over the transitions of the first move and is kept for the next.
* Gauss-Newton, one iteration at a time, its model evaluations (closed form, all of a
  window's samples at once) spread over control steps so that no step does more than
  :data:`_WORK_PER_STEP` of them: the step's cost is bounded whatever the window holds.

The law plans with a *committed* copy of the estimate.  It is renewed when the
estimate's effect on the pendulum (the response to a step of the velocity level and to
a reversal) differs from the committed one's both significantly (standard deviations of
the estimate) and by a fraction of the level: :data:`COMMIT_STRICT` while a manoeuvre
runs — a data sheet that is badly wrong is corrected within its first transition, the
estimate's noise never moves a plan — and :data:`COMMIT_RELAXED` between manoeuvres
(the cruise, at rest), where a better model costs nothing.  Renewing it re-runs the
new drive on the commands kept (:data:`_HISTORY_S`); a command that changes every
sample (the regulator) makes that hundreds of segments, so a step re-runs at most
:data:`_REBUILD_PER_STEP` of them and the renewed drive is taken up in the step that
finishes.  Units: m, s.
"""

from dataclasses import dataclass
import math
from typing import List, Optional, Tuple

import numpy as np

from .drive import Drive, DriveModel, DriveState

__all__ = ['DriveTracker', 'DriveEstimate', 'WINDOW_S', 'COMMIT_STRICT', 'COMMIT_RELAXED']

#: Longest identification window, s.
WINDOW_S = 6.0
#: Most speed samples a window keeps (it thins out beyond).
_MAX_SAMPLES = 200
#: Most command changes a window may hold (each is a piece of the model's prediction).
_MAX_CHANGES = 16
#: New samples between two Gauss-Newton iterations.
_SAMPLES_PER_ITERATION = 5
#: Samples of the first window before each search for the fit's start: an early one for
#: the first switches, and one with a whole reversal in it (a ramp behind a long lag
#: and a slow S-curve look alike over the first 0.4 s).
_SEARCH_SAMPLES = (40, 150)
#: Identification work per control step, in modelled speed samples: evaluating the
#: model over n samples of a window with c command changes costs n + _CHANGE_COST (c + 1)
#: (each change is a piece of closed form); at least one evaluation is done per step.
#: About 0.5 ms of CPU here.
_WORK_PER_STEP = 600
_CHANGE_COST = 25
#: A window closes once this many measured speeds are within _REST_TOLERANCE of the
#: step (plus the noise) of the command.
_REST_SAMPLES = 10
_REST_TOLERANCE = 0.01
#: Smallest speed noise assumed, m/s (the fit's weights; a perfect sensor is not).
_NOISE_FLOOR_MPS = 0.002
#: Bounds of the identified parameters: 1/a (s^2/m), T (s), x (s).
_LOW = np.array([1.0 / 200.0, 0.0, 0.0])
_HIGH = np.array([1.0 / 0.02, 2.0, 5.0])
#: Finite-difference steps of the Jacobian, as a fraction of the prior's spread.
_STEP = 0.02
#: History kept for looking back (latency), s.
_HISTORY_S = 3.0
#: Kept commands re-run on a renewed drive per control step (about 5 us each).
_REBUILD_PER_STEP = 60
#: Smoothing of the measured-minus-modelled speed (per reading).
_INNOVATION_GAIN = 0.5
#: (Fraction of the velocity level, standard deviations) by which the pendulum response
#: of the estimate must differ from the committed drive's to renew it.
COMMIT_STRICT = (0.02, 5.0)
COMMIT_RELAXED = (0.0, 0.0)


@dataclass(frozen=True)
class DriveEstimate:
    """The identified drive: acceleration m/s^2, jerk m/s^3 (inf: linear ramp), lag s."""

    accel_limit_mps2: float
    jerk_limit_mps3: float
    lag_s: float
    windows: int

    def drive(self) -> Drive:
        """Return the dynamics in m and s."""
        return Drive(self.accel_limit_mps2, self.jerk_limit_mps3, self.lag_s)


def _params(model: DriveModel) -> np.ndarray:
    a = model.accel_limit_mps2
    inv_a = 0.0 if math.isinf(a) else 1.0 / a
    x = 0.0 if math.isinf(model.jerk_limit_mps3) or math.isinf(a) else (
        a / model.jerk_limit_mps3)
    return np.array([inv_a, model.lag_s, x])


def _drive(p: np.ndarray) -> Drive:
    inv_a, lag, x = (float(v) for v in p)
    a = math.inf if inv_a <= 0.0 else 1.0 / inv_a
    j = math.inf if x <= 0.0 or math.isinf(a) else a / x
    return Drive(a, j, lag)


class _Window:
    """Commands and measured speeds from a settled drive on."""

    def __init__(self, t: float, velocity: float):
        self.t0 = t
        self.start: DriveState = (velocity, 0.0, velocity)
        self.changes: List[Tuple[float, float]] = []
        self.t: List[float] = []
        self.v: List[float] = []
        self.fitted = 0

    def add(self, t: float, v: float) -> None:
        self.t.append(t)
        self.v.append(v)
        if len(self.t) > _MAX_SAMPLES:
            self.t, self.v = self.t[::2], self.v[::2]
            self.fitted = len(self.t)

    def cost(self, n: int) -> int:
        """Return the work of one prediction of n samples (see _WORK_PER_STEP)."""
        return n + _CHANGE_COST * (len(self.changes) + 1)

    def predict(self, p: np.ndarray, times: Optional[np.ndarray] = None) -> np.ndarray:
        """
        Return the model's speed for parameters p at ``times`` (s; default the window's).

        A search or an iteration spread over steps keeps the times it began with: the
        window may have thinned out since.
        """
        drive = _drive(p)
        times = np.asarray(self.t if times is None else times)
        out = np.empty_like(times)
        state = self.start
        edges = self.changes + [(math.inf, 0.0)]
        first = int(np.searchsorted(times, edges[0][0], 'left'))
        out[:first] = self.start[2]
        lo = first
        for (t0, command), (t1, _) in zip(edges, edges[1:]):
            hi = len(times) if math.isinf(t1) else int(np.searchsorted(times, t1, 'left'))
            if hi > lo:
                out[lo:hi] = drive.velocity_at(state, command, times[lo:hi] - t0)
            lo = hi
            if math.isfinite(t1):
                state = drive.advance(state, command, t1 - t0)
        return out


class _Iteration:
    """
    One Gauss-Newton iteration under way, spread over control steps.

    It keeps the window's samples as they were when it began, the parameters p it
    started from, and the model evaluations to do (p, p + a step of each parameter, then
    the proposed parameters) and done.
    """

    def __init__(self, window: _Window, p: np.ndarray, scale: np.ndarray, closing: bool):
        self.window, self.p, self.closing = window, p.copy(), closing
        self.times, self.measured = np.asarray(window.t), np.asarray(window.v)
        self.steps = _STEP * scale
        self.todo = [self.p] + [np.clip(self.p + np.eye(3)[i] * self.steps[i], _LOW, _HIGH)
                                for i in range(3)]
        self.done: List[np.ndarray] = []
        self.new = self.hessian = self.noise = self.prior_inv = None


class DriveTracker:
    """
    The drive's state and parameters (see the module docstring).

    Parameters
    ----------
    model : DriveModel
        The configured drive (the data sheet): the prior of the identification.
    identify : bool
        Identify the parameters online (else the configured model is used as it is).

    """

    def __init__(self, model: DriveModel, identify: bool = True):
        self._configured = model
        self._identify = identify
        self._prior = _params(model)
        # A data sheet may be off by a factor of two either way, a lag by a few tenths of
        # a second; an S-curve left off it rounds by up to a/j = 1.5 s (3 m/s^2 at a
        # jerk of 2 m/s^3): a tighter prior on the rounding makes the fit take a slow
        # S-curve for a lower acceleration limit, which a reversal then exposes.
        spread = np.array([max(self._prior[0], 0.1), 0.3, 1.0])
        self._prior_cov = np.diag(spread ** 2)
        self._scale = spread
        self._p = self._prior.copy()
        self._cov = self._prior_cov.copy()  # of the estimate self._p
        self._drive = _drive(self._p)      # committed: what the law plans with
        self._windows_done = 0
        self._searched = 0  # searches done (one per entry of _SEARCH_SAMPLES)
        self._search: Optional[dict] = None
        self._iteration: Optional[_Iteration] = None
        self._window: Optional[_Window] = None
        self.worked = False  # identification work done in the last update
        self.reset(0.0, 0.0)

    # -- state -------------------------------------------------------------------------
    def reset(self, t: float, velocity: float) -> None:
        """Take the drive as settled at ``velocity`` (m/s) at time t (s); keep what was learned."""
        self._segments: List[Tuple[float, DriveState, float]] = [
            (t, (velocity, 0.0, velocity), velocity)]
        # A renewal under way: (drive, segments re-run, the kept segment re-run last).
        self._renewal: Optional[Tuple[Drive, list, tuple]] = None
        self._innovation = 0.0
        self._window = None

    @property
    def command(self) -> float:
        """Return the command held now, m/s."""
        return self._segments[-1][2]

    def estimate(self) -> DriveEstimate:
        """Return the committed drive fit: the configured drive until data has come in."""
        d = self._drive
        return DriveEstimate(d.accel, d.jerk, d.lag, self._windows_done)

    @property
    def drive(self) -> Drive:
        """Return the drive the law plans with (committed), in m and s."""
        return self._drive

    @property
    def confident(self) -> bool:
        """Return True once the estimate has seen a whole reversal (every search done)."""
        return self._searched >= len(_SEARCH_SAMPLES) or self._windows_done > 0

    def commit(self, omega_radps: float, level_mps: float, strict: bool = True) -> bool:
        """
        Renew the committed drive from the estimate if it moved; return True if it did.

        Moved: the pendulum response to steps of 1 and 2 levels at ``omega_radps``
        differs from the committed drive's by more than a fraction of ``level_mps`` and a
        number of standard deviations of the estimate (COMMIT_STRICT, or COMMIT_RELAXED
        with ``strict`` false).  A renewal whose re-run of the kept commands is longer
        than a step's share goes on in the next calls (the estimate of its start), and
        True comes with the call that finishes it.
        """
        if self._renewal is not None:
            return self._renew_some()
        fraction, sigmas = COMMIT_STRICT if strict else COMMIT_RELAXED
        p = self._p
        candidate = _drive(p)
        current = self._drive
        if (candidate.accel, candidate.jerk, candidate.lag) == (current.accel, current.jerk,
                                                                current.lag):
            return False
        rest = (0.0, 0.0, 0.0)
        significant = False
        for k in (level_mps, 2.0 * level_mps):
            base = candidate.response(rest, k, omega_radps)
            moved = abs(base - current.response(rest, k, omega_radps))
            if moved <= fraction * level_mps:
                continue
            grad = np.empty((2, 3))
            for i in range(3):
                step = np.zeros(3)
                step[i] = _STEP * self._scale[i]
                d = (_drive(np.clip(p + step, _LOW, _HIGH)).response(rest, k, omega_radps)
                     - base) / step[i]
                grad[:, i] = (d.real, d.imag)
            sigma = math.sqrt(max(0.0, float(np.trace(grad @ self._cov @ grad.T))))
            if moved > sigmas * sigma:
                significant = True
        if not significant:
            return False
        self._renewal = (candidate, [self._segments[0]], self._segments[0])
        return self._renew_some()

    def state_at(self, t: float) -> DriveState:
        """
        Return the modelled state (r, r', V) at time t, the speed corrected by the measured one.

        Only the speed: the ramp generator's output follows from the commands sent, and a
        measured speed's noise moved into it would make the model plan a small ramp back
        to the command that the drive never makes (on an S-curve drive that is a whole
        jerk-limited profile).
        """
        r, rate, v = self._model_state(t)
        return (r, rate, v + self._innovation)

    def travel(self, t0: float, t1: float) -> float:
        """Return the modelled trolley travel from t0 to t1 (s, t1 >= t0), m."""
        dist = 0.0
        segs = self._segments
        for k, (ts, state, command) in enumerate(segs):
            te = segs[k + 1][0] if k + 1 < len(segs) else math.inf
            lo, hi = max(t0, ts), min(t1, te)
            if hi > lo:
                start = self._drive.advance(state, command, lo - ts)
                dist += self._drive.travel(start, command, hi - lo)
        return dist + self._innovation * (t1 - t0)

    def _model_state(self, t: float) -> DriveState:
        for ts, state, command in reversed(self._segments):
            if t >= ts:
                return self._drive.advance(state, command, t - ts)
        ts, state, _ = self._segments[0]
        return state

    def settled(self, t: float) -> bool:
        """Return True when the model says the drive has settled at its command by t."""
        ts, state, command = self._segments[-1]
        return t - ts >= self._drive.settle_time(state, command, margin=5.0)

    # -- inputs ------------------------------------------------------------------------
    def set_command(self, t: float, command: float) -> None:
        """Record that the law commands ``command`` (m/s) from time t (s) on."""
        ts, state, held = self._segments[-1]
        if command == held:
            return
        if self._identify and self._window is None and self.settled(t):
            # Settled: the ramp generator's output is the command held (exactly: a noisy
            # speed taken for it would make the model's S-curve plan a small ramp).
            self._window = _Window(t, held)
        if self._window is not None:
            if len(self._window.changes) >= _MAX_CHANGES:
                # A command changing every few samples (the regulator, a planned
                # profile): too costly to fit in a step's budget, and the bang-bang
                # windows identify the drive anyway.
                self._window = None
            else:
                self._window.changes.append((t, command))
        new_state = self._drive.advance(state, held, t - ts)
        self._segments.append((t, new_state, command))
        horizon = t - _HISTORY_S
        while len(self._segments) > 2 and self._segments[1][0] < horizon:
            self._segments.pop(0)

    def measure(self, t: float, velocity: float) -> None:
        """Take a speed reading (m/s) taken at time t (s, its latency taken off)."""
        model = self._model_state(t)[2]
        self._innovation += _INNOVATION_GAIN * (velocity - model - self._innovation)
        if self._window is not None and t >= self._window.t0:
            self._window.add(t, velocity)

    def update(self, t: float) -> None:
        """
        Do the bounded identification work of one control step at time t (s).

        ``worked`` says afterwards whether this step did any: the law then leaves its
        own costly jobs to another step.
        """
        self.worked = self._search is not None or self._iteration is not None
        if self._search is not None:
            self._search_some()
            return
        if self._iteration is not None:
            self._iterate_some()
            return
        w = self._window
        if w is None:
            return
        closing = (self._at_rest(w, t) and len(w.changes) > 0) or t - w.t0 > WINDOW_S
        if self._searched < len(_SEARCH_SAMPLES) and len(w.t) >= _SEARCH_SAMPLES[
                self._searched] and self._windows_done == 0:
            self._begin_search(w)
            return
        if len(w.t) - w.fitted >= _SAMPLES_PER_ITERATION or (closing and len(w.t) > 3):
            w.fitted = len(w.t)
            self._iteration = _Iteration(w, self._p, self._scale, closing)
            self._iterate_some()
            self.worked = True
        if closing:
            self._window = None

    def _at_rest(self, w: _Window, t: float) -> bool:
        """
        Return True when the drive has settled: by the model, and by the measured speed.

        The model alone would close a window as soon as a wrong estimate (a lag too
        short) says so, and the fit would never see the tail that tells it better.
        """
        if not self.settled(t) or len(w.v) < _REST_SAMPLES:
            return False
        command = w.changes[-1][1] if w.changes else w.start[0]
        tol = _REST_TOLERANCE * max(abs(command - w.start[0]), 1e-3) + 3.0 * _NOISE_FLOOR_MPS
        return all(abs(v - command) <= tol for v in w.v[-_REST_SAMPLES:])

    # -- identification ----------------------------------------------------------------
    def _begin_search(self, w: _Window) -> None:
        """
        Start looking for the fit's starting point among drives around the data sheet.

        A drive much faster, slower or laggier than the sheet says, or an S-curve not on
        it, has a step response that Gauss-Newton from the sheet can take for another
        drive's (a fast ramp behind a long lag looks like a slow S-curve): the first
        window with a transition in it picks the branch, :data:`_SEARCH_PER_STEP`
        candidates per control step.
        """
        self._searched += 1
        inv_a, lag, x = self._prior
        candidates = [np.clip(np.array([inv_a * f, t, r]), _LOW, _HIGH)
                      for f in (0.5, 0.7, 1.0, 1.4, 2.0)
                      for t in sorted({0.0, lag, 0.15, 0.4})
                      for r in sorted({x, 0.1, 0.3})]
        candidates.append(self._p.copy())  # the fit so far competes too
        self._search = {'window': w, 'measured': np.asarray(w.v), 'times': np.asarray(w.t),
                        'candidates': candidates,
                        'best': self._p, 'cost': math.inf,
                        'prior_inv': np.linalg.inv(self._prior_cov)}

    def _search_some(self) -> None:
        search = self._search
        w, measured, prior_inv = search['window'], search['measured'], search['prior_inv']
        noise = 2.0 * _NOISE_FLOOR_MPS
        times = search['times']
        work = 0
        while work < _WORK_PER_STEP:
            if not search['candidates']:
                self._p = search['best']
                self._search = None
                return
            q = search['candidates'].pop()
            work += w.cost(len(times))
            r = measured - w.predict(q, times)
            d = q - self._prior
            cost = float(r @ r) / noise ** 2 + float(d @ prior_inv @ d)
            if cost < search['cost']:
                search['best'], search['cost'] = q, cost

    def _iterate_some(self) -> None:
        """Do the pending iteration's model evaluations within a step's work; finish it."""
        it = self._iteration
        work = 0
        while work < _WORK_PER_STEP and it.todo:
            work += it.window.cost(len(it.times))
            it.done.append(it.window.predict(it.todo.pop(0), it.times))
            if len(it.done) == 4 and not it.todo:
                self._solve(it)       # queues the proposed parameters' evaluation
        if not it.todo and len(it.done) == 5:
            self._iteration = None
            self._accept(it)

    def _solve(self, it: '_Iteration') -> None:
        measured, p = it.measured, it.p
        base = it.done[0]
        residual = measured - base
        noise = max(_NOISE_FLOOR_MPS, float(np.std(residual)) if len(residual) > 8 else 0.0)
        jac = np.empty((len(measured), 3))
        for i in range(3):
            jac[:, i] = (it.done[1 + i] - base) / it.steps[i]
        info = jac.T @ jac / noise ** 2
        prior_inv = np.linalg.inv(self._prior_cov)
        hessian = info + prior_inv
        gradient = jac.T @ residual / noise ** 2 - prior_inv @ (p - self._prior)
        # A parameter held at its bound by a step that would cross it is left out of the
        # step (the others are solved for without it): projecting a full step instead
        # could raise the cost and stall the fit just short of, say, a lag of zero.
        free = [i for i in range(3)
                if not ((p[i] <= _LOW[i] and gradient[i] < 0.0)
                        or (p[i] >= _HIGH[i] and gradient[i] > 0.0))]
        delta = np.zeros(3)
        try:
            delta[free] = np.linalg.solve(hessian[np.ix_(free, free)], gradient[free])
        except np.linalg.LinAlgError:
            it.done.append(base)    # no step: the iteration ends with p as it is
            it.new = p
            it.hessian = None
            return
        # A Gauss-Newton step no longer than the prior's spread keeps the fit on its branch.
        limit = np.max(np.abs(delta) / self._scale)
        if limit > 1.0:
            delta /= limit
        it.new = np.clip(p + delta, _LOW, _HIGH)
        it.noise, it.prior_inv, it.hessian = noise, prior_inv, hessian
        it.todo.append(it.new)

    def _accept(self, it: '_Iteration') -> None:
        """Take the proposed parameters if they lower the cost; close the window if due."""
        if it.hessian is None:
            return
        p, new, noise, prior_inv = it.p, it.new, it.noise, it.prior_inv

        def cost(q, r):
            d = q - self._prior
            return float(r @ r) / noise ** 2 + float(d @ prior_inv @ d)

        if cost(new, it.measured - it.done[4]) <= cost(p, it.measured - it.done[0]):
            self._p = new
        self._cov = np.linalg.inv(it.hessian)
        if it.closing:
            # The window's information becomes the prior of the next one.
            self._prior = self._p.copy()
            self._prior_cov = self._cov + np.diag((0.05 * self._scale) ** 2)
            self._windows_done += 1

    def _renew_some(self) -> bool:
        """
        Re-run the renewed drive on up to _REBUILD_PER_STEP more of the kept commands.

        From the oldest state kept when the renewal began; the commands sent since are
        taken up as they come.  Returns True when the re-run has reached the newest
        command: the renewed drive and its states are then the committed ones.
        """
        drive, rebuilt, last = self._renewal
        segs = self._segments
        # The kept segment re-run last (the history may have dropped older ones).
        k = next((i for i in range(len(segs) - 1, -1, -1) if segs[i] is last), None)
        if k is None:
            # It left the history (no renewal work while a braking ran): begin again.
            rebuilt, k = [segs[0]], 0
        for seg in segs[k + 1:k + 1 + _REBUILD_PER_STEP]:
            ts, _, command = seg
            pts, pstate, pcommand = rebuilt[-1]
            rebuilt.append((ts, drive.advance(pstate, pcommand, ts - pts), command))
            last = seg
        if last is not segs[-1]:
            self._renewal = (drive, rebuilt, last)
            return False
        # The same commands, less those that left the history meanwhile.
        self._drive, self._segments, self._renewal = drive, rebuilt[-len(segs):], None
        return True
