"""Figures of the damper's slow condition: temperature and free gas over a run (thermal/gas physics)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from ._figure import figure_axes, write


def condition_figure(result, *, ax=None, path: str | Path | None = None):
    """Oil temperature [°C] and free gas [mg] against time [min] of a run with thermal or gas physics on.

    Parameters
    ----------
    result : SimulationResult
        A run whose parameters switch on ``damper.thermal`` or ``damper.gas`` (it carries the
        ``oil_temperature`` and ``free_gas_ratio`` signals).
    ax : matplotlib Axes, optional
        Draw the temperature into these axes (the free gas goes on a twin axis).
    path : str or Path, optional
        Also write the figure to this file.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if "oil_temperature" not in result.units:
        raise InputError("condition_figure: the run has no thermal or gas physics (damper.thermal.enabled, "
                         "damper.gas.enabled)")
    from ..condition import oil_mass

    fig, ax = figure_axes(ax, 6.4, 3.2)
    minutes = np.asarray(result.time) / 60.0
    ax.plot(minutes, np.asarray(result["oil_temperature"]) - 273.15, color="tab:red", label="oil temperature")
    ax.set_xlabel("time [min]")
    ax.set_ylabel("oil temperature [°C]", color="tab:red")
    gas = ax.twinx()
    gas.plot(minutes, np.asarray(result["free_gas_ratio"]) * oil_mass(result.parameters) * 1e6, color="tab:blue",
             label="free gas")
    gas.set_ylabel("free gas in the oil [mg]", color="tab:blue")
    ax.set_title("damper condition")
    ax.grid(True, alpha=0.3)
    return write(fig, path)
