"""The damper's slow condition: oil temperature and the nitrogen inventory (docs/model.md).

Heat and gas move on time scales of seconds to hours, the valves and chambers in
milliseconds. :func:`damperlab.simulate` therefore integrates the fast model over one
chunk (1 s) with the condition held, then advances the condition over that chunk from the
chunk's signals — the dissipated power, the base valve's power and every chamber's pressure
at every output sample — and hands the next chunk a model with the new temperature and
free gas (a multi-rate scheme; the condition changes by millikelvins and micrograms a chunk).

Nitrogen lives in three places, its total conserved exactly: the reserve's gas charge, free
bubbles in the oil (the emulsion's free-gas fraction, well mixed over the three chambers as
in the fixed-gas model) and gas dissolved in the oil. Where a chamber's oil holds more than
its saturation c_sat(p) (Henry's law) the excess is released with ``release_time``; where it
holds less it re-absorbs with ``absorption_time`` (working chambers from their bubbles, the
reserve's oil from the charge at its surface). Agitation entrains charge gas into the
reserve's oil in proportion to the power through the base valve, more as viscosity falls;
bubbles rise out of the reserve's oil back into the charge with ``settling_time``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .model import CONSTANTS, SIGNAL_NAMES, CompiledModel
from .damper import VALVE_NAMES
from .parameters import Parameters, derive
from .physics.oil import oil_density, restriction_flow_factor, saturation_mass_ratio, walther_viscosity

SIGNALS = {"oil_temperature": "K", "free_gas_ratio": "1", "dissolved_gas_mass": "kg", "charge_gas_mass": "kg"}
"""Signals of the condition (held over each chunk) that a run with thermal or gas physics adds."""

GAS_SLICES = 10  # the gas inventory advances in this many steps a chunk (0.1 s: 0.18 of a 0.5 s release time)
_I = {name: i for i, name in enumerate(CONSTANTS)}
_S = {name: i for i, name in enumerate(SIGNAL_NAMES)}


@dataclass(frozen=True)
class DamperCondition:
    """Temperature and nitrogen inventory of the damper.

    Attributes
    ----------
    temperature : float
        Oil and body temperature [K].
    free_gas : float
        Free nitrogen in the oil, all chambers [kg].
    dissolved_gas : float
        Nitrogen dissolved in the oil [kg].
    charge_gas : float
        Nitrogen of the reserve's gas charge [kg].
    heat_dissipated, heat_lost : float
        Energy dissipated in the damper and given to the air since the first run [J].
    """

    temperature: float
    free_gas: float
    dissolved_gas: float
    charge_gas: float
    heat_dissipated: float = 0.0
    heat_lost: float = 0.0

    @property
    def total_gas(self) -> float:
        """All the nitrogen [kg]: charge + free + dissolved (conserved)."""
        return self.charge_gas + self.free_gas + self.dissolved_gas

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def is_active(params: Parameters) -> bool:
    """True when the thermal or the gas-release physics is switched on."""
    return bool(params.damper.thermal.enabled or params.damper.gas.enabled)


def oil_mass(params: Parameters) -> float:
    """Gas-free oil in the damper [kg]."""
    d = derive(params)
    return d.oil_mass * (1.0 - d.free_gas_fraction)


def initial_condition(params: Parameters) -> DamperCondition:
    """The condition at the start of a test: ``test.initial_temperature`` (thermal model on, else
    ``fluid.temperature``), the free gas of ``fluid.gas_oil_mass_ratio``, the derived charge, and
    dissolved gas at ``gas.initial_saturation`` of saturation at the charge pressure."""
    d, fl = derive(params), params.damper.fluid
    temperature = params.test.initial_temperature if params.damper.thermal.enabled else fl.temperature
    oil = oil_mass(params)
    saturation = saturation_mass_ratio(params.damper.geometry.gas_pressure, params.damper.gas.bunsen_coefficient,
                                       fl.reference_density, fl.gas_molar_mass, fl.gas_constant)
    dissolved = params.damper.gas.initial_saturation * float(saturation) * oil if params.damper.gas.enabled else 0.0
    return DamperCondition(float(temperature), d.oil_mass * d.free_gas_fraction, dissolved, d.gas_mass)


def _properties(params: Parameters, temperature: float) -> tuple[float, float]:
    """Viscosity ratio ν/ν_ref and density ratio ρ/ρ_ref at ``temperature`` (1, 1 with the thermal model off)."""
    th, fl = params.damper.thermal, params.damper.fluid
    if not th.enabled:
        return 1.0, 1.0
    nu = walther_viscosity([temperature, fl.temperature], th.viscosity_temperature_low, th.viscosity_low,
                           th.viscosity_temperature_high, th.viscosity_high)
    return float(nu[0] / nu[1]), float(oil_density(temperature, 1.0, fl.temperature, th.thermal_expansion))


def model_at(base: CompiledModel, params: Parameters, condition: DamperCondition) -> CompiledModel:
    """``base`` (compiled at the reference temperature) with the condition's temperature and gas."""
    fl = params.damper.fluid
    nu_ratio, rho_ratio = _properties(params, condition.temperature)
    oil = oil_mass(params)
    c = base.constants.copy()
    c[_I["rt_over_m"]] = fl.gas_constant * condition.temperature / fl.gas_molar_mass
    c[_I["reference_density"]] = fl.reference_density * rho_ratio
    c[_I["gas_fraction"]] = condition.free_gas / (oil + condition.free_gas)
    c[_I["oil_mass"]] = oil + condition.free_gas
    c[_I["gas_mass"]] = condition.charge_gas
    factors = np.array([restriction_flow_factor(getattr(params.damper.valves, name).laminar_share, nu_ratio,
                                                rho_ratio) for name in VALVE_NAMES])
    return dataclasses.replace(base, constants=c, scales=base.scales * factors)


