"""Nitrogen between the oil and its bubbles: release from supersaturated oil and re-absorption (docs/model.md,
"Temperature, gas release and emulsification").

Pure laws over one chamber's oil, compiled inline into each topology's right-hand side (the twin-tube's
:func:`damperlab.model._gas_rates`, the monotube's :func:`damperlab.topologies.monotube_gas.gas_rates`). Henry's law
gives the saturation s = H·p [kg of gas per kg of oil] at the chamber's pressure p; the dissolved concentration c is
one for all the oil (well mixed).
"""

from __future__ import annotations

from numba import njit

from ._jit import OPTIONS

_inline = njit(inline="always", **OPTIONS)


@_inline
def release(oil, dissolved, saturation, rate):
    """Gas released into a chamber's bubbles [kg/s]: m_oil·max(c − s, 0)/τ_rel (``rate`` = 1/τ_rel [1/s])."""
    return oil * max(dissolved - saturation, 0.0) * rate


@_inline
def absorption(free, nuclei, dissolved, saturation, rate):
    """Bubbles re-dissolved into under-saturated oil [kg/s]: max(m_free − m_nuclei, 0)·(1 − c/s)/τ_abs (``nuclei``:
    the free gas that stays, the fixed model's; ``rate`` = 1/τ_abs [1/s]); 0 where the oil is saturated."""
    return max(free - nuclei, 0.0) * (1.0 - dissolved / saturation) * rate if saturation > dissolved else 0.0
