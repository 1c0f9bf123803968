"""Display units of an acceleration PSD: (m/s²)²/Hz, g²/Hz, or dB re a stated reference.

ISO 1683 fixes the reference of acceleration levels at 1 µm/s², so an acceleration PSD in
dB re ISO 1683 is 10·log10(PSD / (1 µm/s²)²/Hz). The conversions themselves are
:func:`damperlab.spectra.to_g2_per_hz` and :func:`damperlab.spectra.to_db`.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..spectra import to_db
from ..units import G0

ISO_1683_REFERENCE = 1e-12  # [(m/s^2)^2/Hz]: (1 µm/s^2)^2 per Hz, ISO 1683 reference of acceleration
UNITS = {  # name: (axis label suffix, converter of a PSD in (m/s^2)^2/Hz, log axis?)
    "m2/s4/Hz": ("[(m/s²)²/Hz]", lambda p: np.asarray(p, float), True),
    "g2/Hz": ("[g²/Hz] (g = 9.80665 m/s²)", lambda p: np.asarray(p, float) / G0**2, True),
    "dB": ("[dB re (1 µm/s²)²/Hz, ISO 1683]", lambda p: to_db(p, ISO_1683_REFERENCE), False),
    "dB-SI": ("[dB re 1 (m/s²)²/Hz]", lambda p: to_db(p, 1.0), False),
    "dB-g": ("[dB re 1 g²/Hz]", lambda p: to_db(p, G0**2), False),
}


def convert(psd, units: str):
    """``(values, axis label suffix, log axis?)`` of an acceleration PSD [(m/s²)²/Hz] in ``units``.

    Parameters
    ----------
    psd : array_like
        Acceleration PSD [(m/s²)²/Hz].
    units : {"m2/s4/Hz", "g2/Hz", "dB", "dB-SI", "dB-g"}
        ``"dB"`` is re (1 µm/s²)²/Hz (ISO 1683); ``"dB-SI"`` re 1 (m/s²)²/Hz; ``"dB-g"`` re 1 g²/Hz.

    Raises
    ------
    InputError
        For an unknown unit name.
    """
    try:
        label, fn, log = UNITS[units]
    except KeyError:
        raise InputError(f"PSD units {units!r}: expected one of {', '.join(UNITS)}") from None
    return fn(psd), label, log
