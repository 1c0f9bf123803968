"""Physical disc valve: a bleed orifice in parallel with a preloaded deflecting disc over ports.

The disc (a stack of shims clamped at its inner radius, and/or a light coil spring) covers the
ports; the pressure drop acting on ``pressure_area`` lifts it once it exceeds the preload:

    h(Δp) = clip((Δp·A_p − F0) / k, 0, h_max),   F0 = k·δ0,   p_crack = F0 / A_p

with k the stack's stiffness at the seat radius plus the spring's, δ0 the preload deflection
(a dished seat, a spacer or the spring's compression). The lift opens a curtain 2π·r_seat·h in
series with the ports (areas in series add as 1/A² for orifices in series), and the flow is
the orifice law with the laminar core used everywhere in damperlab:

    q = (Cd_b·A_b + Cd·A_disc(h)) · √(2/ρ) · Δp / (Δp² + p_lam²)^¼,
    A_disc = A_c·A_port / √(A_c² + A_port²),  A_c = 2π·r_seat·h.

Below cracking only the bleed flows; for large Δp the disc sits on its stop and the flow tends
to the bleed plus the smaller of port and stop-curtain orifices. Quasi-static disc: the shims'
own modes (kHz) and flow forces on the disc are neglected [J]. The law is C⁰ with kinks at
cracking and at the stop; the model tabulates it (points clustered at the kinks) and joins the
points by the tables' monotone C¹ cubic, so those kinks are rounded over one table interval.

Shim stiffness: each shim is a thin annular Kirchhoff plate clamped at the clamp radius b and
free at its outer radius a, loaded by a ring force F at its edge. The axisymmetric solution
w = C1 + C2 ln ρ + C3 ρ² + C4 ρ² ln ρ (ρ = r/a; Timoshenko & Woinowsky-Krieger, *Theory of
Plates and Shells*, 2nd ed. 1959, §§ 15-18) with w(β) = w'(β) = 0 (β = b/a), zero radial
moment at ρ = 1 and the shear carrying F (C4 = F·a²/(8πD), D = E·t³/(12(1 − ν²))) gives the
edge deflection and k = F/Δw in closed form (:func:`annular_plate_stiffness`; it tends to the
cantilever-strip value 3D·2πa/(a − b)³ as β → 1, tested). Leaves of a stack bend together
without friction, so their stiffnesses add [S: the usual stack rule, e.g. Talbott & Starkey,
SAE 2002-01-0282]; a shim smaller than the seat radius carries the face shim at its own edge
and is referred to the seat radius by the lever ratio ((a_i − b)/(r_seat − b))² [J].
"""

from __future__ import annotations

import math

import numpy as np


def annular_plate_stiffness(clamp_radius, outer_radius, thickness, youngs_modulus, poisson_ratio):
    """Stiffness [N/m] of an annular plate clamped at its inner edge against a ring load at its free edge.

    Parameters
    ----------
    clamp_radius, outer_radius : float
        Inner (clamped) radius b and outer (free, loaded) radius a [m], b < a.
    thickness : float
        Plate thickness t [m].
    youngs_modulus, poisson_ratio : float
        E [Pa] and ν [-].
    """
    b, a, nu = float(clamp_radius), float(outer_radius), float(poisson_ratio)
    beta = b / a
    rigidity = youngs_modulus * thickness ** 3 / (12.0 * (1.0 - nu * nu))
    if beta == 0.0:  # the limit b → 0: a solid plate held at its centre, Δw = (3 + ν)/(2(1 + ν))
        deflection = (3.0 + nu) / (2.0 * (1.0 + nu))
    elif beta > NEAR_CLAMP:  # the terms cancel to O((1 − β)³): evaluated with 80 digits
        deflection = _deflection_exact(b, a, nu)
    else:
        # with C4 = 1: w'(β) = 0 and M_r(1) = 0 fix C2, C3; Δw = w(1) − w(β)
        lb = math.log(beta)
        lhs = np.array([[1.0 / beta, 2.0 * beta], [-(1.0 - nu), 2.0 * (1.0 + nu)]])
        rhs = np.array([-(2.0 * beta * lb + beta), -(3.0 + nu)])
        c2, c3 = np.linalg.solve(lhs, rhs)
        deflection = -c2 * lb + c3 * (1.0 - beta * beta) - beta * beta * lb
    return 8.0 * math.pi * rigidity / (a * a * abs(deflection))


