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

The data path of one control step, a module each:

1. **Sample gate** (:mod:`~antisway_ros.core.sample_gate`) — every reading checked once:
   finite, plausible, fresh by its own sensor's rate; a clock jump noticed.  The one
   fault detector: a stale measurement latches a fault (command 0) until
   :meth:`AntiSwayController.reset_fault` (``auto_resume`` resumes by itself).
2. **Estimator and drive tracker** (:mod:`~antisway_ros.core.estimator`,
   :mod:`~antisway_ros.core.drive_tracker`) — the state now from readings of their own
   ages (latency compensated), the drive's state from the commands sent, the drive's
   parameters identified from its measured speed.
3. **Mode machine** (:mod:`~antisway_ros.core.modes`) — idle, start, cruise, braking,
   regulating, settled, fault; one transition table; a watchdog per mode.
4. **Terminal planner** (:mod:`~antisway_ros.core.three_phase` on
   :mod:`~antisway_ros.core.planner`) — the last switches of start and braking solved
   for the identified drive, the braking point predicted from the current state; the
   **terminal regulator** (:mod:`~antisway_ros.core.regulator`) brings in what a plan
   missed.  ``drive_compensation: false`` is the paper's relay as published
   (:mod:`~antisway_ros.core.paper_relay`).
5. **Command** (:mod:`~antisway_ros.core.command`) — the switch timed inside its sample,
   the rail guard.

