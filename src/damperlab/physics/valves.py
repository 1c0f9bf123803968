"""Pressure–flow laws of restrictions: tabulated valves, valve pairs, orifices (eq. 16).

A tabulated characteristic is a monotone piecewise-cubic Hermite curve q(Δp) through the
measured points (slopes from SciPy's PCHIP), continued linearly beyond the last point.
A pair of one-directional valves that share a passage (piston rebound/compression, base
compression/intake) meets at Δp = 0 with different slopes; the pair's net flow is smoothed
over ``delta`` so that it is exactly zero and C¹ at Δp = 0 and monotone (docs/model.md).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.interpolate import PchipInterpolator

from ._jit import jit


@jit
def table_flow(dp, x, y, d, row, n):
    """Flow [m^3/s] of tabulated valve ``row`` at pressure drop ``dp`` >= 0 [Pa].

    ``x``, ``y``, ``d`` (2-D, one table per row) hold ``n`` breakpoints (Δp [Pa], q [m^3/s],
    dq/dΔp [m^3/(s Pa)]); x[row, 0] = y[row, 0] = 0. Cubic Hermite between points, linear
    with the end slope beyond the last.
    """
    last = n - 1
    if dp >= x[row, last]:
        return y[row, last] + d[row, last] * (dp - x[row, last])
    lo, hi = 0, last
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if x[row, mid] <= dp:
            lo = mid
        else:
            hi = mid
    h = x[row, hi] - x[row, lo]
    t = (dp - x[row, lo]) / h
    t2 = t * t
    t3 = t2 * t
    return ((2 * t3 - 3 * t2 + 1) * y[row, lo] + (t3 - 2 * t2 + t) * h * d[row, lo]
            + (-2 * t3 + 3 * t2) * y[row, hi] + (t3 - t2) * h * d[row, hi])


@jit
def pair_net_flow(dp, x, y, d, a, na, scale_a, b, nb, scale_b, delta):
    """Net flow [m^3/s] through a pair of opposed valves, positive in valve a's direction.

    Parameters
    ----------
    dp : float
        Pressure drop in valve a's direction [Pa] (negative drives valve b).
    x, y, d : 2-D arrays
        Valve tables, one per row (see :func:`table_flow`).
    a, na, b, nb : int
        Rows and point counts of valve a and valve b.
    scale_a, scale_b : float
        Flow scale factors [-].
    delta : float
        Smoothing width [Pa] around Δp = 0.

    Notes
    -----
    q = q_a(Δp) for Δp > 0, −q_b(−Δp) for Δp < 0, plus ½(g_a − g_b)(√(Δp² + δ²) − δ − |Δp|),
    g the slopes at zero: zero at Δp = 0, C¹ there, and off by at most ½|g_a − g_b|·δ far away.
    """
    if dp >= 0.0:
        q = scale_a * table_flow(dp, x, y, d, a, na)
    else:
        q = -scale_b * table_flow(-dp, x, y, d, b, nb)
    jump = scale_a * d[a, 0] - scale_b * d[b, 0]
    return q + 0.5 * jump * (math.sqrt(dp * dp + delta * delta) - delta - abs(dp))


@jit
def odd_table_flow(dp, x, y, d, row, n, scale):
    """Flow [m^3/s] of a symmetric restriction (rod guide): sign(Δp)·s·q(|Δp|)."""
    if dp >= 0.0:
        return scale * table_flow(dp, x, y, d, row, n)
    return -scale * table_flow(-dp, x, y, d, row, n)


@jit
def orifice_flow(dp, discharge_coefficient, area, density, transition_pressure):
    """Turbulent orifice flow with a laminar core, Cd·A·√(2/ρ)·Δp/(Δp² + p_cr²)^¼ [m^3/s].

    Tends to Cd·A·√(2|Δp|/ρ)·sign(Δp) for |Δp| >> p_cr and is linear through zero (as the
    orifice block of Simscape Fluids regularises it).
    """
    return (discharge_coefficient * area * math.sqrt(2.0 / density)
            * dp / math.sqrt(math.sqrt(dp * dp + transition_pressure * transition_pressure)))


def table_arrays(delta_p, flow):
    """Breakpoints and PCHIP slopes of a valve table.

    Returns
    -------
    x, y, d : ndarray
        Δp [Pa], q [m^3/s] and dq/dΔp [m^3/(s Pa)] at the points (read-only, shared).
    """
    return _table_arrays(tuple(float(v) for v in delta_p), tuple(float(v) for v in flow))


@functools.lru_cache(maxsize=64)
def _table_arrays(delta_p, flow):
    x = np.array(delta_p)
    y = np.array(flow)
    if len(x) == 2:
        d = np.full(2, (y[1] - y[0]) / (x[1] - x[0]))
    else:
        d = PchipInterpolator(x, y).derivative()(x)
    for a in (x, y, d):
        a.flags.writeable = False
    return x, y, d


def parametric_points(bleed_area, discharge_coefficient, crack_pressure, disc_area_gradient, max_disc_area,
                      laminar_pressure, max_pressure, density, n=80):
    """Sample the bleed + preloaded-disc law on ``n`` points from 0 to ``max_pressure``.

    A_disc = min(k·softplus(Δp − p_crack), A_max) with a softplus width of 2 % of the
    cracking pressure (at least 100 Pa), so the lift-off is smooth [J].

    Returns
    -------
    delta_p, flow : ndarray
        Pressure drops [Pa] and flows [m^3/s], strictly increasing from (0, 0).
    """
    dp = np.unique(np.concatenate([np.linspace(0.0, max_pressure, n),
                                   crack_pressure * np.linspace(0.8, 1.2, 9)]))
    dp = dp[(dp >= 0.0) & (dp <= max_pressure)]
    width = max(0.02 * crack_pressure, 100.0)
    lift = width * np.logaddexp(0.0, (dp - crack_pressure) / width)
    area = bleed_area + np.minimum(disc_area_gradient * lift, max_disc_area)
    q = discharge_coefficient * area * np.sqrt(2.0 / density) * dp / (dp ** 2 + laminar_pressure ** 2) ** 0.25
    keep = np.concatenate([[True], np.diff(q) > 0.0])
    return dp[keep], q[keep]
