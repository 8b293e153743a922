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
Crane model: sign conventions, phase-plane units and the nonlinear pendulum.

Sign convention (defined here once and used everywhere)
--------------------------------------------------------
* ``x``  trolley position along the rail, m; +x is the positive travel direction.
* ``V``  trolley velocity dx/dt, m/s.  The control.
* ``L``  cable length, pivot to the load's centre of mass, m.
* ``theta`` sway angle, rad, **positive when the load is displaced toward +x** of the
  point straight below the trolley.  Load position ``x_l = x + L sin(theta)``.

Phase plane (the paper's dimensionless variables), for a velocity level ``v_level``
(normally Vmax; a short move uses a lower level)::

    tau0 = sqrt(L / g)                       time unit, s (natural period 2 pi tau0)
    psi  = v_load / v_level                  load velocity
    phi  = -theta sqrt(g L) / v_level        scaled sway; > 0: load trails a +x move
    u    = V / v_level                       trolley velocity, in [-1, 1]

    psi' = phi,   phi' = u - psi             (' = d / d(t / tau0), linear, constant L)

With u constant the phase point runs clockwise on a circle centred at (u, 0).
Positions are measured in units of ``v_level * tau0``; a load displacement
``L sin(theta)`` is ``-phi`` in those units.
"""

import math

import numpy as np

from .errors import ParameterError

__all__ = [
    'G_STANDARD', 'natural_time', 'phase_from_physical', 'physical_from_phase',
    'load_velocity', 'load_position', 'sway_dynamics', 'pendulum_energy',
    'check_positive',
]

#: Standard gravity, m/s^2.
G_STANDARD = 9.80665


def check_positive(name: str, value: float) -> float:
    """Return ``value`` as float if finite and > 0, else raise ParameterError naming it."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f'{name} must be a number > 0, got {value!r}') from None
    if not math.isfinite(v) or v <= 0.0:
        raise ParameterError(f'{name} must be finite and > 0, got {value!r}')
    return v


def natural_time(cable_length_m: float, g_mps2: float = G_STANDARD) -> float:
    """Return the time unit tau0 = sqrt(L/g), s."""
    return math.sqrt(check_positive('cable_length_m', cable_length_m)
                     / check_positive('g_mps2', g_mps2))


def load_velocity(trolley_velocity_mps, sway_angle_rad, sway_rate_radps,
                  cable_length_m, cable_rate_mps=0.0):
    """
    Return the load's horizontal velocity, m/s (exact kinematics).

    ``v_l = V + dL/dt sin(theta) + L dtheta/dt cos(theta)``.
    """
    return (trolley_velocity_mps + cable_rate_mps * np.sin(sway_angle_rad)
            + cable_length_m * sway_rate_radps * np.cos(sway_angle_rad))


def load_position(trolley_position_m, sway_angle_rad, cable_length_m):
    """Return the load's horizontal position x + L sin(theta), m."""
    return trolley_position_m + cable_length_m * np.sin(sway_angle_rad)


def phase_from_physical(load_velocity_mps, sway_angle_rad, cable_length_m, v_level_mps,
                        g_mps2=G_STANDARD):
    """
    Map a load velocity (m/s) and sway angle (rad) to the phase point (psi, phi).

    Dimensionless; see the module docstring for the convention.
    """
    psi = load_velocity_mps / v_level_mps
    phi = -sway_angle_rad * np.sqrt(g_mps2 * cable_length_m) / v_level_mps
    return psi, phi


def physical_from_phase(psi, phi, cable_length_m, v_level_mps, g_mps2=G_STANDARD):
    """Inverse of :func:`phase_from_physical`: return (load velocity m/s, sway angle rad)."""
    return psi * v_level_mps, -phi * v_level_mps / np.sqrt(g_mps2 * cable_length_m)


def sway_dynamics(t, state, inputs, params):
    """
    Right-hand side of the nonlinear variable-length pendulum on a moving trolley.

    Parameters
    ----------
    t : float
        Time, s (the system is time-invariant; kept for the f(t, x, u, p) form).
    state : array_like, shape (2,)
        ``(theta rad, dtheta/dt rad/s)``.
    inputs : array_like, shape (4,)
        ``(trolley acceleration m/s^2, cable length L m, dL/dt m/s,
        horizontal disturbance acceleration of the load m/s^2 = force / mass)``.
    params : mapping
        ``{'g': gravity m/s^2}``.

    Returns
    -------
    ndarray, shape (2,)
        ``(dtheta/dt, d2theta/dt2)`` from
        ``L theta'' + 2 L' theta' + x'' cos(theta) + g sin(theta) = a_d cos(theta)``.

    """
    theta, omega = state[0], state[1]
    acc, length, length_rate, a_dist = inputs[0], inputs[1], inputs[2], inputs[3]
    c = math.cos(theta)
    alpha = ((a_dist - acc) * c - params['g'] * math.sin(theta)
             - 2.0 * length_rate * omega) / length
    return np.array([omega, alpha])


def pendulum_energy(sway_angle_rad, sway_rate_radps, cable_length_m, g_mps2=G_STANDARD):
    """
    Return the pendulum's energy per unit load mass, J/kg, in the trolley frame.

    ``E = L^2 theta'^2 / 2 + g L (1 - cos theta)``; conserved when the trolley does not
    accelerate and the cable length is constant.
    """
    return (0.5 * (cable_length_m * sway_rate_radps) ** 2
            + g_mps2 * cable_length_m * (1.0 - np.cos(sway_angle_rad)))
