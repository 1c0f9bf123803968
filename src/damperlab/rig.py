"""Servo-hydraulic tester: actuator chambers, four-way servo-valve, spool dynamics, PID.

Chamber A pushes the actuator piston toward +x (docs/model.md); the actuator carries the
damper tube. A positive spool position connects supply → A and B → return.
"""

from __future__ import annotations

import math

from .physics._jit import jit
from .physics.valves import orifice_flow


@jit
def servo_valve_flows(spool, p_a, p_b, supply, ret, discharge_coefficient, port_area, density, transition, null_width):
    """Flows into chambers A and B [m^3/s] of a critical-centre four-way valve.

    The spool position (normalised, clipped to ±1) is split into its positive and negative
    openings by a smooth ramp of width ``null_width``: x⁺ − x⁻ = x exactly, and at the null
    both lands pass a little flow, as a slightly underlapped real valve does.
    """
    x = min(max(spool, -1.0), 1.0)
    r = math.sqrt(x * x + null_width * null_width)
    x_pos = 0.5 * (x + r)
    x_neg = 0.5 * (r - x)
    q_a = (orifice_flow(supply - p_a, discharge_coefficient, x_pos * port_area, density, transition)
           - orifice_flow(p_a - ret, discharge_coefficient, x_neg * port_area, density, transition))
    q_b = (orifice_flow(supply - p_b, discharge_coefficient, x_neg * port_area, density, transition)
           - orifice_flow(p_b - ret, discharge_coefficient, x_pos * port_area, density, transition))
    return q_a, q_b


@jit
def leakage_flow(p_a, p_b, discharge_coefficient, area, density, transition, laminar_conductance):
    """Cross-port leakage A → B [m^3/s]: an orifice of area A_L plus a laminar conductance."""
    dp = p_a - p_b
    return orifice_flow(dp, discharge_coefficient, area, density, transition) + laminar_conductance * dp


@jit
def actuator_pressure_rates(q_a, q_b, q_leak, position, velocity, area, volume0, bulk_modulus):
    """dp_A/dt and dp_B/dt [Pa/s]: K/V_A·(Q_A − A_p·ẋ − Q_L), K/V_B·(Q_B + A_p·ẋ + Q_L)."""
    v_a = volume0 + area * position
    v_b = volume0 - area * position
    return (bulk_modulus / v_a * (q_a - area * velocity - q_leak),
            bulk_modulus / v_b * (q_b + area * velocity + q_leak))


@jit
def pid_command(error, error_integral, error_rate, command_velocity, kp, ki, kd, kff, limit):
    """Normalised spool command u = P·e + I·∫e + D·ė + FF·ẋ_cmd, saturated at ±limit [-]."""
    u = kp * error + ki * error_integral + kd * error_rate + kff * command_velocity
    return min(max(u, -limit), limit)


@jit
def spool_acceleration(spool, spool_velocity, command, natural_frequency, damping_ratio):
    """ẍ_v = ω²(u − x_v) − 2ζω·ẋ_v [1/s^2], ω = 2π·f_v (second-order spool)."""
    w = 2.0 * math.pi * natural_frequency
    return w * w * (command - spool) - 2.0 * damping_ratio * w * spool_velocity
