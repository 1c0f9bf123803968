"""Oil and gas properties against temperature, and dissolved nitrogen (docs/model.md, "Temperature, gas").

Pure functions of SI values (scalars or arrays), used between the solver's chunks by
:mod:`damperlab.condition`:

* kinematic viscosity by the Walther relation of ASTM D341 through two datasheet points,
  log10 log10(ν + 0.7) = A − B·log10 T (ν in cSt, T in K);
* oil density with a constant volumetric expansion, ρ(T) = ρ_ref/(1 + β(T − T_ref));
* the flow factor of a restriction whose laminar share s of the flow at the reference
  temperature goes with 1/μ and the rest, orifice-like, with 1/√ρ;
* Henry's law with a Bunsen coefficient α (gas volume at 0 °C and 1 atm per oil volume per
  atmosphere): saturation mass per oil mass c = α·p·M/(R·T_n·ρ), T_n = 273.15 K.
"""

from __future__ import annotations

import numpy as np

NORMAL_TEMPERATURE = 273.15  # [K], the reference of the Bunsen coefficient
_WALTHER_OFFSET = 0.7  # [cSt], ASTM D341 for viscosities above 2 cSt
_CST = 1e-6  # m^2/s per centistokes


def _walther(nu):
    return np.log10(np.log10(np.asarray(nu, dtype=float) / _CST + _WALTHER_OFFSET))


def walther_viscosity(temperature, t_low, nu_low, t_high, nu_high):
    """Kinematic viscosity [m^2/s] at ``temperature`` [K] from two points (t [K], ν [m^2/s]).

    Reproduces both points exactly; ASTM D341 states the relation for mineral oils above
    2 cSt.
    """
    w_low, w_high = _walther(nu_low), _walther(nu_high)
    slope = (w_high - w_low) / (np.log10(t_high) - np.log10(t_low))
    w = w_low + slope * (np.log10(np.asarray(temperature, dtype=float)) - np.log10(t_low))
    return (10.0 ** (10.0 ** w) - _WALTHER_OFFSET) * _CST


def oil_density(temperature, density_ref, t_ref, expansion):
    """Oil density [kg/m^3] at ``temperature`` [K]: ρ_ref/(1 + β(T − T_ref))."""
    return density_ref / (1.0 + expansion * (np.asarray(temperature, dtype=float) - t_ref))


def restriction_flow_factor(laminar_share, viscosity_ratio, density_ratio):
    """Flow at a given Δp relative to the reference temperature's [-].

    Parameters
    ----------
    laminar_share : float
        Share s of the reference flow that is viscous (∝ Δp/μ) [-]; the rest is orifice-like (∝ √(Δp/ρ)).
    viscosity_ratio : float
        Kinematic viscosity ν/ν_ref [-].
    density_ratio : float
        Density ρ/ρ_ref [-].

    Returns
    -------
    float
        s·μ_ref/μ + (1 − s)·√(ρ_ref/ρ), μ = ν·ρ.
    """
    return (laminar_share / (viscosity_ratio * density_ratio)
            + (1.0 - laminar_share) / np.sqrt(density_ratio))


def saturation_mass_ratio(pressure, bunsen, density, molar_mass, gas_constant):
    """Dissolved gas at saturation per oil mass [kg/kg] at absolute ``pressure`` [Pa] (Henry's law)."""
    return bunsen * np.asarray(pressure, dtype=float) * molar_mass / (gas_constant * NORMAL_TEMPERATURE * density)
