"""How well the tester follows its command: gain and phase per frequency (docs/model.md)."""

from __future__ import annotations

import numpy as np

from .result import SimulationResult
from .spectra import transfer_function_h1


def tracking_response(result: SimulationResult, frequencies=(1.0, 2.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0), *,
                      nperseg: int = 4096) -> dict[str, np.ndarray]:
    """Command → actuator displacement frequency response of a random-drive run.

    H1 estimate (Welch, Hamming, 50 % overlap) interpolated at ``frequencies``.

    Parameters
    ----------
    result : SimulationResult
        A run with a broadband drive (e.g. the paper's 0–30 Hz random test).
    frequencies : sequence of float
        Frequencies [Hz] at which to report.
    nperseg : int
        Welch segment length [samples]; 4096 at 2 kHz gives 0.49 Hz resolution.

    Returns
    -------
    dict
        ``frequency`` [Hz], ``gain`` [-] (|H|), ``phase`` [deg] (negative = lag), ``coherence`` [-].
    """
    fs = result.sample_rate
    f, h, coh = transfer_function_h1(result["command_displacement"], result["tube_displacement"], fs,
                                     nperseg=min(nperseg, len(result.time)))
    freq = np.asarray(frequencies, dtype=float)
    phase = np.degrees(np.unwrap(np.angle(h)))
    return {"frequency": freq, "gain": np.interp(freq, f, np.abs(h)), "phase": np.interp(freq, f, phase),
            "coherence": np.interp(freq, f, coh)}
