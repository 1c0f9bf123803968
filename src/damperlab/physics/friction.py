"""Dry friction between piston-rod assembly and pressure tube (paper eq. 3)."""

from __future__ import annotations

import math

from ._jit import jit


@jit
def tanh_friction(relative_velocity, max_force, reference_velocity):
    """Friction force [N] on the rod: F_max·tanh(v_rel / v_ref).

    Parameters
    ----------
    relative_velocity : float
        ẋ_tube − ẋ_rod [m/s] (positive in rebound, when the rod leaves the tube).
    max_force : float
        F_fric_max [N].
    reference_velocity : float
        v_ref [m/s]; the paper uses 0.01 m/s.
    """
    return max_force * math.tanh(relative_velocity / reference_velocity)
