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
The paper's three phases on a real drive: when to switch, in start and in braking.

Start with stopping oscillations, motion without oscillation (cruise) and braking with
stopping oscillation at the end point (paper Sec. 2).  The decisions work in a *move
frame* in which the target lies toward +x (moves toward -x are the mirror image) and
in the phase-plane units of the move's velocity level and the current cable length, so
hoisting rescales everything each sample.

With drive compensation the drive the estimator identified is predicted exactly
(:mod:`antisway_ros.core.planner`): the last two switches of each phase are solved for
so that the phase point lands on the target once the drive has settled (cruise at
(1, 0), rest at (0, 0)), and the braking point is predicted from the current state.
Far from a terminal plan the relay reads the switch line (``switch_line``: exact or
piecewise-linear) at the drive-equivalent phase point.  Hoisting during braking: the
braking plan uses the cable length the hoist will have reached half way through it.

Short moves (shorter than start + braking at Vmax) run at a lower velocity level at which
start, a short cruise and braking fit.
"""

import cmath
from dataclasses import dataclass, field
import math
from typing import Optional, Tuple

from .config import ControllerConfig
from .drive import Drive
from .estimator import Estimate
from .planner import finish, Hoist, PhasePlane, PhaseState
from .switch_lines import SwitchLine

__all__ = ['Move', 'Decision', 'ThreePhase', 'SHORT_MOVE_CRUISE', 'nominal_braking_travel']

#: Cruise time, tau0, kept between start and braking of a short move: room for the
#: braking point to absorb the drive's lag.
SHORT_MOVE_CRUISE = 0.3
#: Distance to the target, in v_level tau0, beyond which braking cannot be due yet (the
#: braking travel is about 1.2 there, twice that with the worst sway).
BRAKING_HORIZON = 4.0
#: A last switch whose residual is this small lands on the target: no other plan is
#: sought (phase-plane radius).
LANDING_RADIUS = 0.05
#: Samples between two checks of a plan on the non-linear pendulum.
NONLINEAR_EVERY = 5
#: Hoisting slower than this, m/s, is taken for the cable-length rate's noise (planning).
HOIST_DEADBAND_MPS = 0.02
#: Most drives whose plans from rest are kept (a drive fit renewed often makes more).
_MEMO_SIZE = 64
#: Largest residual (phase-plane radius) a last switch may leave; a worse one means the
#: phase point missed its last arc, and the manoeuvre goes round once more instead.
FINAL_SWITCH_RADIUS = 0.25
#: A last-switch search that finds nothing within FAR_FACTOR x its acceptance radius is
#: done again only every FAR_RESCAN samples on that arc (the first braking arc, which a
#: two-switch plan always ends: 25-40 residual evaluations a sample saved).
FAR_FACTOR = 2.0
FAR_RESCAN = 4
#: A two-switch solve that found no plan at all (warm start, settled-drive guess and
#: grid) is begun again only this many samples later on the same arc: where none
#: exists (late in a braking whose pendulum the hoist changed), each sample's failing
#: Newton solves cost up to 2.5 ms.
NO_PLAN_RETRY = 4
#: Stages of a plan from rest solved in an idle sample (:meth:`ThreePhase.prepare`):
#: up to 3 x 12 Newton or grid evaluations, the sample's only work.
PREPARE_STAGES = 3


#: Relative spacing of the drives whose plans from rest are solved (log scale).
MEMO_GRID = 1e-3


def _on_grid(value: float) -> float:
    """Return a drive parameter (> 0, or 0, or inf) on the grid of MEMO_GRID."""
    if value == 0.0 or math.isinf(value):
        return value
    return math.exp(round(math.log(value) / MEMO_GRID) * MEMO_GRID)


@dataclass
class Move:
    """One move: target, direction, velocity level and the plans being followed."""

    target_m: float
    direction: float          # +1 toward +x, -1 toward -x
    level_mps: float
    started_s: float = 0.0
    budget_s: float = math.inf                        # time the move should take
    plan: Optional[Tuple[float, float]] = None        # warm start of the phase's plan
    brake_plan: Optional[Tuple[float, float]] = None  # warm start of braking-from-now
    nominal: Optional[Tuple[float, float]] = None     # (cable m, nominal braking travel)
    stop_only: bool = False                           # brake to rest (no target ahead)
    corrections: int = 0                              # correcting moves so far
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Decision:
    """
    What a phase decides in one sample.

    ``level`` is held from now on (move frame, units of the velocity level); ``when``
    (tau0 into this sample) times the switch to it, None for no switch; ``landed`` says
    the phase ends with this switch (the start reaches cruise, braking its final stop).
    """

    level: float
    when: Optional[float]
    landed: bool = False
    line_phi: float = math.nan


def nominal_braking_travel(plane: PhasePlane) -> float:
    """
    Return the travel (v_level tau0) of braking from cruise without sway.

    With an ideal drive this is THEORY.md's acos(1/4) - acos(7/8) = 0.8128.
    """
    return finish(_nominal_braking_stages(plane))


def _nominal_braking_stages(plane: PhasePlane):
    """Compute :func:`nominal_braking_travel` in stages (see PhasePlane.two_switch_stages)."""
    cruise = plane.state(1.0, 0.0, (1.0, 0.0, 1.0), 1.0)
    plan = yield from plane.two_switch_stages(plane.switch(cruise, -1.0), 1.0, 0.0)
    if plan is None:
        return math.acos(0.25) - math.acos(0.875)
    return plane.travel(cruise, (-1.0, 1.0), plan, 0.0)


class ThreePhase:
    """The drive-aware three-phase law (see the module docstring)."""

    def __init__(self, config: ControllerConfig):
        self.config = config
        self._memo: dict = {}
        self._preparing: Optional[tuple] = None  # (memo key, its stages) under way

    def _from_rest(self, kind: str, plane: PhasePlane, compute):
        """
        Return the value of ``compute(plane)``, a quantity of moves from a settled drive.

        ``compute`` returns the quantity's stages (a generator, run to its value here).

        Such a quantity (the start's plan from rest, a whole move's travel, braking from
        cruise without sway) depends on the drive in phase units only, and a move's start
        asks for it up to three times in one sample: solved once per drive, not per call.
        The drive is taken to :data:`MEMO_GRID` (0.1 %): the cable length's noise moves
        it by less, and a sample ahead (:meth:`prepare`) solves what a target will ask.
        """
        key = self._key(kind, plane)
        if key not in self._memo:
            self._remember(key, finish(compute(self._grid_plane(key, plane))))
        return self._memo[key]

    @staticmethod
    def _grid_plane(key: tuple, plane: PhasePlane) -> PhasePlane:
        """Return the plane of a memo key's drive (the grid point's)."""
        return PhasePlane(Drive(*key[1:]), plane.tau0_s, plane.sway_scale)

    def _remember(self, key: tuple, value) -> None:
        if len(self._memo) >= _MEMO_SIZE:
            self._memo.clear()
        self._memo[key] = value

    @staticmethod
    def _key(kind: str, plane: PhasePlane) -> tuple:
        d = plane.drive
        return (kind, _on_grid(d.accel), _on_grid(d.jerk), _on_grid(d.lag))

    def prepare(self, est: Estimate) -> None:
        """
        Solve one plan from rest that a move at Vmax would ask for, if not yet known.

        For a sample with nothing else to do (no move): a move's first sample asks for
        the start's plan, the nominal braking and a whole move's travel, which on a slow
        S-curve drive cost milliseconds together.  :data:`PREPARE_STAGES` stages of one
        of them per sample, for the drive and cable length as they are, so that a target
        finds them solved.
        """
        if self._preparing is None:
            _, plane = self.units(est, self.config.v_max_mps)
            for kind, stages in (('start', self._start_stages),
                                 ('braking', _nominal_braking_stages),
                                 ('move', self._full_move_stages)):
                key = self._key(kind, plane)
                if key not in self._memo:
                    self._preparing = (key, stages(self._grid_plane(key, plane)))
                    break
            else:
                return
        key, stages = self._preparing
        try:
            for _ in range(PREPARE_STAGES):
                next(stages)
        except StopIteration as done:
            self._preparing = None
            self._remember(key, done.value)

    def start_plan(self, plane: PhasePlane) -> Optional[Tuple[float, float]]:
        """Return the start's two-switch plan (tau0) from rest with a settled drive."""
        return self._from_rest('start', plane, self._start_stages)

    @staticmethod
    def _start_stages(plane: PhasePlane):
        rest = plane.state(0.0, 0.0, (0.0, 0.0, 0.0), 1.0)
        return (yield from plane.two_switch_stages(rest, -1.0, 1.0))

    # -- units and state ---------------------------------------------------------------
    def units(self, est: Estimate, level_mps: float,
              pendulum_length_m: Optional[float] = None) -> Tuple[float, PhasePlane]:
        """Return (tau0 s, PhasePlane) for a velocity level and the pendulum length."""
        length = est.pendulum_length_m if pendulum_length_m is None else pendulum_length_m
        tau0 = math.sqrt(length / self.config.g_mps2)
        d = est.drive_estimate
        return tau0, PhasePlane(Drive(d.accel_limit_mps2 * tau0 / level_mps,
                                      d.jerk_limit_mps3 * tau0 ** 2 / level_mps,
                                      d.lag_s / tau0), tau0,
                                level_mps / math.sqrt(self.config.g_mps2 * length),
                                self.hoist(est, length, tau0))

    def hoist(self, est: Estimate, length: float, tau0: float) -> Hoist:
        """
        Return the pendulum's length over a plan on a plane of ``length`` m (tau0 s).

        The hoist is taken to go on at its measured rate until the cable reaches its
        plausible range; below :data:`HOIST_DEADBAND_MPS` the rate is the estimate's
        noise and the length is held.
        """
        cfg, now = self.config, est.pendulum_length_m
        rate = est.cable_rate_mps if abs(est.cable_rate_mps) > HOIST_DEADBAND_MPS else 0.0
        # The pendulum moves with the cable (a rigged load's equivalent length too).
        low = max(now + cfg.cable_min_m - est.cable_length_m, 0.1 * now)
        high = max(now + cfg.cable_max_m - est.cable_length_m, now)
        return Hoist(now / length, rate * tau0 / length, min(low, now) / length,
                     high / length)

    def phase_state(self, move: Move, plane: PhasePlane, est: Estimate, held_mps: float,
                    pendulum_length_m: Optional[float] = None) -> PhaseState:
        """Return the equivalent state in the move frame and units of the move's level."""
        s, v = move.direction, move.level_mps
        length = est.pendulum_length_m if pendulum_length_m is None else pendulum_length_m
        tau0 = math.sqrt(length / self.config.g_mps2)
        r, rate, vel = est.drive
        psi = s * est.load_velocity_mps / v
        phi = -s * est.theta_rad * math.sqrt(self.config.g_mps2 * length) / v
        return plane.state(psi, phi, (s * r / v, s * rate * tau0 / v, s * vel / v),
                           s * held_mps / v)

    # -- the velocity level of a move --------------------------------------------------
    def velocity_level(self, distance_m: float, est: Estimate) -> float:
        """
        Velocity level, m/s, for a move of ``distance_m``.

        Vmax if the move is long enough for start, a short cruise and braking at Vmax;
        otherwise the level at which they exactly fit (a fixed point: the drive's effect
        on the travel depends weakly on the level).
        """
        v_max = self.config.v_max_mps
        level = v_max
        for _ in range(4):
            tau0, plane = self.units(est, level)
            need = self._full_move_travel(plane) * level * tau0
            if need <= distance_m and level == v_max:
                return level
            level = min(v_max, level * distance_m / need)
        return level

    def _full_move_travel(self, plane: PhasePlane) -> float:
        """Travel (v_level tau0) of start from rest + SHORT_MOVE_CRUISE + braking."""
        return self._from_rest('move', plane, self._full_move_stages)

    def _full_move_stages(self, plane: PhasePlane):
        rest = plane.state(0.0, 0.0, (0.0, 0.0, 0.0), 0.0)
        up = plane.switch(rest, 1.0)
        plan = self.start_plan(plane) or (math.acos(0.25), math.acos(0.875))
        cruise = plane.hold(plane.run(up, (1.0, -1.0), plan, 1.0), SHORT_MOVE_CRUISE)
        bplan = ((yield from plane.two_switch_stages(plane.switch(cruise, -1.0), 1.0, 0.0))
                 or (math.acos(0.875), math.acos(0.25)))
        return plane.travel(rest, (1.0, -1.0, 1.0, -1.0, 1.0),
                            (plan[0], plan[1], SHORT_MOVE_CRUISE, bplan[0], bplan[1]), 0.0)

    def nominal_braking_travel(self, plane: PhasePlane) -> float:
        """Return :func:`nominal_braking_travel` of the plane, memoised per drive."""
        return self._from_rest('braking', plane, _nominal_braking_stages)

    def expected_phase_s(self, est: Estimate, level_mps: float) -> float:
        """Return how long a start (or a braking) from a settled drive should take, s."""
        tau0, plane = self.units(est, level_mps)
        rest = plane.state(0.0, 0.0, (0.0, 0.0, 0.0), 1.0)
        plan = self.start_plan(plane)
        arcs = sum(plan) if plan is not None else math.acos(0.25) + math.acos(0.875)
        return (arcs + plane.settle_time(plane.switch(rest, 1.0))) * tau0

    # -- braking -----------------------------------------------------------------------
    def braking_travel(self, move: Move, st: PhaseState, plane: PhasePlane) -> float:
        """Travel (v_level tau0) of braking begun now from this state."""
        braking = plane.switch(st, -1.0)
        target = self._target(move, 0.0, plane, braking, (-1.0, 1.0), move.brake_plan)
        plan = plane.two_switch_plan(braking, 1.0, 0.0, guess=move.brake_plan, target=target)
        move.brake_plan = plan  # it drifts slowly in cruise: the next sample's warm start
        if plan is None:
            return self.nominal_braking_travel(plane)
        return plane.travel(st, (-1.0, 1.0), plan, 0.0)

    @staticmethod
    def _target(move: Move, final: float, plane: PhasePlane, st: PhaseState,
                levels: Tuple[float, ...], plan) -> complex:
        """
        Return the equivalent state a phase ending at ``final`` aims at (phase units).

        Minus the non-linear pendulum's miss of the plan being followed
        (:meth:`~antisway_ros.core.planner.PhasePlane.nonlinear_miss`), checked again
        every :data:`NONLINEAR_EVERY` samples: the miss changes slowly with the plan.
        A sample does one costly job at most (a bound on the step's cost): a check that
        falls in a sample that had one already (:meth:`busy`: the other kind's check, a
        full search for the last switch, the estimator's work) waits a sample, unless
        it is the kind's first.  (The last switch's own check may share the sample of
        its search: a search runs in every sample near the end of a phase.)
        """
        key = ('target', final, len(levels))  # one per kind of plan: each misses its own way
        target, age = move.extra.get(key, (0j, math.inf))
        sample = move.extra.get('samples', 0)   # counted once per sample by the law
        due = age >= NONLINEAR_EVERY and (math.isinf(age)
                                          or move.extra.get('busy_at') != sample)
        if plan is not None and due and plane.sway_scale > 0.0:
            target, age = -plane.nonlinear_miss(st, levels[:len(plan)], plan, final), 0
            ThreePhase.busy(move)
        move.extra[key] = (target, age + 1)
        return target

    @staticmethod
    def busy(move: Move) -> None:
        """Note that this sample has done its one costly job (the law's, or this law's)."""
        move.extra['busy_at'] = move.extra.get('samples', 0)

    def stopping_position(self, move: Move, st: PhaseState, plane: PhasePlane,
                          est: Estimate, tau0: float) -> float:
        """Trolley position, m, where braking begun now would end."""
        travel = self.braking_travel(move, st, plane) * move.level_mps * tau0
        return est.position_m + move.direction * travel

    def braking_point(self, move: Move, st: PhaseState, plane: PhasePlane, est: Estimate,
                      tau0: float) -> float:
        """Return the trolley position, m, at which braking must begin."""
        unit = move.level_mps * tau0
        if abs(move.target_m - est.position_m) > BRAKING_HORIZON * unit:
            # Far from the target the braking point is only reported: the nominal one
            # (from cruise without sway) will do, refreshed as the cable length changes.
            length = est.pendulum_length_m
            if move.nominal is None or abs(move.nominal[0] - length) > 0.005 * length:
                move.nominal = (length, self.nominal_braking_travel(plane))
            travel = move.nominal[1]
        else:
            travel = self.braking_travel(move, st, plane)
        return move.target_m - move.direction * travel * unit

    def braking_length(self, est: Estimate, move: Move) -> float:
        """
        Return the pendulum length, m, to plan the braking with.

        Hoisting while braking changes the pendulum under the plan: the length the hoist
        will have reached half way through the braking (about 1.8 tau0) is the best one
        constant length for it.
        """
        length = est.pendulum_length_m
        if abs(est.cable_rate_mps) <= HOIST_DEADBAND_MPS:
            return length  # not hoisting: the rate estimate's noise must not move the plan
        tau0 = math.sqrt(length / self.config.g_mps2)
        return max(self.config.cable_min_m, length + est.cable_rate_mps * 0.9 * tau0)

    # -- the decisions -----------------------------------------------------------------
    def decide_start(self, move: Move, st: PhaseState, plane: PhasePlane,
                     step: float) -> Decision:
        """Decide in the start: the terminal plan to cruise, else the start line's relay."""
        tol = self.config.cruise_tolerance
        if st.level == 1.0 and (abs(st.zc) <= tol or move.extra.pop('last_switch', False)):
            # On the cruise arc within the tolerance; or the last switch was just made:
            # what it missed by (a drive unlike its data sheet, before the identification
            # has it) is braked out with the load, as the braking plan starts from any
            # state; going round once more would cost a period.
            if abs(st.zc) > tol:
                move.extra['start_miss'] = abs(st.zc)
            return Decision(1.0, None, landed=True)
        decision = self._terminal(move, st, plane, step, 1.0, accept=math.inf)
        if decision is None:
            return self._relay('start', st, plane, step)
        level, at, residual = decision
        if level == 1.0 and at is not None:
            move.extra['last_switch'] = True
        return Decision(level, at, landed=(level == 1.0 and at is not None and residual <= tol))

    def decide_braking(self, move: Move, st: PhaseState, plane: PhasePlane,
                       step: float) -> Decision:
        """Decide in braking: the terminal plan to rest, else the braking line's relay."""
        decision = self._terminal(move, st, plane, step, 0.0)
        if decision is None:
            return self._relay('braking', st, plane, step)
        level, at, _ = decision
        return Decision(level, at, landed=(level == 0.0))

    def _terminal(self, move: Move, st: PhaseState, plane: PhasePlane, step: float,
                  final: float, accept: float = FINAL_SWITCH_RADIUS
                  ) -> Optional[Tuple[float, Optional[float], float]]:
        """
        Decide from the terminal plans of a phase ending at level ``final``.

        Two candidates: the last switch to ``final`` from the current arc (its best
        moment), and the two-switch plan through the other level.  The one that ends
        the phase sooner wins; a last arc that clearly lands (small residual, within
        half a period) is taken without solving the plan.  A last switch leaving more
        than ``accept`` is not taken (braking goes round once more; the start takes any,
        its miss is braked out at the end).  Returns (level to hold, time into this
        sample to switch or None, residual of a last switch), or None when neither
        exists (the relay decides).
        """
        c = st.level
        if c not in (1.0, -1.0):
            return None  # at rest, or on a regulator's set-point: the relay starts it
        # Time already spent on this arc: no arc runs longer than the longest one a
        # time-optimal plan has (half a period, stretched by the drive's reversal).
        arc = move.extra.get('arc', (c, 0))
        arc = (c, arc[1] + 1) if arc[0] == c else (c, 1)
        move.extra['arc'] = arc
        horizon = max(plane.longest_arc() - (arc[1] - 1) * step, 0.0)
        last = None
        # A search of this arc a few samples ago found no moment within FAR_FACTOR x
        # accept: the residual moves by far less than that in a few samples, so none
        # can land before the next search (it bounds the braking step's cost).
        # (A search due in a sample that has had its costly job waits for the next.)
        far = move.extra.get('far')
        far = far is not None and far[0] == c and (
            arc[1] - far[1] < FAR_RESCAN
            or move.extra.get('busy_at') == move.extra.get('samples', 0))
        if c != final and not far:
            # (The plan is the last arc: its check uses the previous sample's time.  The
            # search is this sample's costly job: the other plan's check waits.)
            target = self._target(move, final, plane, st, (c,),
                                  move.extra.get('last_when'))
            self.busy(move)
            when, residual = plane.best_final_switch(st, final, LANDING_RADIUS, target,
                                                     horizon)
            move.extra['far'] = (c, arc[1]) if residual > FAR_FACTOR * accept else None
            if residual <= accept:
                last = (when, residual)
                move.extra['last_when'] = (when,)
        plan = None
        if -c != final and not (last is not None and last[1] <= LANDING_RADIUS
                                and last[0] <= math.pi):
            target = self._target(move, final, plane, st, (c, -c), move.plan)
            plan = self._two_switch(move, st, plane, final, target, step)
        if plan is not None and (last is None or plan[0] + plan[1] < last[0]):
            at = self._due(plan[0], step)
            move.plan = (plan[0] - step, plan[1]) if at is None else None
            return (c, None, math.nan) if at is None else (-c, at, math.nan)
        move.plan = None
        if last is None:
            return None
        at = self._due(last[0], step)
        return (c, None, last[1]) if at is None else (final, at, last[1])

    def _two_switch(self, move: Move, st: PhaseState, plane: PhasePlane, final: float,
                    target: complex, step: float) -> Optional[Tuple[float, float]]:
        """
        Return the two-switch plan from this state (through -level, then ``final``), or None.

        Warm-started by the last sample's plan, it is one Newton solve of a few
        evaluations.  When that fails, the rest of the solve (the settled-drive guess,
        the grid) goes on in stages (:meth:`~antisway_ros.core.planner.PhasePlane.
        two_switch_stages`: at most :data:`~antisway_ros.core.planner.NEWTON_STAGE`
        evaluations each), two a sample, one in a sample that has had its costly job: on
        a slow drive (a 1 s lag) the whole solve was 2-3 ms in one step; while hoisting
        in the braking, a cold Newton beside the last switch's search, 2.5 ms.  A solve
        that found no plan at all is begun again :data:`NO_PLAN_RETRY` samples later.
        It goes on from the state of the sample it began in: the current arc is held
        meanwhile, so that state's plan, less the samples spent, is the plan now (None
        while it runs, or if its first switch has passed).
        """
        key = (st.level, final)
        sample = move.extra.get('samples', 0)   # counted once per sample by the law
        pending = move.extra.pop('two_switch', None)
        failed = move.extra.get('no_two_switch')
        if pending is not None and pending[0] == key:
            _, stages, began = pending
            stages_left = 2
        elif failed is not None and failed[0] == key and sample - failed[1] < NO_PLAN_RETRY:
            return None
        else:
            stages = plane.two_switch_stages(st, -st.level, final, guess=move.plan,
                                             target=target)
            began = sample
            stages_left = 3   # the warm start, and more if it failed
        if move.extra.get('busy_at') == sample:
            stages_left = min(stages_left, 1)
        while True:
            try:
                next(stages)
            except StopIteration as done:
                plan = done.value
                break
            stages_left -= 1
            if stages_left <= 0:
                move.extra['two_switch'] = (key, stages, began)
                return None
        spent = sample - began   # samples since the state it was solved from
        if plan is None:
            move.extra['no_two_switch'] = (key, sample)
            return None
        if spent == 0:
            return plan
        first = plan[0] - spent * step
        return (first, plan[1]) if first >= -0.05 else None

    def _due(self, when: float, step: float) -> Optional[float]:
        """
        Return the in-sample time of a switch due ``when`` (tau0) from now, or None.

        With sub-sample switching a switch due before the next sample is timed inside
        this one; otherwise it falls on the nearest sample.
        """
        if self.config.subsample_switching:
            return max(when, 0.0) if when < step else None
        return 0.0 if when <= 0.5 * step else None

    def due(self, when: float, step: float) -> Optional[float]:
        """Return :meth:`_due` for a braking point ``when`` (tau0) ahead."""
        return self._due(when, step)

    # -- far from a plan: the paper's relay on the drive-equivalent point ---------------
    def decision_point(self, st: PhaseState, plane: PhasePlane) -> complex:
        """
        Drive-equivalent phase point in which the reversals are ideal.

        Dividing the equivalent state by the reversal's step gain (a settled drive's
        response to a step of 2, divided by 2) makes the drive's +-1 reversals
        continuous, so the ideal lines apply.
        """
        if st.level == 0.0:
            return st.point
        return st.level + st.zc / plane.step_gain(2.0)

    def line(self, mode: str, plane: PhasePlane) -> SwitchLine:
        """Return the switch line of a mode for this drive."""
        kind = self.config.switch_line
        if mode == 'start':
            return SwitchLine(kind, 'start')
        # The final stop (a step of 1) settles sooner than a reversal (a step of 2), so
        # in the decision plane the last arcs end at +-eps, on circles of radius |1-eps|.
        eps = 1.0 - plane.step_gain(1.0) / plane.step_gain(2.0)
        return SwitchLine(kind, 'braking', radius=min(2.0, max(1.0, abs(1.0 - eps))))

    def _relay(self, mode: str, st: PhaseState, plane: PhasePlane, step: float) -> Decision:
        """Apply the paper's comparator to the decision point, read half a sample ahead."""
        line = self.line(mode, plane)
        point = self.decision_point(st, plane)
        if st.level != 0.0:
            # Switching at the sample nearest the crossing, not the one after it.
            point = st.level + (point - st.level) * cmath.exp(-0.5j * step)
        return Decision(line.relay(point.real, point.imag), 0.0,
                        line_phi=line.phi_f(point.real))