def rescale_chamber_masses(y: np.ndarray, old: CompiledModel, new: CompiledModel) -> None:
    """Keep each working chamber's oil when the free-gas fraction changes (states 4, 5 in place)."""
    x_old, x_new = old.constants[_I["gas_fraction"]], new.constants[_I["gas_fraction"]]
    if x_old != x_new:
        y[4:6] *= (1.0 - x_old) / (1.0 - x_new)


def advance(condition: DamperCondition, params: Parameters, signals: np.ndarray, rate: float) -> DamperCondition:
    """The condition after one chunk, from the chunk's signals (rows of SIGNAL_NAMES, one column a sample)."""
    th, gas, fl = params.damper.thermal, params.damper.gas, params.damper.fluid
    dt = signals.shape[1] / rate
    power = float(np.mean(signals[_S["dissipated_power"]]))
    temperature, heat_lost = condition.temperature, 0.0
    if th.enabled:
        body = params.damper.geometry.tube_mass * th.body_heat_capacity
        capacity = oil_mass(params) * th.oil_heat_capacity + body
        conductance = th.heat_transfer_coefficient * th.outer_area
        settled = params.test.ambient_temperature + power / conductance
        temperature = settled + (condition.temperature - settled) * math.exp(-dt * conductance / capacity)
        heat_lost = power * dt - capacity * (temperature - condition.temperature)
    free, dissolved, charge = condition.free_gas, condition.dissolved_gas, condition.charge_gas
    if gas.enabled:
        nu_ratio, rho_ratio = _properties(params, condition.temperature)
        for piece in np.array_split(signals, min(GAS_SLICES, signals.shape[1]), axis=1):
            free, dissolved, charge = _gas_step(params, piece, piece.shape[1] / rate, free, dissolved, charge,
                                                nu_ratio, rho_ratio)
    return DamperCondition(float(temperature), free, dissolved, charge,
                           condition.heat_dissipated + power * dt, condition.heat_lost + heat_lost)


def _gas_step(params, signals, dt, free, dissolved, charge, nu_ratio, rho_ratio):
    """Nitrogen transfers over ``dt`` [s] of samples ``signals``: release, re-absorption, entrainment, settling."""
    gas, fl = params.damper.gas, params.damper.fluid
    oil = oil_mass(params)
    total = signals[_S["rebound_mass"]] + signals[_S["compression_mass"]] + signals[_S["reserve_mass"]]
    excess = []  # dissolved minus saturation per chamber, mean over the samples [kg]: above 0, below 0, share
    for mass, pressure in (("rebound_mass", "rebound_pressure"), ("compression_mass", "compression_pressure"),
                           ("reserve_mass", "reserve_pressure")):
        share = signals[_S[mass]] / total
        c_sat = saturation_mass_ratio(signals[_S[pressure]], gas.bunsen_coefficient,
                                      fl.reference_density * rho_ratio, fl.gas_molar_mass, fl.gas_constant)
        delta = share * (dissolved - c_sat * oil)
        excess.append((float(np.mean(np.maximum(delta, 0.0))), float(np.mean(np.minimum(delta, 0.0))),
                       float(np.mean(share))))
    release = sum(e[0] for e in excess) * -math.expm1(-dt / gas.release_time)
    absorb_bubbles = min(-sum(e[1] for e in excess[:2]) * -math.expm1(-dt / gas.absorption_time), free + release)
    absorb_charge = min(-excess[2][1] * -math.expm1(-dt / gas.absorption_time), charge)
    base_power = float(np.mean(signals[_S["base_valve_power"]]))
    entrained = min(gas.entrainment * base_power * dt / nu_ratio, charge - absorb_charge)
    settled = (free + release - absorb_bubbles) * excess[2][2] * -math.expm1(-dt / gas.settling_time)
    return (free + release - absorb_bubbles + entrained - settled,
            dissolved + absorb_bubbles + absorb_charge - release,
            charge + settled - entrained - absorb_charge)
