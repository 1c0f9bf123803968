"""The rod on its topmount in the friction-loop fit: the load cell sees the damper force through the mount.

The rod (with the topmount's moving part, mass m) sits on the topmount (stiffness k, damping c) against the
frame and its load cell, and the damper force F_d acts on it (:mod:`damperlab.model`: m·ẍ_rod = F_d − F_lc,
F_lc = k·x_rod + c·ẋ_rod). The load cell therefore reads F_d through the mount's transfer function

    F_lc(s) / F_d(s) = (c·s + k) / (m·s² + c·s + k),

unity at low frequency and resonant at sqrt(k/m)/2π (69 Hz on the default set's rubber topmount). The
loop fit's model force is the damper force (LuGre along the stroke plus the gas force and the valves'
lagged low-speed damping, :mod:`damperlab.fv.friction_loop`); with ``mount=True`` the fits pass it, column
by column (the mount is linear, so the nuisance terms stay linear in the model), through this filter before
comparing with a record of the load cell (``FrictionRecord.force_channel == "load_cell_force"``). The mount's
k, c and m are the start set's ``damper.topmount`` (held, not fitted). :func:`through_mount` discretises the
filter exactly for an input linear over each sample interval (first-order hold), from rest at the first
sample's force (the record starts at rest).
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from ..errors import InputError
from ..parameters import Parameters

LOAD_CELL = "load_cell_force"
"""The record channel that sees the mount (a ``damper_force`` record is the damper force itself)."""


def mount_filter(params: Parameters, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The load cell's response to the damper force as a digital filter (b, a) for sample interval ``dt`` [s].

    From the set's ``damper.topmount`` (stiffness k [N/m], damping c [N s/m], moving mass m [kg]),
    first-order hold (exact for an input linear over each interval).
    """
    mount = params.damper.topmount
    k, c, m = float(mount.stiffness), float(mount.damping), float(mount.moving_mass)
    if not (k > 0.0 and m > 0.0 and c >= 0.0):
        raise InputError(f"friction loop fit: the mount's filter needs damper.topmount stiffness > 0 ({k!r} N/m), "
                         f"moving_mass > 0 ({m!r} kg) and damping >= 0 ({c!r} N s/m)")
    a = np.array([[0.0, 1.0], [-k / m, -c / m]])
    b = np.array([[0.0], [1.0 / m]])
    out = np.array([[k, c]])
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, out, np.zeros((1, 1))), float(dt), method="foh")
    num, den = signal.ss2tf(ad, bd, cd, dd)
    return np.asarray(num[0], dtype=float), np.asarray(den, dtype=float)


def through_mount(time: np.ndarray, x: np.ndarray, params: Parameters) -> np.ndarray:
    """``x`` (the damper force [N], or design columns: samples along axis 0) as the load cell reads it.

    ``time`` must be uniformly sampled (to 1e-6 of its interval); each column starts at rest at its first value.
    """
    time = np.asarray(time, dtype=float)
    dt = np.diff(time)
    if dt.size == 0 or np.ptp(dt) > 1e-6 * float(np.mean(dt)):
        raise InputError("friction loop fit: the mount's filter needs a uniformly sampled record (time steps differ "
                         f"by {np.ptp(dt) if dt.size else 0.0:.3g} s); fit with mount=False")
    num, den = mount_filter(params, float(np.mean(dt)))
    x = np.asarray(x, dtype=float)
    zi = signal.lfilter_zi(num, den)
    if x.ndim == 1:
        return signal.lfilter(num, den, x, zi=zi * x[0])[0]
    return signal.lfilter(num, den, x, axis=0, zi=np.outer(zi, x[0]))[0]


def sees_mount(record) -> bool:
    """The record's force is the load cell's (it sees the mount)."""
    return getattr(record, "force_channel", LOAD_CELL) == LOAD_CELL
