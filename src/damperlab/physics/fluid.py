"""Aerated oil: pressure–density law with free isothermal gas (docs/model.md, paper eqs. 13–18).

The emulsion is oil of exponential compressibility carrying a mass fraction ``x_g`` of free
ideal gas at the same pressure and temperature:

    1/ρ_emu(p) = (1 − x_g)/ρ_oil(p) + x_g·R·T/(M·p),   ρ_oil(p) = ρ0·exp((p − p0)/K).

Same law in volume-fraction form as the entrained-air model of Simscape's hydraulic fluid.
"""

from __future__ import annotations

import math

from ._jit import jit


@jit
def oil_density(p, rho0, bulk_modulus, p0):
    """Density of gas-free oil [kg/m^3] at absolute pressure ``p`` [Pa]: ρ0·exp((p − p0)/K)."""
    return rho0 * math.exp((p - p0) / bulk_modulus)


@jit
def emulsion_specific_volume(p, rho0, bulk_modulus, p0, gas_fraction, rt_over_m):
    """Specific volume 1/ρ_emu [m^3/kg] of the oil–gas emulsion at pressure ``p`` [Pa].

    Parameters
    ----------
    p : float
        Absolute pressure [Pa], > 0.
    rho0 : float
        Oil density at ``p0`` [kg/m^3].
    bulk_modulus : float
        Oil bulk modulus K [Pa].
    p0 : float
        Reference (atmospheric) pressure [Pa].
    gas_fraction : float
        Free-gas mass fraction x_g = ζ/(1 + ζ) [-].
    rt_over_m : float
        R·T/M of the gas [J/kg].
    """
    return (1.0 - gas_fraction) / oil_density(p, rho0, bulk_modulus, p0) + gas_fraction * rt_over_m / p


@jit
def effective_bulk_modulus(p, rho0, bulk_modulus, p0, gas_fraction, rt_over_m):
    """Effective bulk modulus ρ·dp/dρ = −v/(dv/dp) [Pa] of the emulsion at pressure ``p`` [Pa]."""
    v_oil = (1.0 - gas_fraction) / oil_density(p, rho0, bulk_modulus, p0)
    v_gas = gas_fraction * rt_over_m / p
    return (v_oil + v_gas) / (v_oil / bulk_modulus + v_gas / p)


@jit
def solve_volume_pressure(volume, oil_term, gas_term, p0, bulk_modulus):
    """Pressure p [Pa] solving ``oil_term·exp(−(p − p0)/K) + gas_term/p = volume``.

    The one inversion behind eq. 18: a chamber uses volume = V/m with oil_term = (1 − x_g)/ρ0
    and gas_term = x_g·R·T/M; the reserve uses volume = V_res with oil_term = m_emu(1 − x_g)/ρ0
    and gas_term = (m_N2 + m_emu·x_g)·R·T/M. The left side is convex and decreasing in p,
    so Newton's method from a lower bound converges monotonically; where the gas dominates
    the iteration runs in u = 1/p, where the left side is concave and increasing (again
    monotone). Stops once a step is below 1e-10 of the value, which with quadratic
    convergence leaves an error at round-off.
    """
    if gas_term <= 0.0:
        return p0 - bulk_modulus * math.log(volume / oil_term)
    p_gas = gas_term / volume  # lower bound: the gas alone at the full volume
    ratio = volume / oil_term
    p_oil = p0 - bulk_modulus * math.log(ratio) if ratio > 0.0 else -1.0
    if p_oil > p_gas:
        # oil-dominated: Newton in p from the lower bound p_oil, where the oil term equals the
        # volume, so the first step needs no exponential
        p = p_oil + (gas_term / p_oil) / (volume / bulk_modulus + gas_term / (p_oil * p_oil))
        for _ in range(100):
            e = oil_term * math.exp(-(p - p0) / bulk_modulus)
            h = e + gas_term / p - volume
            dh = -e / bulk_modulus - gas_term / (p * p)
            step = h / dh
            p -= step
            if abs(step) <= 1e-10 * p:  # quadratic convergence: the last step left ~1e-20
                break
        return p
    u = 1.0 / p_gas  # gas-dominated: Newton in u = 1/p from an upper bound of u
    for _ in range(100):
        e = oil_term * math.exp(-(1.0 / u - p0) / bulk_modulus)
        f = e + gas_term * u - volume
        df = e / (bulk_modulus * u * u) + gas_term
        step = f / df
        u -= step
        if abs(step) <= 1e-10 * u:
            break
    return 1.0 / u