NEAR_CLAMP = 0.999  # above this b/a the float closed form loses more than 1e-7 of Δw to cancellation


def _deflection_exact(b: float, a: float, nu: float) -> float:
    """Δw/C4 of :func:`annular_plate_stiffness` in 80-digit decimals (C2, C3 solved by Cramer's rule)."""
    import decimal

    with decimal.localcontext() as ctx:
        ctx.prec = 80
        one, two = decimal.Decimal(1), decimal.Decimal(2)
        beta, v = decimal.Decimal(b) / decimal.Decimal(a), decimal.Decimal(nu)
        lb, b2 = beta.ln(), beta * beta
        det = 2 * (1 + v) / beta + 2 * beta * (1 - v)
        c2 = 4 * beta * (one - (1 + v) * lb) / det
        c3 = (-(3 + v) / beta - (1 - v) * beta * (two * lb + one)) / det
        return float(-c2 * lb + c3 * (one - b2) - b2 * lb)


def stack_stiffness(clamp_radius, seat_radius, shim_diameters, shim_thicknesses, youngs_modulus, poisson_ratio):
    """Stiffness [N/m] of a shim stack at the seat radius: leaves in parallel, small leaves by lever ratio."""
    k = 0.0
    span = seat_radius - clamp_radius
    for diameter, thickness in zip(shim_diameters, shim_thicknesses):
        edge = min(0.5 * diameter, seat_radius)
        if edge <= clamp_radius:
            continue  # a clamp washer: no free span
        lever = (edge - clamp_radius) / span
        k += annular_plate_stiffness(clamp_radius, edge, thickness, youngs_modulus, poisson_ratio) * lever * lever
    return k


def disc_lift(delta_p, pressure_area, preload_force, stiffness, max_lift):
    """Disc lift h [m] at pressure drop ``delta_p`` [Pa] (array), between 0 and ``max_lift``."""
    return np.clip((np.asarray(delta_p, dtype=float) * pressure_area - preload_force) / stiffness, 0.0, max_lift)


def disc_flow(delta_p, *, bleed_area, bleed_discharge_coefficient, port_area, discharge_coefficient, seat_radius,
              pressure_area, preload_force, stiffness, max_lift, laminar_pressure, density):
    """Flow [m^3/s] of the bleed + disc law at pressure drops ``delta_p`` >= 0 [Pa] (array)."""
    dp = np.asarray(delta_p, dtype=float)
    curtain = 2.0 * math.pi * seat_radius * disc_lift(dp, pressure_area, preload_force, stiffness, max_lift)
    disc_area = curtain * port_area / np.sqrt(curtain ** 2 + port_area ** 2)
    effective = bleed_discharge_coefficient * bleed_area + discharge_coefficient * disc_area
    return effective * math.sqrt(2.0 / density) * dp / (dp * dp + laminar_pressure * laminar_pressure) ** 0.25


def tabulation_pressures(crack_pressure, stop_pressure, max_pressure, laminar_pressure, points=48, cluster=5):
    """Pressure drops [Pa] at which the law is tabulated: 0, a geometric grid, and clusters at the kinks.

    Each kink gets ``2·cluster + 1`` points, geometrically closer towards it (±0.05 % … ±5 %).
    """
    low = min(max(0.1 * laminar_pressure, 1e-6 * max_pressure), 0.01 * max_pressure)
    grid = [np.zeros(1), np.geomspace(low, max_pressure, points)]
    for kink in (crack_pressure, stop_pressure):
        if 0.0 < kink < max_pressure:
            steps = np.geomspace(5e-4, 5e-2, cluster)
            grid.append(kink * np.concatenate([1.0 - steps, [1.0], 1.0 + steps]))
    dp = np.unique(np.concatenate(grid))
    return dp[(dp >= 0.0) & (dp <= max_pressure)]
