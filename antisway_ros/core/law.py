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
The time-optimal anti-sway control law (paper Sec. 2, Fig. 3), as a plain object.

Signal flow per sample (the paper's block diagram, with its gaps filled in):

1. **Sensors** — angle, trolley velocity, trolley position, cable length.  A non-finite
   or implausible sample is not used; the law dead-reckons over it for up to
   ``max_missing_s`` and then stops the drive (mode fault) until data returns.
2. **Load velocity** — the paper's ``psi = V - phi'`` (blocks AS, D, LVS), formed by
   :class:`~antisway_ros.core.estimator.SwayObserver` instead of a lagging
   differentiator; the cable length (sensor SLS, scale block SB) rescales the phase
   plane every sample, so the switch lines follow hoisting.
3. **Mode** — comparison of the trolley position with the braking point ``x_f``:
   start with stopping oscillations, motion without oscillation (cruise), braking with
   stopping oscillation at the end point.  Work is done in a *move frame* in which the
   target lies toward +x; moves toward -x are the mirror image.
4. **Relay** — only the sign of the velocity level is chosen.  With
   ``drive_compensation`` (default) the drive's ramp and lag are predicted exactly
   (:mod:`antisway_ros.core.planner`): the last two switches of each phase are solved
   for so that the phase point lands on the target once the drive has settled, each switch
   taken at the sample nearest its exact instant, and the braking point is predicted
   from the current state.  Far from a terminal plan the relay reads the switch line
   (``switch_line``: exact or piecewise-linear) at the drive-equivalent phase point.
   Without compensation this is the paper's law as published: the ideal relay on the
   measured phase point, a braking point computed in advance assuming no sway, and a
   dead zone at the end point.
5. **Dead zone** — the end of the start latches into cruise (hold +v_level) once within
   ``cruise_tolerance``; the end of braking stops the drive (V = 0).  A trolley that
   settles further than twice ``dead_zone_position_m`` from the target makes a short
   correcting move.

Short moves (shorter than about ``2 * 0.8128 * Vmax * tau0``) run at a lower velocity
level chosen so that start and braking meet with a short cruise in between: they end at
the target without residual sway and without overshoot.
"""

import cmath
from dataclasses import dataclass
import enum
import math
from typing import Optional, Tuple

from .config import ControllerConfig
from .drive import hold, hold_deficit, hold_response
from .errors import ParameterError
from .estimator import CableLengthFilter, SwayObserver
from .planner import DrivePhase, PhaseState
from .plant import Measurements
from .sample import REQUIRED_MEASUREMENTS, Sample
from .sample_gate import gate_settings, SampleGate
from .switch_lines import SwitchLine

__all__ = ['Mode', 'ControlOutput', 'STATE_FIELDS', 'AntiSwayController', 'Measurements',
           'Health', 'OK', 'WARN', 'ERROR']

#: Cruise time, tau0, kept between start and braking of a short move: room for the
#: braking point to absorb the drive's lag.
SHORT_MOVE_CRUISE = 0.3
#: Distance to the target, in v_level tau0, beyond which braking cannot be due yet (the
#: braking travel is about 1.2 there, twice that with the worst sway).
BRAKING_HORIZON = 4.0
#: A last switch whose residual is this small lands on the target: no other plan is
#: sought (phase-plane radius).
LANDING_RADIUS = 0.05
#: Settling manoeuvres (sway braked out, position corrected) allowed per target.
MAX_CORRECTIONS = 3
#: Largest residual (phase-plane radius) a last switch may leave; a worse one means the
#: phase point missed its last arc, and the manoeuvre goes round once more instead.
FINAL_SWITCH_RADIUS = 0.25


def nominal_braking_travel(accel: float, lag: float) -> float:
    """
    Return the travel (v_level tau0) of braking from cruise without sway.

    ``accel`` and ``lag`` are the drive's in phase-plane units; with an ideal drive this
    is THEORY.md's acos(1/4) - acos(7/8) = 0.8128.
    """
    drive = DrivePhase(accel, lag)
    cruise = drive.state(1.0, 0.0, 1.0, 1.0, 1.0)
    plan = drive.two_switch_plan(drive.switch(cruise, -1.0), 1.0, 0.0)
    if plan is None:
        return math.acos(0.25) - math.acos(0.875)
    return drive.travel(cruise, (-1.0, 1.0), plan, 0.0)


class Mode(str, enum.Enum):
    """Operating mode of the law, in the paper's vocabulary."""

    IDLE = 'idle'            # no target: drive stopped
    START = 'start'          # start with stopping oscillations
    CRUISE = 'cruise'        # motion without oscillation at +-v_level
    BRAKING = 'braking'      # braking with stopping oscillation at the end point
    SETTLED = 'settled'      # at the target inside the dead zone, drive stopped
    FAULT = 'fault'          # measurements missing too long: drive stopped

    @property
    def code(self) -> int:
        """Stable numeric code for the state vector (idle 0 ... fault 5)."""
        return list(Mode).index(self)


#: Order of the values in the controller-state vector (the ``antisway/state`` topic).
STATE_FIELDS = ('mode_code', 'psi', 'phi', 'switch_line_phi', 'braking_point_m',
                'target_position_m', 'velocity_level_mps', 'velocity_command_mps')


#: Health levels, as diagnostic_msgs/DiagnosticStatus numbers them.
OK, WARN, ERROR = 0, 1, 2


@dataclass(frozen=True)
class Health:
    """The law's status: level (OK, WARN, ERROR), a one-line message, key values."""

    level: int
    message: str
    values: Tuple[Tuple[str, str], ...] = ()


@dataclass(frozen=True)
class _Fault:
    """A latched fault: why, and whether an operator caused it (never resumes by itself)."""

    reason: str
    operator: bool = False


@dataclass(frozen=True)
class ControlOutput:
    """
    One step of the law: the command and why.

    Attributes
    ----------
    velocity_command_mps : float
        Signed velocity level, m/s: +-v_level or 0.  Never NaN.
    mode : Mode
    psi, phi : float
        The phase point the decision used (dimensionless, move frame: + = toward the
        target): with drive compensation the drive-equivalent point, else the measured one.
    switch_line_phi : float
        Ordinate of the active mode's switch line at psi (NaN when no line is active).
    braking_point_m : float
        Trolley position at which braking starts, m (NaN when not known).
    target_position_m : float
        Current target, m (NaN when idle).
    velocity_level_mps : float
        Velocity level of the current move, m/s (Vmax, lower for a short move).
    fault : str
        Why the drive is stopped, in mode fault ('' otherwise).

    """

    velocity_command_mps: float
    mode: Mode
    psi: float = math.nan
    phi: float = math.nan
    switch_line_phi: float = math.nan
    braking_point_m: float = math.nan
    target_position_m: float = math.nan
    velocity_level_mps: float = math.nan
    fault: str = ''

    def state_vector(self) -> tuple:
        """Values in STATE_FIELDS order (floats), for the state topic and bags."""
        return (float(self.mode.code), self.psi, self.phi, self.switch_line_phi,
                self.braking_point_m, self.target_position_m, self.velocity_level_mps,
                self.velocity_command_mps)


@dataclass
class _Move:
    """One move: target, direction, velocity level and the plans being followed."""

    target_m: float
    direction: float          # +1 toward +x, -1 toward -x
    level_mps: float
    plan: Optional[Tuple[float, float]] = None        # warm start of the phase's plan
    brake_plan: Optional[Tuple[float, float]] = None  # warm start of braking-from-now
    nominal: Optional[Tuple[float, float]] = None     # (cable m, nominal braking travel)
    corrections: int = 0                              # settling manoeuvres so far
    stop_only: bool = False                      # brake to rest now (new target behind)


class AntiSwayController:
    """
    The law: ``set_target(x, t)``, then ``step(measurements, t)`` every sample.

    The same object runs in the ROS node, in the simulator and in a bag replay.  Time
    ``t`` is in seconds on any clock that only moves forward.
    """

    def __init__(self, config: ControllerConfig = ControllerConfig()):
        self._config = config
        self._next_config: Optional[ControllerConfig] = None
        self.reset()

    # -- configuration -----------------------------------------------------------------
    @property
    def config(self) -> ControllerConfig:
        """Return the configuration in force."""
        return self._config

    @property
    def mode(self) -> Mode:
        """Return the current mode."""
        return self._mode

    def reconfigure(self, config: ControllerConfig) -> None:
        """
        Apply a new validated configuration.

        It takes effect at once when no move is under way, else at the end of the move
        (a velocity level or switch line must not change half way through a manoeuvre).
        """
        if not isinstance(config, ControllerConfig):
            raise ParameterError(f'reconfigure needs a ControllerConfig, got {type(config)}')
        if self._move is None:
            self._apply_config(config)
        else:
            self._next_config = config

    def _apply_config(self, config: ControllerConfig) -> None:
        self._config = config
        self._next_config = None
        self._observer.g = config.g_mps2
        self._observer.bandwidth = config.observer_bandwidth
        self._gate.reconfigure(*gate_settings(config))

    def reset(self) -> None:
        """Forget all state: no target, estimator restarted, drive assumed at rest."""
        cfg = self._config
        self._observer = SwayObserver(cfg.g_mps2, cfg.observer_bandwidth)
        self._cable = CableLengthFilter()
        self._mode = Mode.IDLE
        self._move: Optional[_Move] = None
        self._pending_target: Optional[float] = None
        self._t_prev: Optional[float] = None
        self._period = math.nan
        self._ref = 0.0            # modelled ramp-generator output, m/s
        self._command = 0.0        # last set-point sent to the drive, m/s
        self._level = 0.0          # velocity level held from now on (+-v_level or 0), m/s
        self._position = math.nan  # last trolley position, m
        self._velocity = 0.0       # last trolley velocity, m/s
        self._settling = 0.0       # |speed| the drive model still has, m/s
        self._missing_since: Optional[float] = None
        self._last_output = ControlOutput(0.0, Mode.IDLE)
        self._gate = SampleGate(*gate_settings(cfg))
        self._gate_result = None
        self._fault: Optional[_Fault] = None

    # -- targets -----------------------------------------------------------------------
    def set_target(self, position_m: float, t: float = math.nan) -> None:
        """
        Accept a new target position (m), taken up at the next step.

        Raises ParameterError if it is non-finite or outside [rail_min_m, rail_max_m].
        A target may arrive while moving: ahead of the braking point the move goes on to
        it, otherwise the load is braked to rest first and then moved to it.
        """
        self._pending_target = self._config.checked_target(position_m)

    def stop(self) -> None:
        """Cancel the target: brake to rest (or stay at rest) and go idle."""
        self._pending_target = None
        if self._move is not None:
            self._move.stop_only = True
            self._move.target_m = math.nan
            if self._mode in (Mode.START, Mode.CRUISE):
                self._mode = Mode.BRAKING
                self._move.plan = None

    # -- operator inputs and faults ----------------------------------------------------
    @property
    def fault(self) -> Optional[str]:
        """Return the reason of the latched fault, or None."""
        return None if self._fault is None else self._fault.reason

    def emergency_stop(self, reason: str = 'emergency stop requested') -> None:
        """Command 0 at once and latch a fault until :meth:`reset_fault` (never resumes)."""
        self._latch_fault(reason, operator=True)

    def reset_fault(self) -> Tuple[bool, str]:
        """
        Clear a latched fault if its cause is gone; return (cleared, message).

        The move the fault stopped is dropped: after a reset the crane waits for a new
        target.  A cause still present (a measurement still stale) refuses the reset.
        """
        if self._fault is None:
            return True, 'no fault to reset'
        gate = self._gate_result
        if gate is not None and gate.stale:
            return False, (f'fault not reset: still no usable reading of '
                           f'{", ".join(gate.stale)}')
        reason = self._fault.reason
        self._fault = None
        self._move = None
        self._pending_target = None
        self._mode = Mode.IDLE
        self._t_prev = None  # estimation restarts from the next readings
        return True, f'fault reset ({reason})'

    def health(self) -> Health:
        """Return the law's status for diagnostics (level, message, key values)."""
        gate = self._gate_result
        values = [('mode', self._mode.value), ('fault', self.fault or ''),
                  ('target_position_m', f'{self._target_or_nan():g}'),
                  ('last_command_mps', f'{self._command:g}')]
        for name, count in self._gate.rejected_counts().items():
            values.append((f'rejected {name}', str(count)))
        for name in REQUIRED_MEASUREMENTS:
            values.append((f'rate_hz {name}', f'{self._gate.rate_hz(name):.3g}'))
        if self._fault is not None:
            return Health(ERROR, f'fault: {self._fault.reason}', tuple(values))
        if gate is not None and gate.missing:
            return Health(WARN, 'waiting for ' + ', '.join(gate.missing), tuple(values))
        return Health(OK, f'mode {self._mode.value}', tuple(values))

    def _latch_fault(self, reason: str, operator: bool = False) -> ControlOutput:
        if self._fault is None or operator:
            self._fault = _Fault(reason, operator)
        self._mode = Mode.FAULT
        self._command = self._level = 0.0
        out = ControlOutput(0.0, Mode.FAULT, target_position_m=self._target_or_nan(),
                            fault=self._fault.reason)
        self._last_output = out
        return out

    # -- the sample loop ---------------------------------------------------------------
    def step(self, sample: Sample, t: float) -> ControlOutput:
        """
        Advance to control time t (s) with the latest readings and return the command.

        The sample gate (:mod:`antisway_ros.core.sample_gate`) checks every reading; a
        required measurement without a usable reading beyond its staleness limit is a
        fault: command 0, mode fault, latched until :meth:`reset_fault` (with
        ``auto_resume`` the move resumes once readings are back).  A clock jump restarts
        estimation and the move from the measured state.  A
        :class:`~antisway_ros.core.plant.Measurements` is taken as readings all at t.
        """
        if isinstance(sample, Measurements):
            sample = Sample.at(t, sample.sway_angle_rad, sample.trolley_velocity_mps,
                               sample.trolley_position_m, sample.cable_length_m)
        gate = self._gate_result = self._gate.check(sample, t)
        if gate.clock_jump_s != 0.0:
            self._t_prev = None  # cannot predict across it: estimate and plan anew
        if self._fault is not None:
            if self._fault.operator or not self._config.auto_resume or gate.stale:
                return self._latch_fault(self._fault.reason)
            self._fault = None
            self._resume()
        if gate.stale:
            return self._latch_fault('no usable reading of ' + ', '.join(gate.stale))
        if gate.missing:
            out = ControlOutput(0.0, Mode.IDLE, target_position_m=self._target_or_nan())
            self._last_output = out
            return out
        values = [gate.readings[name].value for name in REQUIRED_MEASUREMENTS]
        return self._step_measurements(Measurements(*values), t)

    def _step_measurements(self, measurements: Measurements, t: float) -> ControlOutput:
        cfg = self._config
        if self._t_prev is not None and not t > self._t_prev:
            return self._last_output  # no time has passed: nothing new to decide
        dt = math.nan if self._t_prev is None else t - self._t_prev
        # A step longer than the bridging time (and than a few sample periods, for slow
        # sample rates) cannot be predicted across; NaN (the first sample) counts too.
        period = self._period if self._period > 0 else 0.0
        longest = max(cfg.measurement_timeout_s, 0.05, 2.5 * period)
        gap = not (dt <= longest)
        vel_pred, v_mean = self._velocity, self._velocity
        if not gap:
            self._period = dt if math.isnan(self._period) else 0.9 * self._period + 0.1 * dt
            # The drive held the last command since the previous sample.
            a, lag = cfg.drive_accel_limit_mps2, cfg.drive_lag_s
            owed = hold_deficit(a, lag, self._ref, self._velocity, self._command)
            self._ref, vel_pred = hold(a, lag, self._ref, self._velocity, self._command, dt)
            self._settling = abs(vel_pred)  # the model's speed: noise-free, unlike a sample
            owed -= hold_deficit(a, lag, self._ref, vel_pred, self._command)
            v_mean = self._command - owed / dt
        self._t_prev = t

        if self._sample_usable(measurements):
            resume = self._mode is Mode.FAULT or (gap and self._move is not None)
            self._missing_since = None
            self._estimate(measurements, None if gap else dt, v_mean, vel_pred)
            if resume:
                self._resume()
        else:
            if self._missing_since is None:
                self._missing_since = t
            if gap:
                return self._latch_fault('measurements unusable')
            self._dead_reckon(dt, vel_pred, v_mean)

        out = self._decide()
        self._command = out.velocity_command_mps
        self._last_output = out
        return out

    # -- estimation --------------------------------------------------------------------
    def _sample_usable(self, m: Measurements) -> bool:
        cfg = self._config
        values = (m.sway_angle_rad, m.trolley_velocity_mps, m.trolley_position_m,
                  m.cable_length_m)
        try:
            if not all(math.isfinite(float(v)) for v in values):
                return False
        except (TypeError, ValueError):
            return False
        return cfg.cable_min_m <= m.cable_length_m <= cfg.cable_max_m

    def _estimate(self, m: Measurements, dt: Optional[float], v_mean: float,
                  v_end: float) -> None:
        """
        Fold a good sample in; ``dt`` None after a gap too long to predict across.

        The observer's input is the trolley's mean velocity over the step: the drive
        model's (``v_mean``, m/s, from the velocity measured at the step's start), plus
        half the model's miss at its end (``v_end`` against the measurement), so a
        drive that differs from its model still enters with its measured speed.
        """
        if dt is None:
            self._cable = CableLengthFilter()
            self._cable.update(m.cable_length_m, 0.0)
            self._observer.reset(m.sway_angle_rad, m.trolley_velocity_mps)
            self._ref = m.trolley_velocity_mps  # the drive's state is only known as measured
        else:
            length, rate = self._cable.update(m.cable_length_m, dt)
            v_mean += 0.5 * (m.trolley_velocity_mps - v_end)
            self._observer.update(m.sway_angle_rad, v_mean, length, rate, dt)
        self._position = m.trolley_position_m
        self._velocity = m.trolley_velocity_mps

    def _dead_reckon(self, dt: float, vel_pred: float, v_mean: float) -> None:
        """Bridge a missing sample with the drive model and the observer's prediction."""
        self._position += v_mean * dt
        self._observer.predict_only(v_mean, self._cable.length, self._cable.rate, dt)
        self._velocity = vel_pred

    def _resume(self) -> None:
        """Good data after a fault: restart the current move from the measured state."""
        self._ref = self._velocity
        target = self._pending_target
        if target is None and self._move is not None and not self._move.stop_only:
            target = self._move.target_m
        self._move = None
        self._mode = Mode.IDLE
        self._pending_target = target

    def _target_or_nan(self) -> float:
        if self._pending_target is not None:
            return self._pending_target
        return self._move.target_m if self._move is not None else math.nan

    # -- phase plane -------------------------------------------------------------------
    def _units(self, level_mps: float):
        """Return (tau0 s, DrivePhase) for the velocity level and current cable length."""
        cfg = self._config
        tau0 = math.sqrt(self._cable.length / cfg.g_mps2)
        if cfg.drive_compensation:
            drive = DrivePhase(cfg.drive_accel_limit_mps2 * tau0 / level_mps,
                               cfg.drive_lag_s / tau0)
        else:
            drive = DrivePhase(math.inf, 0.0)
        return tau0, drive

    def _phase_state(self, move: _Move, drive: DrivePhase) -> PhaseState:
        """Equivalent state in the move frame and units of the move's velocity level."""
        s, v = move.direction, move.level_mps
        length = self._cable.length
        psi = s * self._observer.v_load / v
        phi = -s * self._observer.theta * math.sqrt(self._config.g_mps2 * length) / v
        level = s * self._level / v
        if self._config.drive_compensation:
            return drive.state(psi, phi, s * self._velocity / v, s * self._ref / v, level)
        # The paper's relay sees the measured phase point as if the drive were ideal.
        return PhaseState(complex(psi - level, phi), level, level, level)

    @staticmethod
    def _reversal_response(drive: DrivePhase) -> complex:
        """Return the drive's complex response to a full reversal from a settled +1 (H2)."""
        return hold_response(drive.accel, drive.lag, 1.0, 1.0, -1.0) / -2.0

    def _decision_point(self, st: PhaseState, drive: DrivePhase) -> complex:
        """
        Drive-equivalent phase point in which the reversals are ideal.

        Dividing the equivalent state by the reversal response H2 makes the drive's
        +-1 reversals (from a settled drive) continuous, so the ideal lines apply.
        """
        if st.level == 0.0:
            return st.point
        return st.level + st.zc / self._reversal_response(drive)

    def _braking_line(self, drive: DrivePhase) -> SwitchLine:
        kind = self._config.switch_line
        if not self._config.drive_compensation:
            return SwitchLine(kind, 'braking')
        # The final stop (a step of 1) settles sooner than a reversal (a step of 2), so
        # in the decision plane the last arcs end at +-eps, on circles of radius |1-eps|.
        h1 = hold_response(drive.accel, drive.lag, 1.0, 1.0, 0.0) / -1.0
        eps = 1.0 - h1 / self._reversal_response(drive)
        return SwitchLine(kind, 'braking', radius=min(2.0, max(1.0, abs(1.0 - eps))))

    # -- decisions ---------------------------------------------------------------------
    def _decide(self) -> ControlOutput:
        self._take_pending_target()
        move = self._move
        if move is None:
            mode = Mode.SETTLED if self._mode is Mode.SETTLED else Mode.IDLE
            self._mode = mode
            self._level = 0.0
            return ControlOutput(0.0, mode, target_position_m=self._target_or_nan())
        if self._mode is Mode.SETTLED:
            return self._settle(move)
        tau0, drive = self._units(move.level_mps)
        step = (self._period if math.isfinite(self._period) else 0.01) / tau0
        st = self._phase_state(move, drive)
        if self._mode is Mode.START:
            switch, line_kind = self._decide_start(move, st, drive, step), 'start'
        elif self._mode is Mode.CRUISE:
            switch, line_kind = (1.0, None), None
        else:
            switch, line_kind = self._decide_braking(move, st, drive, step), 'braking'
        braking_point = self._braking_point(move, st, drive, tau0)
        if self._mode in (Mode.START, Mode.CRUISE):
            ahead = move.direction * (braking_point - self._position) / (move.level_mps * tau0)
            when = self._due(ahead, step)
            if when is not None:
                self._mode, switch, line_kind = Mode.BRAKING, (-1.0, when), 'braking'
                # The braking point came from this very plan: it seeds the braking.
                plan = move.brake_plan
                move.plan = None if plan is None else (plan[0] - step, plan[1])
        level, when = switch
        set_point = self._timed_set_point(move, level, None if when is None else when / step,
                                          step * tau0)
        self._level = move.direction * level * move.level_mps
        if self._mode is Mode.SETTLED:
            return self._settle(move, set_point)
        point = self._decision_point(st, drive)
        line_phi = math.nan
        if line_kind is not None:
            line = (SwitchLine(self._config.switch_line, 'start') if line_kind == 'start'
                    else self._braking_line(drive))
            line_phi = line.phi_f(point.real)
        return ControlOutput(set_point, self._mode, point.real, point.imag, line_phi,
                             braking_point, move.target_m, move.level_mps)

    def _sway_amplitude_m(self, tau0: float) -> float:
        """Return the estimated sway amplitude, m, as a load displacement (trolley at rest)."""
        offset = self._cable.length * math.sin(self._observer.theta)
        return math.hypot(offset, (self._observer.v_load - self._velocity) * tau0)

    def _due(self, when: float, step: float) -> Optional[float]:
        """
        Return the in-sample time of a switch due ``when`` (tau0) from now, or None.

        With sub-sample switching a switch due before the next sample is timed inside
        this one; otherwise it falls on the nearest sample.
        """
        if self._config.subsample_switching:
            return max(when, 0.0) if when < step else None
        return 0.0 if when <= 0.5 * step else None

    def _timed_set_point(self, move: _Move, level: float, fraction: Optional[float],
                         period_s: float) -> float:
        """
        Return the set-point, m/s, that switches the drive at ``fraction`` of this sample.

        The drive's ramp generator turns a set-point into a speed at its acceleration
        limit, so a switch between two samples cannot be commanded as +-Vmax.  One
        intermediate set-point, the ramp output the exact switch would have reached by
        the next sample, puts the drive where the timed switch would (the ramp's path
        inside the sample differs by a second-order amount).  Only the switching
        sample carries it; all others are +-v_level or 0.
        """
        new = move.direction * level * move.level_mps
        old = self._level
        if new == old or not fraction:
            return new
        cfg = self._config
        a, lag = cfg.drive_accel_limit_mps2, cfg.drive_lag_s
        fraction = min(fraction, 1.0)
        ref, vel = hold(a, lag, self._ref, self._velocity, old, fraction * period_s)
        ref, vel = hold(a, lag, ref, vel, new, (1.0 - fraction) * period_s)
        if not math.isinf(a):
            return ref
        if lag > 0.0:
            decay = math.exp(-period_s / lag)
            return (vel - self._velocity * decay) / (1.0 - decay)
        return fraction * old + (1.0 - fraction) * new

    def _take_pending_target(self) -> None:
        target = self._pending_target
        if target is None:
            return
        move = self._move
        if move is None or self._mode is Mode.SETTLED:
            self._pending_target = None
            self._start_move(target)
            return
        if move.stop_only:
            return  # a braking to rest is under way; the target starts after it
        same_way = (target - self._position) * move.direction > 0
        if same_way and self._mode in (Mode.START, Mode.CRUISE):
            tau0, drive = self._units(move.level_mps)
            st = self._phase_state(move, drive)
            stop_at = self._stopping_position(move, st, drive, tau0)
            if (target - stop_at) * move.direction >= 0:
                move.target_m = target  # still ahead of where braking now would stop
                self._pending_target = None
                return
        # Behind the stopping point or the other way: brake to rest first.
        move.stop_only = True
        if self._mode in (Mode.START, Mode.CRUISE):
            self._mode = Mode.BRAKING
            move.plan = None

    def _start_move(self, target: float) -> None:
        if self._next_config is not None:
            self._apply_config(self._next_config)
        cfg = self._config
        distance = abs(target - self._position)
        if distance <= cfg.dead_zone_position_m:
            self._move = _Move(target, 1.0 if target >= self._position else -1.0, cfg.v_max_mps)
            self._mode = Mode.SETTLED
            return
        direction = 1.0 if target > self._position else -1.0
        level = self._velocity_level(distance)
        self._move = _Move(target, direction, level)
        self._mode = Mode.START

    def _velocity_level(self, distance: float) -> float:
        """
        Velocity level, m/s, for a move of ``distance`` (m).

        Vmax if the move is long enough for start, a short cruise and braking at Vmax;
        otherwise the level at which they exactly fit (a fixed point: the drive's
        effect on the travel depends weakly on the level).
        """
        cfg = self._config
        level = cfg.v_max_mps
        for _ in range(4):
            tau0, drive = self._units(level)
            need = self._full_move_travel(drive) * level * tau0
            if need <= distance and level == cfg.v_max_mps:
                return level
            level = min(cfg.v_max_mps, level * distance / need)
        return level

    def _full_move_travel(self, drive: DrivePhase) -> float:
        """Travel (v_level tau0) of start from rest + SHORT_MOVE_CRUISE + braking."""
        rest = drive.state(0.0, 0.0, 0.0, 0.0, 0.0)
        up = drive.switch(rest, 1.0)
        plan = drive.two_switch_plan(up, -1.0, 1.0) or (math.acos(0.25), math.acos(0.875))
        cruise = drive.hold(drive.run(up, (1.0, -1.0), plan, 1.0), SHORT_MOVE_CRUISE)
        bplan = (drive.two_switch_plan(drive.switch(cruise, -1.0), 1.0, 0.0)
                 or (math.acos(0.875), math.acos(0.25)))
        return drive.travel(rest, (1.0, -1.0, 1.0, -1.0, 1.0),
                            (plan[0], plan[1], SHORT_MOVE_CRUISE, bplan[0], bplan[1]), 0.0)

    def _stopping_position(self, move: _Move, st: PhaseState, drive: DrivePhase,
                           tau0: float) -> float:
        """Trolley position, m, where braking begun now would end."""
        travel = self._braking_travel(move, st, drive) * move.level_mps * tau0
        return self._position + move.direction * travel

    def _braking_travel(self, move: _Move, st: PhaseState, drive: DrivePhase) -> float:
        """Travel (v_level tau0) of braking begun now from this state."""
        if not self._config.drive_compensation:
            # The paper: braking distance computed in advance, no sway assumed.
            return nominal_braking_travel(math.inf, 0.0)
        plan = drive.two_switch_plan(drive.switch(st, -1.0), 1.0, 0.0, guess=move.brake_plan)
        move.brake_plan = plan  # it drifts slowly in cruise: the next sample's warm start
        if plan is None:
            return nominal_braking_travel(drive.accel, drive.lag)
        return drive.travel(st, (-1.0, 1.0), plan, 0.0)

    def _braking_point(self, move: _Move, st: PhaseState, drive: DrivePhase,
                       tau0: float) -> float:
        if self._mode not in (Mode.START, Mode.CRUISE) or math.isnan(move.target_m):
            return math.nan
        unit = move.level_mps * tau0
        if abs(move.target_m - self._position) > BRAKING_HORIZON * unit:
            # Far from the target the braking point is only reported: the nominal one
            # (from cruise without sway) will do, refreshed as the cable length changes.
            length = self._cable.length
            if move.nominal is None or abs(move.nominal[0] - length) > 0.005 * length:
                move.nominal = (length, nominal_braking_travel(drive.accel, drive.lag))
            travel = move.nominal[1]
        else:
            travel = self._braking_travel(move, st, drive)
        return move.target_m - move.direction * travel * unit

    def _relay(self, mode: str, st: PhaseState, drive: DrivePhase, step: float) -> float:
        """Apply the paper's comparator to the decision point, read half a sample ahead."""
        line = (SwitchLine(self._config.switch_line, 'start') if mode == 'start'
                else self._braking_line(drive))
        point = self._decision_point(st, drive)
        if self._config.drive_compensation and st.level != 0.0:
            # Switching at the sample nearest the crossing, not the one after it.
            point = st.level + (point - st.level) * cmath.exp(-0.5j * step)
        return line.relay(point.real, point.imag)

    # The decisions return (level, when): the level to hold from now on, and the time
    # (tau0) into this sample at which to switch to it, or None for "no switch now".
    def _decide_start(self, move: _Move, st: PhaseState, drive: DrivePhase,
                      step: float) -> Tuple[float, Optional[float]]:
        cfg = self._config
        if st.level == 1.0 and abs(st.zc) <= cfg.cruise_tolerance:
            self._mode = Mode.CRUISE
            return 1.0, None
        if not cfg.drive_compensation:
            # The paper's dead zone: within the tolerance of (1, 0), on whichever arc, the
            # start is over.
            if abs(st.point - 1.0) <= cfg.cruise_tolerance:
                self._mode = Mode.CRUISE
                return 1.0, 0.0
            return self._relay('start', st, drive, step), 0.0
        decision = self._terminal(move, st, drive, step, 1.0)
        if decision is None:
            return self._relay('start', st, drive, step), 0.0
        level, at, residual = decision
        if level == 1.0 and at is not None and residual <= cfg.cruise_tolerance:
            self._mode = Mode.CRUISE
        return level, at

    def _decide_braking(self, move: _Move, st: PhaseState, drive: DrivePhase,
                        step: float) -> Tuple[float, Optional[float]]:
        cfg = self._config
        if not cfg.drive_compensation:
            tau0 = math.sqrt(self._cable.length / cfg.g_mps2)
            radius = max(cfg.dead_zone_sway_m / (move.level_mps * tau0), 1.5 * step)
            if st.level != 0.0 and abs(st.point) <= radius:
                self._mode = Mode.SETTLED
                return 0.0, 0.0
            return self._relay('braking', st, drive, step), 0.0
        decision = self._terminal(move, st, drive, step, 0.0)
        if decision is None:
            return self._relay('braking', st, drive, step), 0.0
        level, at, _ = decision
        if level == 0.0:
            self._mode = Mode.SETTLED
        return level, at

    def _terminal(self, move: _Move, st: PhaseState, drive: DrivePhase, step: float,
                  final: float) -> Optional[Tuple[float, Optional[float], float]]:
        """
        Decide from the terminal plans of a phase ending at level ``final``.

        Two candidates: the last switch to ``final`` from the current arc (its best
        moment), and the two-switch plan through the other level.  The one that ends
        the phase sooner wins; a last arc that clearly lands (small residual, within
        half a period) is taken without solving the plan.  Returns (level to hold, time
        into this sample to switch or None, residual of a last switch), or None when
        neither exists (the relay decides).
        """
        c = st.level
        if c == 0.0:
            return None
        last = None
        if c != final:
            when, residual = drive.best_final_switch(st, final, FINAL_SWITCH_RADIUS)
            if residual <= FINAL_SWITCH_RADIUS:
                last = (when, residual)
        plan = None
        if -c != final and not (last is not None and last[1] <= LANDING_RADIUS
                                and last[0] <= math.pi):
            plan = drive.two_switch_plan(st, -c, final, guess=move.plan)
        if plan is not None and (last is None or plan[0] + plan[1] < last[0]):
            at = self._due(plan[0], step)
            move.plan = (plan[0] - step, plan[1]) if at is None else None
            return (c, None, math.nan) if at is None else (-c, at, math.nan)
        move.plan = None
        if last is None:
            return None
        at = self._due(last[0], step)
        return (c, None, last[1]) if at is None else (final, at, last[1])

    def _settle(self, move: _Move, set_point: float = 0.0) -> ControlOutput:
        """
        At rest at the end point: hold 0, and correct what the dead zone does not accept.

        A residual sway over twice ``dead_zone_sway_m`` (left by a wrong cable-length
        reading, say) is braked out at a velocity level that puts it on the braking
        line's scale; then a position error over twice ``dead_zone_position_m`` makes a
        short correcting move.  At most MAX_CORRECTIONS such manoeuvres per target, so
        sensor noise above the dead zone cannot keep the crane busy.
        """
        cfg = self._config
        self._level = 0.0
        if move.stop_only:
            # Braked to rest for a new target (or a stop request): go on from here.
            self._move = None
            self._mode = Mode.IDLE if self._pending_target is None else Mode.SETTLED
            if self._pending_target is not None:
                self._take_pending_target()
                return self._decide()
            return ControlOutput(set_point, Mode.IDLE)
        error = move.target_m - self._position
        # The drive has stopped when its ramp is at 0 and its lag has decayed: a
        # manoeuvre started earlier would see the stop's own transient as sway.
        drive_at_rest = self._ref == 0.0 and self._settling < 0.002 * move.level_mps
        # The paper's law as published ends in its dead zone; the corrections are ours.
        if drive_at_rest and move.corrections < MAX_CORRECTIONS and cfg.drive_compensation:
            tau0 = math.sqrt(self._cable.length / cfg.g_mps2)
            amplitude = self._sway_amplitude_m(tau0)
            if amplitude > 2.0 * cfg.dead_zone_sway_m:
                level = min(cfg.v_max_mps, amplitude / tau0)
                self._move = _Move(move.target_m, move.direction, level,
                                   corrections=move.corrections + 1)
                self._mode = Mode.BRAKING
                return self._decide()
            if abs(error) > 2.0 * cfg.dead_zone_position_m:
                self._move = None
                self._start_move(move.target_m)
                if self._move is not None:
                    self._move.corrections = move.corrections + 1
                return self._decide()
        if self._next_config is not None and drive_at_rest:
            self._apply_config(self._next_config)
        return ControlOutput(set_point, Mode.SETTLED, target_position_m=move.target_m,
                             velocity_level_mps=move.level_mps)
