"""Figure of the valve characteristics: flow against pressure drop, tables beside their disc valves."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._figure import figure_axes, write

BAR = 1e5
LPM = 1e-3 / 60


def valve_figure(params, fits=None, *, ax=None, path: str | Path | None = None):
    """Flow [l/min] against pressure drop [bar] of the damper's valves.

    Parameters
    ----------
    params : Parameters
        The set whose valves are drawn (each by the law or table the model uses, with its flow scale).
    fits : dict of DiscValveFit, optional
        From :func:`damperlab.valves.physical_valves`: the original table points are drawn as markers
        beside the disc valve fitted to them.
    ax : matplotlib Axes, optional
        Draw into these axes.
    path : str or Path, optional
        Also write the figure to this file.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..damper import VALVE_NAMES
    from ..valves import valve_flow, valve_points

    fits = fits or {}
    density = params.damper.fluid.reference_density
    fig, ax = figure_axes(ax, 6.4, 4.0)
    for i, name in enumerate(VALVE_NAMES[:4]):
        valve = getattr(params.damper.valves, name)
        top = max(valve_points(valve, density)[0][-1], 2e6) if valve.kind == "table" else 1.2e7
        fit = fits.get(name)
        if fit is not None:
            top = max(fit.table.delta_p[-1], 2e6)
        dp = np.linspace(0.0, top, 400)
        color = f"C{i}"
        ax.plot(dp / BAR, valve_flow(valve, dp, density) / LPM, color=color, label=f"{name} ({valve.kind})")
        if fit is not None:
            table = fit.table
            ax.plot(np.asarray(table.delta_p) / BAR, table.flow_scale * np.asarray(table.flow) / LPM, "o",
                    color=color, mfc="none", label=f"{name} table (fit max {100 * fit.max_error:.0f} %)")
    ax.set_xlabel("pressure drop [bar]")
    ax.set_ylabel("flow [l/min]")
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_title("valve characteristics")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return write(fig, path)
