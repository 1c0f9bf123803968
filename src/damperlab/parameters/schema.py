"""Typed, frozen, validated parameter sections of the damper, the tester, the fluid and the test.

All values are SI. Each field carries its unit, a one-line meaning and its admissible range
as dataclass metadata; :mod:`damperlab.parameters.io` uses them for validation messages,
TOML comments, reports and plots. Sources of values belong to a parameter *set* (see
:class:`Parameters.sources`), not to the schema.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Mapping

from ..errors import ParameterError


def quantity(unit: str, doc: str, *, low: float | None = 0.0, high: float | None = None,
             strict: bool = True, **default: float) -> Any:
    """A float field with unit, description and range (``low < value`` when ``strict``)."""
    return field(metadata={"unit": unit, "doc": doc, "low": low, "high": high, "strict": strict}, **default)


def _check_number(path: str, value: Any, meta: Mapping[str, Any]) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{path}: expected a number [{meta['unit']}], got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"{path}: value {value!r} is not finite")
    low, high, strict = meta.get("low"), meta.get("high"), meta.get("strict", True)
    if low is not None and (value <= low if strict else value < low):
        relation = ">" if strict else ">="
        raise ParameterError(f"{path} = {value!r} [{meta['unit']}]: must be {relation} {low!r}")
    if high is not None and value > high:
        raise ParameterError(f"{path} = {value!r} [{meta['unit']}]: must be <= {high!r}")
    return value


class Section:
    """Mixin of the frozen parameter dataclasses: validation of every numeric field."""

    def __post_init__(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]
            if "unit" in f.metadata:
                value = _check_number(f.name, getattr(self, f.name), f.metadata)
                object.__setattr__(self, f.name, value)


# --------------------------------------------------------------------------- valves

@dataclass(frozen=True)
class ValveTable(Section):
    """Measured static characteristic of one restriction: flow ``q`` vs pressure drop.

    Points run from (0, 0) upward, strictly increasing in both columns. Between points the
    flow is interpolated by a monotone cubic (PCHIP) of Δp; beyond the last point it is
    continued linearly with the end slope. The model scales the flow by ``flow_scale``
    (Table 4's ×0.7 … ×1.3 factors act here).
    """

    delta_p: tuple[float, ...] = field(metadata={"unit_array": "Pa", "doc": "pressure drop across the valve"})
    flow: tuple[float, ...] = field(metadata={"unit_array": "m^3/s", "doc": "volumetric flow through the valve"})
    flow_scale: float = quantity("-", "multiplier of the flow at a given pressure drop", default=1.0)
    kind: str = "table"

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("delta_p", "flow"):
            values = getattr(self, name)
            try:
                values = tuple(float(v) for v in values)
            except (TypeError, ValueError):
                raise ParameterError(f"{name}: expected a list of numbers, got {values!r}") from None
            object.__setattr__(self, name, values)
        dp, q = self.delta_p, self.flow
        if len(dp) != len(q):
            raise ParameterError(f"delta_p has {len(dp)} points but flow has {len(q)}")
        if len(dp) < 2:
            raise ParameterError(f"delta_p: a valve table needs at least 2 points, got {len(dp)}")
        for name, values in (("delta_p", dp), ("flow", q)):
            for i, v in enumerate(values):
                if not math.isfinite(v):
                    raise ParameterError(f"{name}[{i}] = {v!r} is not finite")
            if values[0] != 0.0:
                raise ParameterError(f"{name}[0] = {values[0]!r}: a valve table starts at (0, 0)")
            for i in range(1, len(values)):
                if not values[i] > values[i - 1]:
                    raise ParameterError(
                        f"{name} is not strictly increasing: {name}[{i}] = {values[i]!r} "
                        f"after {name}[{i - 1}] = {values[i - 1]!r}")


@dataclass(frozen=True)
class ParametricValve(Section):
    """Bleed orifice in parallel with a preloaded disc stack [J].

    q(Δp) = Cd·(A_bleed + A_disc(Δp))·√(2/ρ)·Δp/(Δp² + p_lam²)^¼ with
    A_disc = min(k_disc·softplus(Δp − p_crack), A_disc_max) and ρ the damper oil's reference
    density. The law is tabulated up to ``max_pressure`` and handled as a
    :class:`ValveTable` by the model.
    """

    bleed_area: float = quantity("m^2", "area of the always-open bleed orifice")
    discharge_coefficient: float = quantity("-", "discharge coefficient of bleed and disc", high=1.0)
    crack_pressure: float = quantity("Pa", "pressure drop at which the disc stack lifts", strict=False)
    disc_area_gradient: float = quantity("m^2/Pa", "opening area of the disc per pascal above cracking", strict=False)
    max_disc_area: float = quantity("m^2", "fully open disc area", strict=False)
    laminar_pressure: float = quantity("Pa", "pressure drop of the laminar-turbulent transition")
    max_pressure: float = quantity("Pa", "largest pressure drop of the tabulation")
    flow_scale: float = quantity("-", "multiplier of the flow at a given pressure drop", default=1.0)
    kind: str = "parametric"


Valve = ValveTable | ParametricValve


@dataclass(frozen=True)
class Valves:
    """The five restrictions of the twin-tube damper (paper eq. 16)."""

    piston_rebound: Valve = field(metadata={"doc": "piston rebound valve, rebound → compression chamber"})
    piston_compression: Valve = field(metadata={"doc": "piston compression valve, compression → rebound chamber"})
    base_compression: Valve = field(metadata={"doc": "base (cylinder-end) compression valve, compression → reserve"})
    base_intake: Valve = field(metadata={"doc": "base (cylinder-end) intake valve, reserve → compression chamber"})
    rod_guide: Valve = field(metadata={"doc": "rod-guide leakage, rebound ↔ reserve (odd-symmetric)"})
    smoothing_pressure: float = quantity(
        "Pa", "width over which a valve pair's net flow is smoothed through Δp = 0")

    def __post_init__(self) -> None:
        _check_number("smoothing_pressure", self.smoothing_pressure, Valves.__dataclass_fields__["smoothing_pressure"].metadata)


# --------------------------------------------------------------------------- damper

@dataclass(frozen=True)
class Fluid(Section):
    """Damper oil with entrained free nitrogen (paper Table 1, docs/model.md)."""

    bulk_modulus: float = quantity("Pa", "bulk modulus of the gas-free oil")
    reference_density: float = quantity("kg/m^3", "oil density at atmospheric pressure and test temperature")
    gas_oil_mass_ratio: float = quantity("-", "free (undissolved) gas mass per oil mass, ζ", strict=False)
    gas_constant: float = quantity("J/(mol K)", "universal gas constant R")
    gas_molar_mass: float = quantity("kg/mol", "molar mass of the gas (nitrogen)")
    temperature: float = quantity("K", "oil and gas temperature (isothermal)")
    atmospheric_pressure: float = quantity("Pa", "ambient pressure p0")


@dataclass(frozen=True)
class Geometry(Section):
    """Primary dimensions; areas and volumes are derived from them (see ``derived``)."""

    rod_diameter: float = quantity("m", "piston-rod diameter")
    bore_diameter: float = quantity("m", "pressure-tube (bore) diameter")
    rebound_length: float = quantity("m", "rebound-chamber length at zero stroke")
    compression_length: float = quantity("m", "compression-chamber length at zero stroke")
    reserve_volume: float = quantity("m^3", "volume of the reserve chamber (oil + gas)")
    oil_volume: float = quantity("m^3", "total oil volume at the gas charge pressure")
    gas_pressure: float = quantity("Pa", "absolute nitrogen charge pressure at zero stroke")
    tube_mass: float = quantity("kg", "mass of the damper body moving with the actuator")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.rod_diameter >= self.bore_diameter:
            raise ParameterError(
                f"rod_diameter = {self.rod_diameter!r} m must be smaller than bore_diameter = {self.bore_diameter!r} m")


@dataclass(frozen=True)
class Topmount(Section):
    """Rod + topmount on the frame (paper eq. 1)."""

    moving_mass: float = quantity("kg", "topmount + piston-rod assembly mass m_TM")
    stiffness: float = quantity("N/m", "topmount stiffness k_TM")
    damping: float = quantity("N s/m", "topmount damping coefficient c_TM")


@dataclass(frozen=True)
class Friction(Section):
    """Piston/rod dry friction, tanh law (paper eq. 3)."""

    max_force: float = quantity("N", "maximal dry friction force F_fric_max", strict=False)
    reference_velocity: float = quantity("m/s", "reference velocity v_ref of the tanh law")


@dataclass(frozen=True)
class Damper:
    """The twin-tube damper with its topmount."""

    geometry: Geometry
    topmount: Topmount
    friction: Friction
    fluid: Fluid
    valves: Valves


# --------------------------------------------------------------------------- rig

@dataclass(frozen=True)
class Actuator(Section):
    """Double-acting equal-area actuator of the tester (paper Table 2)."""

    piston_area: float = quantity("m^2", "annulus area of each side, A_p")
    chamber_volume: float = quantity("m^3", "volume of chamber A and of chamber B at mid stroke")
    piston_mass: float = quantity("kg", "actuator piston + rod mass")
    viscous_friction: float = quantity("N s/m", "viscous friction of the actuator piston", strict=False)
    bulk_modulus: float = quantity("Pa", "bulk modulus of the tester oil")
    oil_density: float = quantity("kg/m^3", "tester oil density")
    leakage_area: float = quantity("m^2", "cross-port leakage orifice area A_L (paper Table 3)", strict=False)
    leakage_discharge_coefficient: float = quantity("-", "discharge coefficient of the leakage orifice", high=1.0)
    laminar_leakage: float = quantity("m^3/(s Pa)", "laminar cross-port leakage conductance", strict=False)
    transition_pressure: float = quantity("Pa", "laminar-turbulent transition of the orifice laws")


@dataclass(frozen=True)
class ServoValve(Section):
    """Four-way critical-centre servo-valve with second-order spool dynamics."""

    natural_frequency: float = quantity("Hz", "natural frequency of the spool transfer function")
    damping_ratio: float = quantity("-", "damping ratio of the spool transfer function")
    discharge_coefficient: float = quantity("-", "discharge coefficient of the metering lands", high=1.0)
    port_area: float = quantity("m^2", "metering area of one land at full spool stroke")
    supply_pressure: float = quantity("Pa", "absolute supply pressure")
    return_pressure: float = quantity("Pa", "absolute return pressure")
    null_width: float = quantity("-", "spool opening over which the valve null is smoothed")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.return_pressure >= self.supply_pressure:
            raise ParameterError(
                f"return_pressure = {self.return_pressure!r} Pa must be below supply_pressure = {self.supply_pressure!r} Pa")


@dataclass(frozen=True)
class Controller(Section):
    """PID displacement controller: spool command u = P·e + I·∫e + D·ė + FF·ẋ_cmd, |u| ≤ u_max."""

    proportional: float = quantity("1/m", "normalised spool command per metre of error", strict=False)
    integral: float = quantity("1/(m s)", "per metre-second of integrated error", strict=False)
    derivative: float = quantity("s/m", "per metre/second of error rate", strict=False)
    feedforward: float = quantity("s/m", "per metre/second of command velocity", strict=False)
    command_limit: float = quantity("-", "saturation of the normalised spool command")


@dataclass(frozen=True)
class Rig:
    """The servo-hydraulic tester."""

    actuator: Actuator
    servo_valve: ServoValve
    controller: Controller


# --------------------------------------------------------------------------- test

@dataclass(frozen=True)
class Test(Section):
    """The random-excitation vibration test (paper §2, §3)."""

    duration: float = quantity("s", "length of the analysed window")
    settle_time: float = quantity("s", "simulated and discarded before the window", strict=False)
    output_rate: float = quantity("Hz", "sample rate of the returned signals")
    band_low: float = quantity("Hz", "lower edge of the random drive band", strict=False)
    band_high: float = quantity("Hz", "upper edge of the random drive band")
    drive_rms: float = quantity("m", "rms of the random displacement drive")
    seed: int = field(default=0, metadata={"doc": "seed of the random drive"})

    def __post_init__(self) -> None:
        super().__post_init__()
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"seed: expected a non-negative integer, got {self.seed!r}")
        if self.band_high <= self.band_low:
            raise ParameterError(f"band_high = {self.band_high!r} Hz must exceed band_low = {self.band_low!r} Hz")
        if self.band_high >= self.output_rate / 2:
            raise ParameterError(
                f"band_high = {self.band_high!r} Hz must be below the Nyquist frequency {self.output_rate / 2!r} Hz")


# --------------------------------------------------------------------------- whole set

@dataclass(frozen=True)
class Parameters:
    """A complete parameter set: damper, tester and test.

    ``name`` and ``sources`` (dotted path → source of the value) describe the set; they do
    not take part in equality or in :func:`damperlab.parameters.parameter_hash`.
    """

    damper: Damper
    rig: Rig
    test: Test
    name: str = field(default="unnamed", compare=False)
    sources: Mapping[str, str] = field(default_factory=dict, compare=False, repr=False)