The same object runs in the ROS node, in the simulator and in a bag replay; time ``t`` is
in seconds on the control clock.
"""

from dataclasses import dataclass, replace
import math
import time
from typing import List, Optional, Tuple

import numpy as np

from .command import rail_guard, timed_set_point
from .config import ControllerConfig
from .drive import Drive, DriveModel
from .errors import ParameterError, TargetRefused
from .estimator import Estimate, Estimator
from .latency_tracker import LatencyTracker, PositionLatencyTracker
from .modes import (ControlOutput, ERROR, Health, Mode, ModeMachine, OK, STATE_FIELDS,
                    WARN)
from .motion_plan import CraneState, MotionPlan, Planner, PlanRequest
from .paper_relay import PaperRelay
from .plant import Measurements
from .regulator import TerminalRegulator
from .sample import REQUIRED_MEASUREMENTS, Sample
from .sample_gate import gate_settings, SampleGate
from .three_phase import Decision, HOIST_DEADBAND_MPS, Move, ThreePhase

__all__ = ['Mode', 'ControlOutput', 'STATE_FIELDS', 'AntiSwayController', 'Measurements',
           'Health', 'OK', 'WARN', 'ERROR']

#: Position error, m, beyond which a miss is corrected by a new move, not the regulator
#: (in units of the move's level times tau0).
CORRECTING_MOVE_UNITS = 0.5
#: Planned correcting moves after a planned move on an S-curve drive, before the
#: regulator takes what is left.
MAX_PLANNED_CORRECTIONS = 2
#: An identified extra angle latency below this, s, is taken as none (the fit's noise).
LATENCY_MIN_S = 0.01
#: Time, s, the load must stay inside the dead zone before the regulator lets go.
SETTLE_HOLD_S = 0.3
#: The drive counts as at rest below this fraction of the velocity level.
AT_REST_FRACTION = 0.002
#: A planned motion is re-planned from the measured state when the trolley is this far
#: from its planned position, m, or the load's sway this far from the planned sway
#: (amplitude of the difference), m; a hook with a rigged load: its slow mode, beyond
#: the noise of its estimate (p90 10 mm measured) ...
REPLAN_POSITION_M = 0.005
REPLAN_SWAY_M = 0.005
REPLAN_SWAY_RIGGED_M = 0.02
#: ... unless less than this is left of it after the re-plan's delay, s (the terminal
#: regulator takes what is left).
REPLAN_MIN_REMAINING_S = 1.0
#: A re-plan for a small drift (under three times the limits above) that would arrive
#: this much later than the plan it replaces, s, is not taken (the regulator brings in
#: the drift for less), and the drift allowed doubles for the rest of the motion:
#: correcting a small miss late in a move with a whole new manoeuvre only chases the
#: noise.
REPLAN_MAX_DELAY_S = 0.3
#: A single pendulum's drift is judged on the errors averaged over this time
#: constant, s: the sway estimate's own noise (its rate part; 2-5 mm with spikes of
#: 6-8 mm on a 20 m cable) re-planned from single samples, each plan from a noisy state
#: 0.1-0.2 s longer.
REPLAN_FILTER_S = 0.1
#: Under a sway limit the speed held while the first plan is made sways the load by at
#: most this fraction of the limit.
HAND_OVER_SWAY = 0.5


@dataclass(frozen=True)
class _Fault:
    """A latched fault: why, and whether an operator caused it (never resumes by itself)."""

    reason: str
    operator: bool = False


def _drive_model(config: ControllerConfig) -> DriveModel:
    """Return the drive of the data sheet (the configuration)."""
    return DriveModel(lag_s=config.drive_lag_s, accel_limit_mps2=config.drive_accel_limit_mps2,
                      jerk_limit_mps3=config.drive_jerk_limit_mps3)


class AntiSwayController:
    """
    The law: ``set_target(x, t)``, then ``step(sample, t)`` every control period.

    Operator inputs: :meth:`stop` (controlled stop), :meth:`emergency_stop` (0 at once,
    latched), :meth:`reset_fault`; :meth:`health` for diagnostics.
    """

    def __init__(self, config: ControllerConfig = ControllerConfig(), planning: str = 'inline'):
        if not isinstance(config, ControllerConfig):
            raise ParameterError(f'AntiSwayController needs a ControllerConfig, got '
                                 f'{type(config)}')
        self._config = config
        self._next_config: Optional[ControllerConfig] = None
        self._planner = Planner(planning)
        self.reset()

    def close(self) -> None:
        """Stop the planner's worker thread (a ``'thread'`` planner); the law stays usable."""
        self._planner.close()

    @property
    def plan_times_s(self) -> Tuple[float, ...]:
        """Return the wall time of every minimum-time plan computed so far, s."""
        return tuple(self._planner.planning_times_s)

    @property
    def planning_in_step_s(self) -> float:
        """Return the wall time the last step spent computing a plan inline, s (else 0)."""
        return self._planning_in_step_s

    # -- configuration -----------------------------------------------------------------
    @property
    def config(self) -> ControllerConfig:
        """Return the configuration in force."""
        return self._config

    @property
    def mode(self) -> Mode:
        """Return the current mode."""
        return self._machine.mode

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
        old = self._config
        self._config = config
        self._next_config = None
        if (old.angle_latency_s, old.position_latency_s, old.latency_identification) != (
                config.angle_latency_s, config.position_latency_s,
                config.latency_identification):
            self._latency = LatencyTracker(config.g_mps2)
            self._position_latency = PositionLatencyTracker()
        self._gate.reconfigure(*self._gate_settings())
        self._strategy = self._make_strategy(config)
        self._regulator = TerminalRegulator(config.g_mps2, config.v_max_mps)
        self._estimator.observer.g = config.g_mps2
        self._estimator.observer.bandwidth = config.observer_bandwidth
        if (_drive_model(old) != _drive_model(config) or old.g_mps2 != config.g_mps2
                or old.drive_identification != config.drive_identification
                or (old.rigging_length_m, old.rigging_mass_ratio)
                != (config.rigging_length_m, config.rigging_mass_ratio)):
            # A new data sheet: identification starts again from it.
            self._estimator = self._make_estimator(config)

    def _gate_settings(self):
        """Return the gate's settings: the configuration's, the identified latency added."""
        limits, latencies, timeout = gate_settings(self._config)
        for name in ('sway_angle_rad', 'sway_rate_radps'):
            latencies[name] = latencies.get(name, 0.0) + self._latency.extra_s
        latencies['trolley_position_m'] = (latencies.get('trolley_position_m', 0.0)
                                           + self._position_latency.extra_s)
        return limits, latencies, timeout

    @property
    def identified_angle_latency_s(self) -> float:
        """Return the angle latency identified beyond ``angle_latency_s``, s (0: none)."""
        return self._latency.extra_s

    @property
    def identified_position_latency_s(self) -> float:
        """Return the position latency identified beyond ``position_latency_s``, s."""
        return self._position_latency.extra_s

    def _track_latency(self, readings, est: Estimate, t: float) -> None:
        """Feed the latency identification; apply its result once it is there."""
        self._track_position_latency(readings['trolley_position_m'], t)
        lt = self._latency
        if lt.done:
            return
        angle, speed = readings['sway_angle_rad'], readings['trolley_velocity_mps']
        if angle.new:
            lt.angle(angle.measured_s, angle.value)
        if speed.new:
            lt.velocity(speed.measured_s, speed.value)
        if abs(est.cable_rate_mps) > HOIST_DEADBAND_MPS:
            lt.cancel()  # the answer is computed for a steady cable
            return
        extra = lt.update(t)
        if extra is None:
            return
        if extra < LATENCY_MIN_S:
            lt.extra_s = 0.0  # within the fit's noise: the configuration stands
            return
        self._gate.reconfigure(*self._gate_settings())
        self._note(f'angle readings {extra * 1000:.0f} ms later than configured '
                   f'(angle_latency_s {self._config.angle_latency_s:g} s): compensated')

    def _track_position_latency(self, position, t: float) -> None:
        pt = self._position_latency
        before, self._latency_t = self._latency_t, t
        if pt.done:
            return
        tracker = self._estimator.tracker
        if before is not None and t > before:
            pt.step(t, tracker.travel(before, t), tracker.state_at(t)[2])
        if position.new:
            pt.position(position.measured_s, position.value)
        extra = pt.update(t, self._config.v_max_mps)
        if extra is None:
            return
        if extra < LATENCY_MIN_S:
            pt.extra_s = 0.0
            return
        self._gate.reconfigure(*self._gate_settings())
        self._note(f'position readings {extra * 1000:.0f} ms later than configured '
                   f'(position_latency_s {self._config.position_latency_s:g} s): compensated')

    @staticmethod
    def _make_strategy(config: ControllerConfig) -> ThreePhase:
        return ThreePhase(config) if config.drive_compensation else PaperRelay(config)

    @staticmethod
    def _make_estimator(config: ControllerConfig) -> Estimator:
        return Estimator(config.g_mps2, config.observer_bandwidth, _drive_model(config),
                         identify=config.drive_compensation and config.drive_identification,
                         rigging_length_m=config.rigging_length_m,
                         rigging_mass_ratio=config.rigging_mass_ratio)

    def reset(self) -> None:
        """Forget all state: no target, no fault, estimation restarted, identification too."""
        cfg = self._config
        self._latency = LatencyTracker(cfg.g_mps2)
        self._position_latency = PositionLatencyTracker()
        self._latency_t: Optional[float] = None
        self._gate = SampleGate(*self._gate_settings())
        self._estimator = self._make_estimator(cfg)
        self._strategy = self._make_strategy(cfg)
        self._regulator = TerminalRegulator(cfg.g_mps2, cfg.v_max_mps)
        self._machine = ModeMachine()
        self._move: Optional[Move] = None
        self._pending_target: Optional[float] = None
        self._fault: Optional[_Fault] = None
        self._gate_result = None
        self._estimate: Optional[Estimate] = None
        self._t_prev: Optional[float] = None
        self._period = math.nan
        self._level = 0.0          # level held from now on (+-v_level or 0), m/s
        self._command = 0.0        # last set-point sent to the drive, m/s
        self._t_command = math.nan  # when it was sent, s
        self._drive_at_command = None  # the drive state it was sent from
        self._in_zone_since: Optional[float] = None
        self._drift_since: Optional[float] = None
        self._phase_began = False
        self._notes: List[str] = []
        self._rail_stops = 0
        self._last_output = ControlOutput(0.0, Mode.IDLE)
        self._stop_after_restart: Optional[Mode] = None
        self._planner.cancel()
        self._motion: Optional[MotionPlan] = None
        self._plan_held = math.nan    # set-point a hand-over request assumes, m/s
        self._drive_committed = False
        self._planning_in_step_s = 0.0

    # -- targets and operator inputs ---------------------------------------------------
    def set_target(self, position_m: float, t: float = math.nan) -> None:
        """
        Accept a new target position (m), taken up at the next step.

        Raises ParameterError if it is non-finite or outside [rail_min_m, rail_max_m],
        and TargetRefused while a fault is latched that only :meth:`reset_fault` clears
        (a target kept then would be dropped by the reset, after being taken).  A target
        may arrive while moving: ahead of where braking now would stop the move goes on
        to it, otherwise the load is braked to rest first and then moved.
        """
        position_m = self._config.checked_target(position_m)
        fault = self._fault
        if fault is not None and (fault.operator or not self._config.auto_resume):
            raise TargetRefused(f'a fault is latched ({fault.reason}): reset_fault first')
        self._pending_target = position_m

    def stop(self) -> None:
        """Cancel the target: brake to rest without sway (or stay at rest) and go idle."""
        self._pending_target = None
        move = self._move
        if move is not None:
            move.stop_only = True
            move.target_m = math.nan

    def emergency_stop(self, reason: str = 'emergency stop requested') -> None:
        """Command 0 at once and latch a fault until :meth:`reset_fault` (never resumes)."""
        self._latch_fault(reason, math.nan, operator=True)

    @property
    def fault(self) -> Optional[str]:
        """Return the reason of the latched fault, or None."""
        return None if self._fault is None else self._fault.reason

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
        self._machine.transition('cleared', self._t_prev or 0.0)
        self._estimator.restart()
        return True, f'fault reset ({reason})'

    def health(self) -> Health:
        """Return the law's status for diagnostics: level, message and key values."""
        machine, est = self._machine, self._estimate
        values = [('mode', machine.mode.value), ('fault', self.fault or ''),
                  ('target_position_m', f'{self._target_or_nan():g}'),
                  ('last_command_mps', f'{self._command:g}')]
        if est is not None:
            d = est.drive_estimate
            values += [('identified accel_limit_mps2', f'{d.accel_limit_mps2:.4g}'),
                       ('identified jerk_limit_mps3', f'{d.jerk_limit_mps3:.4g}'),
                       ('identified lag_s', f'{d.lag_s:.4g}'),
                       ('identification windows', str(d.windows)),
                       ('sway_amplitude_m', f'{est.sway_amplitude_m:.4f}')]
        for name, count in self._gate.rejected_counts().items():
            values.append((f'rejected {name}', str(count)))
        for name in REQUIRED_MEASUREMENTS:
            values.append((f'rate_hz {name}', f'{self._gate.rate_hz(name):.4g}'))
        values.append(('rail guard stops', str(self._rail_stops)))
        if self._notes:
            values.append(('last event', self._notes[-1]))
        if self._fault is not None:
            return Health(ERROR, f'fault: {self._fault.reason}', tuple(values))
        move = self._move
        if move is not None and self._t_prev is not None and machine.mode is not Mode.SETTLED:
            elapsed = self._t_prev - move.started_s
            values.append(('move time s', f'{elapsed:.2f} of {move.budget_s:.2f} budgeted'))
            if elapsed > 2.0 * move.budget_s:
                return Health(ERROR, f'move to {move.target_m:g} m not settled after '
                              f'{elapsed:.1f} s (budget {move.budget_s:.1f} s)', tuple(values))
            if elapsed > move.budget_s:
                return Health(WARN, f'move to {move.target_m:g} m over its time budget '
                              f'({elapsed:.1f} of {move.budget_s:.1f} s)', tuple(values))
        gate = self._gate_result
        if gate is not None and gate.missing:
            return Health(WARN, 'waiting for ' + ', '.join(gate.missing), tuple(values))
        if machine.mode is Mode.REGULATING:
            return Health(WARN, 'terminal regulator: ' + (self._notes[-1] if self._notes
                                                          else 'bringing the load in'),
                          tuple(values))
        return Health(OK, f'mode {machine.mode.value}', tuple(values))

    def _note(self, text: str) -> None:
        t = self._t_prev if self._t_prev is not None else math.nan
        notes = self._notes
        kind = text.split(':', 1)[0]
        if notes and notes[-1].split(': ', 1)[1].split(':', 1)[0] == kind:
            # The same kind again (a drive fit renewed step after step): the newer one
            # replaces it, so the few kept events are not all one kind.
            notes = notes[:-1]
        self._notes = (notes + [f't = {t:.2f} s: {text}'])[-8:]

    @property
    def events(self) -> Tuple[str, ...]:
        """Return the last few events the law reported (time and text), oldest first."""
        return tuple(self._notes)

    def _latch_fault(self, reason: str, t: float, operator: bool = False) -> ControlOutput:
        if self._fault is None or operator:
            self._fault = _Fault(reason, operator)
            self._note(reason)
        if self._machine.mode is not Mode.FAULT:
            self._machine.transition('fault', t)
        self._command = self._level = 0.0
        self._planner.cancel()
        self._motion = None
        out = ControlOutput(0.0, Mode.FAULT, target_position_m=self._target_or_nan(),
                            fault=self._fault.reason)
        self._last_output = out
        return out

    def _target_or_nan(self) -> float:
        if self._pending_target is not None:
            return self._pending_target
        return self._move.target_m if self._move is not None else math.nan

    # -- the control step --------------------------------------------------------------
    def step(self, sample: Sample, t: float) -> ControlOutput:
        """
        Advance to control time t (s) with the latest readings and return the command.

        The sample gate checks every reading; a required measurement without a usable
        reading beyond its staleness limit is a fault: command 0, mode fault, latched
        until :meth:`reset_fault` (with ``auto_resume`` the move resumes once readings
        are back).  A clock jump restarts estimation and the move from the measured
        state.  A :class:`~antisway_ros.core.plant.Measurements` is taken as readings
        all at t.
        """
        if isinstance(sample, Measurements):
            sample = Sample.at(t, sample.sway_angle_rad, sample.trolley_velocity_mps,
                               sample.trolley_position_m, sample.cable_length_m)
        gate = self._gate_result = self._gate.check(sample, t)
        if gate.clock_jump_s != 0.0:
            self._note(f'control clock jumped {gate.clock_jump_s:+.3f} s: estimation and '
                       'the move restart from the measured state')
            self._restart_move(t)
        elif self._t_prev is not None and t > self._t_prev:
            dt = t - self._t_prev
            self._period = dt if math.isnan(self._period) else self._period + 0.1 * (
                dt - self._period)
        self._t_prev = t
        if self._fault is not None:
            if self._fault.operator or not self._config.auto_resume or gate.stale:
                return self._latch_fault(self._fault.reason, t)
            self._note(f'resumed after: {self._fault.reason}')
            self._fault = None
            self._machine.transition('cleared', t)
            self._restart_move(t)
        if gate.stale:
            return self._latch_fault('no usable reading of ' + ', '.join(gate.stale), t)
        if gate.missing:
            return self._output(ControlOutput(0.0, self._machine.mode,
                                              target_position_m=self._target_or_nan()), t)
        self._planning_in_step_s = 0.0
        self._commit_drive()
        est = self._estimate = self._estimator.estimate(gate.readings, t)
        self._track_latency(gate.readings, est, t)
        mode_before = self._machine.mode
        out = self._decide(est, t)
        self._phase_began = self._machine.mode is not mode_before
        return self._output(out, t, est)

    def _commit_drive(self) -> None:
        """Let the planner take up the identified drive: at a phase's start, or if it moved."""
        est = self._estimate
        if est is None:
            return
        mode = self._machine.mode
        if mode is Mode.BRAKING:
            return  # a braking plan runs on one drive model from its first switch to rest
        level = self._move.level_mps if self._move is not None else self._config.v_max_mps
        strict = mode in (Mode.START, Mode.REGULATING, Mode.PLANNED)
        if self._estimator.tracker.commit(est.omega_radps, level, strict):
            self._drive_committed = True
            self._note('planning with the identified drive: ' + str(
                self._estimator.tracker.estimate()))
        # Checked every step, not only when a commit happens: the identification may
        # become confident after its last commit.
        move = self._move
        if (move is not None and not move.extra.get('planned') and not move.stop_only
                and mode in (Mode.START, Mode.CRUISE) and self._estimator.tracker.confident
                and self._plans_move(est)):
            # The drive turned out too slow for the three phases: they carry on until
            # their command holds, and a planned motion takes over from there.
            move.extra['planned'] = move.extra['fallback'] = True
            self._note('the identified drive is too slow for the three phases: '
                       'a minimum-time plan takes over')

    def _output(self, out: ControlOutput, t: float,
                est: Optional[Estimate] = None) -> ControlOutput:
        command = out.velocity_command_mps
        if est is not None and command != 0.0:
            cfg = self._config
            command, reason = rail_guard(self._estimator.tracker.drive, est.drive,
                                         est.position_m, command, self._step_s(),
                                         (cfg.rail_min_m, cfg.rail_max_m))
            if reason is not None:
                self._rail_stops += 1
                self._note(reason)
                self._level = 0.0
                out = replace(out, velocity_command_mps=0.0)
        self._command = command
        self._t_command = t
        self._drive_at_command = est.drive if est is not None else None
        self._estimator.set_command(t, command)
        self._last_output = out
        return out

    def _step_s(self) -> float:
        return self._period if math.isfinite(self._period) else 0.01

    def _restart_move(self, t: float) -> None:
        """Estimate anew and re-plan the move from the measured state (after a gap)."""
        self._estimator.restart()
        self._estimate = None
        self._planner.cancel()
        self._motion = None
        move = self._move
        target = self._pending_target
        if target is None and move is not None and not move.stop_only:
            target = move.target_m
        # A load that was moving is first brought to rest where it is (the regulator on
        # the new estimate), then the target is moved to anew: the plan made before the
        # restart is on another time base, and going on with it overshot the target.
        mode = self._machine.mode
        self._stop_after_restart = mode if mode in (
            Mode.START, Mode.CRUISE, Mode.BRAKING, Mode.PLANNED, Mode.REGULATING) else None
        self._move = None
        self._pending_target = target
        if self._machine.mode not in (Mode.IDLE, Mode.FAULT):
            self._machine.transition('fault', t)
            self._machine.transition('cleared', t)
        self._level = 0.0

    # -- decisions ---------------------------------------------------------------------
    def _decide(self, est: Estimate, t: float) -> ControlOutput:
        if self._stop_after_restart is not None:
            was, self._stop_after_restart = self._stop_after_restart, None
            tau0 = math.sqrt(est.pendulum_length_m / self._config.g_mps2)
            direction = 1.0 if est.velocity_mps >= 0.0 else -1.0
            self._move = Move(est.position_m, direction, self._config.v_max_mps,
                              started_s=t, budget_s=12.0 * tau0, stop_only=True)
            target = self._pending_target
            far = target is None or (target - est.position_m) * direction > (
                3.0 * abs(est.velocity_mps) * tau0)
            if was in (Mode.START, Mode.CRUISE) and far:
                # Far from the target: the braking of a stop (three phases, from any
                # state), the quickest way to rest.
                self._move.target_m = math.nan
                self._machine.transition('target', t)
                self._machine.transition('stop', t, self._strategy.expected_phase_s(
                    est, self._config.v_max_mps))
            else:
                # Near the end (braking, a plan, regulating, or a cruise about to brake):
                # the regulator holds the load where it is, so the target is not passed
                # (a braking of its own from there overshot it by 0.16-0.19 m).
                self._enter_regulator(t, est, 'regulate')
        self._take_pending_target(est, t)
        move = self._move
        mode = self._machine.mode
        if move is None:
            if mode not in (Mode.IDLE, Mode.SETTLED):
                self._machine.transition('stop', t)
            elif not self._estimator.worked:
                # A sample with nothing to do solves ahead what a move's first sample
                # would (one plan from rest per sample, see ThreePhase.prepare).
                self._strategy.prepare(est)
            self._level = 0.0
            return ControlOutput(0.0, self._machine.mode,
                                 target_position_m=self._target_or_nan())
        reason = self._machine.overdue(t)
        if (reason is not None and mode in (Mode.START, Mode.CRUISE, Mode.BRAKING)
                and self._config.drive_compensation):
            # The paper's relay as published has no such fallback: it is kept to show
            # how it behaves on a real drive.
            self._note(reason)
            self._enter_regulator(t, est, 'watchdog')
            mode = self._machine.mode
        if mode is Mode.SETTLED:
            return self._settled(move, est, t)
        if mode is Mode.REGULATING:
            return self._regulate(move, est, t)
        if mode is Mode.PLANNED:
            return self._follow_plan(move, est, t)
        if move.extra.get('planned') and mode in (Mode.START, Mode.CRUISE):
            plan = self._poll_plan(t)
            if plan is not None:
                self._motion = plan
                self._machine.transition('planned', t, plan.plan.time_s)
                return self._follow_plan(move, est, t)
        if (move.extra.get('planned') and not move.extra.get('fallback')
                and mode is Mode.START and not move.stop_only):
            # Until the first plan is there: toward the target at the speed the plan will
            # begin with, a state the plan can start from; a move shorter than that
            # would travel meanwhile waits at rest.
            speed = self._hand_over_speed(move, est)
            far = abs(move.target_m - est.position_m) > speed * self._planner.delay_s()
            self._level = move.direction * speed if far else 0.0
            out = ControlOutput(self._level, Mode.START, target_position_m=move.target_m,
                                velocity_level_mps=move.level_mps)
        else:
            out = self._three_phase(move, est, t)
        if (move.extra.get('planned') and self._machine.mode in (Mode.START, Mode.CRUISE)
                and not move.stop_only):
            if self._planner.pending is None:
                held = self._plan_held = out.velocity_command_mps
                self._request_plan(move, est, t, lambda _t, _state: held)
        else:
            self._planner.cancel()
        return out

    # -- planned motion ----------------------------------------------------------------
    def _hand_over_speed(self, move: Move, est: Estimate) -> float:
        """
        Return the speed, m/s, to hold toward the target while the first plan is made.

        Every minimum-time motion begins with the drive's full step toward the target:
        Vmax; under a sway limit, at most the speed whose step sways the load by
        :data:`HAND_OVER_SWAY` of it (a step c sways a pendulum by up to c / omega0: a
        plan must start inside the limit, with room to keep it), at least the three
        phases' level.  (The three phases' level for a short move, 0.36 m/s for 1 m on a
        20 m cable, made the plan from there 0.09 s longer than T*; the speed whose step
        sways the load by the whole limit left no plan inside it.)
        """
        cfg = self._config
        if math.isinf(cfg.max_sway_m):
            return cfg.v_max_mps
        omega = est.pendulum.omegas[0]
        return min(cfg.v_max_mps, max(move.level_mps, HAND_OVER_SWAY * cfg.max_sway_m * omega))

    def _plans_move(self, est: Estimate) -> bool:
        """
        Return True if a move is planned as a minimum-time motion.

        Always with ``strategy: minimum_time``; with ``three_phase`` where the three phases
        cannot work: a hook with a rigged load (the second mode is neither in the phase
        plane nor damped by it), or a drive that takes longer than 1.5 tau0 to reverse the
        trolley (ramp and S-curve rounding; the start's last two switches are 0.5 tau0
        apart).
        """
        cfg = self._config
        if not cfg.drive_compensation:
            return False
        if cfg.strategy == 'minimum_time' or est.pendulum.rigged:
            return True
        tau0 = math.sqrt(est.pendulum_length_m / cfg.g_mps2)
        drive = self._estimator.tracker.drive
        return drive.ramp_time(-cfg.v_max_mps, 0.0, cfg.v_max_mps) > 1.5 * tau0

    def _request_plan(self, move: Move, est: Estimate, t: float, set_points,
                      hint_s: Optional[float] = None) -> None:
        cfg = self._config
        move.extra.pop('retarget', None)
        now = CraneState(t, est.position_m, est.drive, tuple(est.pendulum_state))
        drive = self._estimator.tracker.drive
        plan_drive = None
        if est.pendulum.rigged:
            # Ramps whose rounding lasts one period of the fast mode do not excite it
            # (the acceleration's spectrum is zero there): the motion leaves the hook's
            # own swing alone instead of cancelling it on a model.
            jerk = drive.accel * est.pendulum.omegas[1] / (2.0 * math.pi)
            if jerk < drive.jerk:
                plan_drive = Drive(drive.accel, jerk, drive.lag)
        self._planner.request(PlanRequest(
            move.target_m, cfg.v_max_mps, drive, est.pendulum.block,
            cfg.max_sway_m, (cfg.rail_min_m, cfg.rail_max_m), now,
            t + self._planner.delay_s(), self._step_s(), set_points, hint_s, plan_drive))

    def _poll_plan(self, t: float) -> Optional[MotionPlan]:
        """Return a plan that is due now and valid, or None (saying why not)."""
        planner = self._planner
        request = planner.pending
        if request is None:
            return None
        if (self._drive_at_command is None
                or request.set_points(self._t_command, self._drive_at_command) != self._command):
            planner.cancel()  # the law did not send what the plan assumed: ask again
            return None
        started = time.perf_counter()
        result = planner.poll(t)
        if planner.mode == 'inline' and result is not None:
            self._planning_in_step_s = time.perf_counter() - started
        if result is None:
            return None
        if result == 'late':
            self._move.extra['fallback'] = True
            self._note(f'minimum-time plan not ready in time: three-phase law, a plan asked '
                       f'again {planner.delay_s():.2f} s ahead')
            return None
        if result.plan is None:
            self._move.extra['planned'] = False
            self._note(f'no minimum-time plan ({result.failure}): three-phase law')
            return None
        self._note(f'minimum-time plan: {result.plan.time_s:.2f} s to the target, '
                   f'planned in {result.planning_time_s:.2f} s')
        return result

    def _follow_plan(self, move: Move, est: Estimate, t: float) -> ControlOutput:
        """Command the planned motion; re-plan on drift; judge the landing at its end."""
        machine = self._machine
        if move.stop_only:
            self._planner.cancel()
            self._motion = None
            machine.transition('stop', t, self._strategy.expected_phase_s(est, move.level_mps))
            return self._three_phase(move, est, t)
        replan = self._poll_plan(t)
        if replan is not None:
            drift = move.extra.pop('drift', False)
            if drift and replan.end_s > self._motion.end_s + REPLAN_MAX_DELAY_S:
                move.extra['tolerance'] = 2.0 * move.extra.get('tolerance', 1.0)
                self._note(f'a re-plan would arrive {replan.end_s - self._motion.end_s:.2f} '
                           's later: the plan kept, the regulator takes the drift')
            else:
                self._motion = replan
                machine.set_expected(t - machine.since_s + replan.plan.time_s)
        motion = self._motion
        if t >= motion.end_s - 1e-9:
            self._level = 0.0
            self._planner.cancel()
            if not self._drive_at_rest(est, move.level_mps):
                return ControlOutput(0.0, Mode.PLANNED, target_position_m=move.target_m,
                                     velocity_level_mps=move.level_mps)
            self._motion = None
            return self._judge_landing(move, est, t)
        command = motion.set_point(t, est.drive)
        reason = self._replan_reason(move, motion, est, t)
        if reason is not None:
            self._note(reason + ': re-planned')
            # Only a small drift may be left to the regulator (see REPLAN_MAX_DELAY_S).
            move.extra['drift'] = move.extra.pop('drift_ratio', math.inf) < 3.0
            self._drive_committed = False
            self._request_plan(move, est, t, motion.set_point,
                               max(0.05, motion.end_s - t - self._planner.delay_s()))
        self._level = command
        return ControlOutput(command, Mode.PLANNED, target_position_m=move.target_m,
                             velocity_level_mps=move.level_mps)

    def _replan_reason(self, move: Move, motion: MotionPlan, est: Estimate,
                       t: float) -> Optional[str]:
        """Return why the motion needs a new plan now, or None."""
        if self._planner.pending is not None:
            return None
        if move.extra.get('retarget'):
            return f'new target {move.target_m:g} m'
        if motion.end_s - t < self._planner.delay_s() + REPLAN_MIN_REMAINING_S:
            return None
        error = est.position_m - motion.position_at(t)
        pm = est.pendulum
        omega = pm.omegas[0]
        z = est.pendulum_state
        if pm.rigged:
            # The slow mode only: the plan leaves the fast one alone, and what the
            # estimate sees of the hook's quick swing is mostly its noise.
            eta, rate = pm.modal(np.asarray(z) - motion.plan.pendulum_state_at(
                t - motion.t0_s))
            deviation = abs(pm.loads[0]) * complex(eta[0], rate[0] / omega)
        else:
            sway = complex(pm.sway_m(z), pm.sway_rate_mps(z) / omega)
            deviation = sway - motion.sway_state_at(t, omega)
        # Averaged over REPLAN_FILTER_S (from this plan's start: a new plan's errors
        # start afresh); a drift from the model grows for longer than that.  A rigged
        # load's slow mode is judged sample by sample against its own wider limit, set
        # above its estimate's noise: averaged, its drift was left to the regulator
        # (1-4 s slower on the benchmark's riggings).
        last = move.extra.get('drift_filter')
        if last is None or last[0] != motion.t0_s or pm.rigged:
            averaged = (error, deviation)
        else:
            gain = min(1.0, max(t - last[1], 0.0) / REPLAN_FILTER_S)
            averaged = (last[2] + gain * (error - last[2]),
                        last[3] + gain * (deviation - last[3]))
        move.extra['drift_filter'] = (motion.t0_s, t) + averaged
        error, sway_error = averaged[0], abs(averaged[1])
        scale = move.extra.get('tolerance', 1.0)
        sway_limit = REPLAN_SWAY_RIGGED_M if pm.rigged else REPLAN_SWAY_M
        ratio = max(abs(error) / REPLAN_POSITION_M, sway_error / sway_limit)
        move.extra['drift_ratio'] = ratio
        if abs(error) > scale * REPLAN_POSITION_M or sway_error > scale * sway_limit:
            return (f'off the plan by {error * 1000:+.0f} mm and {sway_error * 1000:.0f} mm '
                    'of sway')
        return None

    def _three_phase(self, move: Move, est: Estimate, t: float) -> ControlOutput:
        strategy, machine = self._strategy, self._machine
        mode = machine.mode
        if move.stop_only and mode in (Mode.START, Mode.CRUISE):
            machine.transition('stop', t, self._strategy.expected_phase_s(est, move.level_mps))
            move.plan = None
            mode = machine.mode
        if mode is Mode.BRAKING and self._level == 0.0:
            return self._after_final_stop(move, est, t)
        # Braking, and the braking point in the cruise, plan for the cable length the hoist
        # will reach during the braking: one pendulum for both, so they agree.
        braking_length = (strategy.braking_length(est, move) if mode is not Mode.START
                          else est.pendulum_length_m)
        tau0, plane = strategy.units(est, move.level_mps, braking_length)
        step = self._step_s() / tau0
        st = strategy.phase_state(move, plane, est, self._level, braking_length)
        move.extra['samples'] = move.extra.get('samples', 0) + 1   # the strategy's clock
        if self._estimator.worked:
            strategy.busy(move)  # the estimator's costly job had this sample: checks wait
        if mode is Mode.START:
            decision = strategy.decide_start(move, st, plane, step)
            if decision.landed:
                machine.transition('latched', t, self._cruise_expected(move, est))
                miss = move.extra.pop('start_miss', None)
                if miss is not None:
                    left_m = miss * move.level_mps * tau0
                    self._note(f'the start reached the cruise with {left_m:.3f}'
                               ' m of sway left: braked out at the end')
        elif mode is Mode.CRUISE:
            decision = Decision(1.0, None)
        else:
            decision = strategy.decide_braking(move, st, plane, step)
        braking_point = math.nan
        if machine.mode in (Mode.START, Mode.CRUISE) and not move.stop_only:
            braking_point = strategy.braking_point(move, st, plane, est, tau0)
            ahead = move.direction * (braking_point - est.position_m) / (move.level_mps * tau0)
            when = strategy.due(ahead, step)
            if when is not None:
                machine.transition('brake', t, strategy.expected_phase_s(est, move.level_mps))
                decision = Decision(-1.0, when)
                # The braking point came from this very plan: it seeds the braking.
                plan = move.brake_plan
                move.plan = None if plan is None else (plan[0] - step, plan[1])
        set_point = self._timed(move, decision, step, step * tau0)
        self._level = move.direction * decision.level * move.level_mps
        point = strategy.decision_point(st, plane)
        return ControlOutput(set_point, machine.mode, point.real, point.imag,
                             decision.line_phi, braking_point, move.target_m, move.level_mps)

    def _timed(self, move: Move, decision: Decision, step: float, period_s: float) -> float:
        """Return the set-point of this sample: the decision's level, its switch timed."""
        new = move.direction * decision.level * move.level_mps
        when = decision.when
        if when is None or new == self._level:
            return self._level if when is None else new
        if not self._config.subsample_switching or not self._config.drive_compensation:
            return new
        fraction = when / step
        drive = self._estimator.tracker.drive
        return timed_set_point(drive, self._estimate.drive, self._level, new, fraction,
                               period_s)

    def _cruise_expected(self, move: Move, est: Estimate) -> float:
        return abs(move.target_m - est.position_m) / move.level_mps

    def _after_final_stop(self, move: Move, est: Estimate, t: float) -> ControlOutput:
        """Braked with the final stop commanded: wait for the drive, then judge the landing."""
        if not self._drive_at_rest(est, move.level_mps):
            return ControlOutput(0.0, Mode.BRAKING, target_position_m=move.target_m,
                                 velocity_level_mps=move.level_mps)
        if move.stop_only:
            self._machine.transition('rested', t)
            self._move = None
            self._apply_pending_config()
            if self._pending_target is not None:
                return self._decide(est, t)
            return ControlOutput(0.0, Mode.IDLE)
        return self._judge_landing(move, est, t)

    def _judge_landing(self, move: Move, est: Estimate, t: float) -> ControlOutput:
        cfg = self._config
        error = est.position_m - move.target_m
        amplitude = est.sway_amplitude_m
        in_zone = abs(error) <= cfg.dead_zone_position_m and amplitude <= cfg.dead_zone_sway_m
        if in_zone or not cfg.drive_compensation:
            # (The paper's law as published ends in its dead zone, wherever that is.)
            self._machine.transition('stopped', t)
            return self._settled(move, est, t)
        tau0 = math.sqrt(est.pendulum_length_m / cfg.g_mps2)
        if abs(error) > CORRECTING_MOVE_UNITS * cfg.v_max_mps * tau0 + 0.05:
            self._note(f'landed {error * 1000:+.0f} mm from the target: a correcting move')
            self._move = None
            self._start_move(move.target_m, est, t, corrections=move.corrections + 1)
            return self._decide(est, t)
        small = (abs(error) <= 2.0 * cfg.dead_zone_position_m
                 and amplitude <= 2.0 * cfg.dead_zone_sway_m)
        if (move.extra.get('planned') and math.isfinite(self._estimator.tracker.drive.jerk)
                and move.corrections < MAX_PLANNED_CORRECTIONS and not small):
            # An S-curve's rounding is a delay that grows with the command's swing: a
            # linear feedback through it can pump the load up; a plan knows the rounding.
            self._note(f'landed {error * 1000:+.1f} mm from the target with '
                       f'{amplitude * 1000:.1f} mm of sway: a planned correcting move')
            self._move = None
            self._start_move(move.target_m, est, t, corrections=move.corrections + 1,
                             planned=True)
            return self._decide(est, t)
        self._note(f'landed {error * 1000:+.1f} mm from the target with '
                   f'{amplitude * 1000:.1f} mm of sway: terminal regulator')
        self._enter_regulator(t, est, 'regulate')
        return self._regulate(move, est, t)

    def _drive_at_rest(self, est: Estimate, level_mps: float) -> bool:
        r, rate, vel = est.drive
        return (abs(r) <= AT_REST_FRACTION * level_mps and rate == 0.0
                and abs(vel) <= AT_REST_FRACTION * level_mps)

    def _enter_regulator(self, t: float, est: Estimate, event: str) -> None:
        if self._machine.mode is Mode.REGULATING:
            return
        tau0 = math.sqrt(est.pendulum_length_m / self._config.g_mps2)
        move = self._move
        limit = self._regulator_limit(est)
        expected = 12.0 * tau0 + abs(est.position_m - move.target_m) / max(limit, 1e-3)
        self._machine.transition(event, t, expected)
        self._in_zone_since = None
        # A new take-over measures its divergence guard from its own start.
        move.extra.pop('regulator_since_s', None)
        move.extra.pop('regulator_peak_m', None)

    def _regulator_limit(self, est: Estimate) -> float:
        d = est.drive_estimate
        return self._regulator.limit_mps(est.omega_radps, d.accel_limit_mps2,
                                         d.jerk_limit_mps3)

    def _regulate(self, move: Move, est: Estimate, t: float) -> ControlOutput:
        cfg = self._config
        if move.stop_only:
            target = est.position_m  # a stop: bring the load to rest where it is
            move.target_m = target
        error = est.position_m - move.target_m
        in_zone = (abs(error) <= cfg.dead_zone_position_m
                   and est.sway_amplitude_m <= cfg.dead_zone_sway_m
                   and abs(est.velocity_mps) <= 0.02 * move.level_mps)
        if in_zone:
            self._in_zone_since = t if self._in_zone_since is None else self._in_zone_since
            if t - self._in_zone_since >= SETTLE_HOLD_S:
                self._level = 0.0
                if move.stop_only:
                    self._machine.transition('rested', t)
                    self._move = None
                    return ControlOutput(0.0, Mode.IDLE)
                self._machine.transition('stopped', t)
                return ControlOutput(0.0, Mode.SETTLED, target_position_m=move.target_m,
                                     velocity_level_mps=move.level_mps)
            # Inside the dead zone there is nothing to correct: a command now would only
            # follow the estimate's noise.
            self._level = 0.0
            return ControlOutput(0.0, Mode.REGULATING, target_position_m=move.target_m,
                                 velocity_level_mps=move.level_mps)
        self._in_zone_since = None
        # Divergence guard.  The regulator's own swings move the relative phase point by
        # up to its speed limit / omega (a speed change of u swings the load by u / omega),
        # so only an amplitude well beyond that, a period after the take-over, is the loop
        # pumping the load up (a drive far from its model): stopping the drive is then
        # safer than going on.
        since = move.extra.setdefault('regulator_since_s', t)
        own_swing = self._regulator_limit(est) / est.omega_radps
        peak = move.extra.setdefault('regulator_peak_m',
                                     max(est.sway_amplitude_m, own_swing, 0.05))
        if (est.sway_amplitude_m > 3.0 * peak
                and t - since >= 2.0 * math.pi / est.omega_radps):
            return self._latch_fault(
                f'terminal regulator diverging: sway amplitude {est.sway_amplitude_m:.2f} m '
                f'against {peak:.2f} m when it took over; drive stopped', t)
        d = est.drive_estimate
        # An S-curve delays a swing within the regulator's limit by up to tau0 / 8.
        tau0 = 1.0 / est.omega_radps
        lag = d.lag_s + (0.125 * tau0 if math.isfinite(d.jerk_limit_mps3) else 0.0)
        command = self._regulator.command(error, est.velocity_mps, est.pendulum,
                                          est.pendulum_state, lag, self._regulator_limit(est))
        self._level = command
        return ControlOutput(command, Mode.REGULATING, target_position_m=move.target_m,
                             velocity_level_mps=move.level_mps)

    def _settled(self, move: Move, est: Estimate, t: float) -> ControlOutput:
        """At rest at the end point: hold 0; a load that drifts out is regulated in again."""
        cfg = self._config
        self._level = 0.0
        error = est.position_m - move.target_m
        drifted = (abs(error) > 2.0 * cfg.dead_zone_position_m
                   or est.sway_amplitude_m > 2.0 * cfg.dead_zone_sway_m)
        if not drifted:
            self._drift_since = None
        elif self._drift_since is None:
            self._drift_since = t
        # Out for SETTLE_HOLD_S on end: one noisy estimate is no drift.
        if (drifted and t - self._drift_since >= SETTLE_HOLD_S
                and self._drive_at_rest(est, move.level_mps)):
            self._note(f'settled load drifted ({error * 1000:+.1f} mm, '
                       f'{est.sway_amplitude_m * 1000:.1f} mm sway): terminal regulator')
            self._enter_regulator(t, est, 'regulate')
            return self._regulate(move, est, t)
        self._apply_pending_config()
        return ControlOutput(0.0, Mode.SETTLED, target_position_m=move.target_m,
                             velocity_level_mps=move.level_mps)

    def _apply_pending_config(self) -> None:
        if self._next_config is not None:
            move, self._move = self._move, None
            self._apply_config(self._next_config)
            self._move = move

    # -- targets -----------------------------------------------------------------------
    def _take_pending_target(self, est: Estimate, t: float) -> None:
        target = self._pending_target
        if target is None:
            return
        move = self._move
        mode = self._machine.mode
        if move is None or (mode in (Mode.SETTLED, Mode.REGULATING) and not move.stop_only):
            self._pending_target = None
            self._move = None
            self._start_move(target, est, t)
            return
        if move.stop_only:
            return  # a braking to rest is under way; the target starts after it
        if mode is Mode.PLANNED or (move.extra.get('planned') and mode is Mode.START):
            move.target_m = target  # the motion is planned again for it
            move.extra['retarget'] = True
            self._pending_target = None
            self._planner.cancel()
            return
        same_way = (target - est.position_m) * move.direction > 0
        if same_way and mode in (Mode.START, Mode.CRUISE):
            tau0, plane = self._strategy.units(est, move.level_mps)
            st = self._strategy.phase_state(move, plane, est, self._level)
            stop_at = self._strategy.stopping_position(move, st, plane, est, tau0)
            if (target - stop_at) * move.direction >= 0:
                move.target_m = target  # still ahead of where braking now would stop
                self._pending_target = None
                return
        # Behind the stopping point or the other way: brake to rest first.
        move.stop_only = True
        move.target_m = math.nan

    def _start_move(self, target: float, est: Estimate, t: float, corrections: int = 0,
                    planned: bool = False) -> None:
        self._apply_pending_config()
        cfg = self._config
        distance = abs(target - est.position_m)
        direction = 1.0 if target >= est.position_m else -1.0
        if distance <= 2.0 * cfg.dead_zone_position_m and not planned:
            # Nothing to travel: the regulator holds the load in (or finds it settled).
            self._move = Move(target, direction, cfg.v_max_mps, started_s=t,
                              budget_s=12.0 * math.sqrt(est.pendulum_length_m / cfg.g_mps2))
            self._enter_regulator(t, est, 'regulate')
            return
        level = self._strategy.velocity_level(distance, est)
        phase_s = self._strategy.expected_phase_s(est, level)
        budget = 1.5 * (distance / level + 2.0 * phase_s) + 2.0
        self._move = Move(target, direction, level, started_s=t, budget_s=budget,
                          corrections=corrections)
        self._move.extra['planned'] = planned or self._plans_move(est)
        if cfg.latency_identification and cfg.drive_compensation:
            self._position_latency.begin(t)
        from_rest = (abs(est.velocity_mps) < 0.01 * cfg.v_max_mps
                     and est.sway_amplitude_m < max(2.0 * cfg.dead_zone_sway_m,
                                                    0.002 * est.pendulum_length_m))
        if from_rest:
            # The start's plan from rest was just solved for the level: the first
            # terminal decision starts its Newton there, not from a coarse guess.
            self._move.plan = self._strategy.start_plan(self._strategy.units(est, level)[1])
        if (cfg.latency_identification and cfg.drive_compensation
                and not est.pendulum.rigged and from_rest):
            # A start from rest (within the angle sensor's noise on a long cable): the
            # angle's answer to it tells the sensor's latency.
            self._latency.begin(t, est.velocity_mps, est.pendulum_length_m)
        self._planner.cancel()
        self._motion = None
        self._level = 0.0 if self._machine.mode is not Mode.REGULATING else self._level
        self._machine.transition('target', t, phase_s)
