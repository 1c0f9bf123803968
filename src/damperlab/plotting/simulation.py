"""Figures of simulations: rod-acceleration PSD, a time window, the tester's tracking.

Every function takes one result, a sequence of results or a mapping label → result (drawn
as an overlay), an optional ``ax=`` to draw into the caller's axes, and an optional
``path`` to write a file; it returns the :class:`matplotlib.figure.Figure` (built without
pyplot, so the caller's backend is never switched)::

    fig = psd_figure({"paper": a, "stiffer topmount": b}, units="dB", log_frequency=True)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from ._figure import figure_axes, runs, write
from .psd_units import convert

TRACKING_FREQUENCIES = tuple(np.arange(1.0, 30.01, 1.0))  # [Hz] 1 Hz steps across the paper's drive band
ACCELERATION_UNITS = ("m/s^2", "m/s²", "m/s2", "m s-2")
OVERSHOOT = 0.10  # a tracking gain more than 10 % above 1 is flagged [J]


def _name(result) -> str:
    return result.parameters.name


def psd_figure(results, *, labels=None, signal: str = "rod_acceleration", units: str = "m2/s4/Hz",
               f_min: float | None = None, f_max: float = 500.0, log_frequency: bool = False,
               resolution: float | None = None, bands=None, ax=None, path: str | Path | None = None,
               title: str | None = None):
    """PSD of one or several runs (Welch, Hamming, 50 % overlap; :meth:`SimulationResult.psd`).

    Parameters
    ----------
    results : SimulationResult, sequence or mapping label → SimulationResult
        The runs to overlay.
    labels : sequence of str, optional
        Legend labels (default the parameter sets' names).
    signal : str
        Signal to analyse (default the rod acceleration; ``units`` other than ``m2/s4/Hz``
        assume an acceleration).
    units : {"m2/s4/Hz", "g2/Hz", "dB", "dB-SI", "dB-g"}
        Display unit; ``"dB"`` is re (1 µm/s²)²/Hz (ISO 1683).
    f_min, f_max : float
        Frequency range shown [Hz] (``f_min`` defaults to the first non-zero bin on a log axis).
    log_frequency : bool
        Logarithmic frequency axis.
    resolution : float, optional
        Frequency step [Hz] (default the paper's 512-sample segments, 3.9 Hz at 2 kHz); e.g.
        0.5 Hz resolves the 0–30 Hz drive band in 60 bins, from fewer averages.
    bands : sequence of (float, float), optional
        Frequency bands [Hz] to shade (e.g. an objective's bands).
    ax : matplotlib Axes, optional
        Draw into these axes instead of a new figure.
    path : str or Path, optional
        Also write the figure to this file.
    title : str, optional
        Axes title (default: the Welch settings).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, 7.5, 4.2)
    pairs = runs(results, labels, _name)
    step = None
    for label, result in pairs:
        f, psd = result.psd(signal, resolution=resolution, f_max=f_max)
        step = f[1] - f[0]
        keep = f > 0 if log_frequency else f >= (f_min or 0.0)
        if f_min is not None:
            keep &= f >= f_min
        unit = result.units.get(signal, "")
        if unit in ACCELERATION_UNITS:
            values, unit_label, log = convert(psd[keep], units)
        elif units == "m2/s4/Hz":  # the default: the signal's own unit squared per hertz
            values, unit_label, log = psd[keep], f"[({unit})²/Hz]", True
        else:
            raise InputError(f"PSD units {units!r}: signal {signal!r} is in {unit!r}, not an acceleration")
        ax.plot(f[keep], values, lw=1.2, label=label)
    if log:
        ax.set_yscale("log")
    if log_frequency:
        ax.set_xscale("log")
    for lo, hi in bands or ():
        ax.axvspan(max(lo, step if log_frequency else lo), hi, color="grey", alpha=0.12)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"{signal.replace('_', ' ')} PSD {unit_label}")
    fs = pairs[0][1].sample_rate
    ax.set_title(title or f"PSD (Welch, Hamming, 50 % overlap, Δf = {step:.3g} Hz, fs = {fs:.0f} Hz)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return write(fig, path)


def plot_psd(results, path: str | Path | None = None, **options):
    """:func:`psd_figure`, written to ``path`` when given; returns the Figure."""
    return psd_figure(results, path=path, **options)


def plot_time_window(results, path: str | Path | None = None, *, start: float | None = None, length: float = 0.5,
                     labels=None, ax=None):
    """Drive, damper force and rod acceleration over a ``length`` [s] window, runs overlaid.

    ``ax`` may be a sequence of three axes (displacement, force, acceleration). With one run
    the command, actuator and load-cell traces are drawn too; with several, one line per run.
    """
    pairs = runs(results, labels, _name)
    if ax is None:
        fig, axes = figure_axes(None, 7.5, 6.0, nrows=3, ncols=1, sharex=True)
    else:
        axes = list(ax)
        fig = axes[0].figure
    single = len(pairs) == 1
    for k, (label, result) in enumerate(pairs):
        t = result.time
        t0 = t[len(t) // 2] if start is None else start
        sel = (t >= t0) & (t < t0 + length)
        colour = f"C{k}"
        if single:
            axes[0].plot(t[sel], 1e3 * result["command_displacement"][sel], lw=1, label="command")
            axes[0].plot(t[sel], 1e3 * result["tube_displacement"][sel], lw=1, label="actuator (tube)")
            axes[1].plot(t[sel], result["damper_force"][sel], lw=1, color="C2", label="damper force on rod (+x)")
            axes[1].plot(t[sel], result["load_cell_force"][sel], lw=1, color="C3", alpha=0.7, label="load cell")
            axes[2].plot(t[sel], result["rod_acceleration"][sel], lw=0.8, color="C4", label=label)
        else:
            axes[0].plot(t[sel], 1e3 * result["tube_displacement"][sel], lw=1, color=colour, label=label)
            axes[1].plot(t[sel], result["damper_force"][sel], lw=1, color=colour, label=label)
            axes[2].plot(t[sel], result["rod_acceleration"][sel], lw=0.8, color=colour, label=label)
    axes[0].set_ylabel("displacement [mm]")
    axes[1].set_ylabel("damper force [N]")
    axes[2].set_ylabel("rod acceleration [m/s²]")
    axes[2].set_xlabel("time [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8, loc="upper right")
    fig.suptitle("Time window (+x from the top fixation toward the actuator)", fontsize=9)
    return write(fig, path)


def _response(item) -> dict:
    if isinstance(item, dict):
        return item
    from ..tracking import tracking_response

    return tracking_response(item, TRACKING_FREQUENCIES)


def overshoot(response: dict) -> tuple[float, float]:
    """Largest gain excess above 1 [fraction] and its frequency [Hz] of a tracking response."""
    gain = np.asarray(response["gain"], dtype=float)
    i = int(np.argmax(gain))
    return float(gain[i] - 1.0), float(np.asarray(response["frequency"])[i])


def plot_tracking(responses, path: str | Path | None = None, *, labels=None, ax=None, limit: float = OVERSHOOT):
    """Gain and phase of command → actuator displacement, overshoot above ``limit`` flagged.

    Parameters
    ----------
    responses : dict, SimulationResult, or a sequence / mapping of them
        Tracking responses (:func:`damperlab.tracking.tracking_response`) or runs, whose
        response is computed at 1 Hz steps over 1–30 Hz.
    limit : float
        Gain excess above 1 flagged as overshoot (default 0.10, i.e. 10 %).
    ax : pair of matplotlib Axes, optional
        (gain, phase) axes to draw into.

    Returns
    -------
    matplotlib.figure.Figure
    """
    pairs = runs(responses, labels, lambda r: None if isinstance(r, dict) else _name(r),
                 lambda r: isinstance(r, dict) and "gain" in r)
    if ax is None:
        fig, (a1, a2) = figure_axes(None, 6.5, 5.0, nrows=2, ncols=1, sharex=True)
    else:
        a1, a2 = ax
        fig = a1.figure
    for k, (label, item) in enumerate(pairs):
        r = _response(item)
        a1.plot(r["frequency"], r["gain"], "o-", ms=3, color=f"C{k}", label=label)
        a2.plot(r["frequency"], r["phase"], "o-", ms=3, color=f"C{k}", label=label)
        excess, at = overshoot(r)
        if excess > limit:
            a1.annotate(f"overshoot {100 * excess:.0f} % at {at:.0f} Hz", (at, 1 + excess), xytext=(-10, -28),
                        textcoords="offset points", ha="right", color="#c0392b", fontsize=9,
                        arrowprops={"arrowstyle": "->", "color": "#c0392b"})
    a1.axhline(1.0, color="k", lw=0.5)
    a1.axhspan(1 - limit, 1 + limit, color="#27ae60", alpha=0.1, label=f"±{100 * limit:.0f} %")
    a1.set_ylabel("gain |x_act / x_cmd| [1]")
    a2.set_ylabel("phase [deg] (negative = lag)")
    a2.set_xlabel("frequency [Hz]")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    a1.legend(fontsize=8)
    fig.suptitle("Tester tracking of the drive (H1 estimate)", fontsize=9)
    return write(fig, path)
