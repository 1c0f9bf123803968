"""Figures of force–velocity results: F–v curve with loops, work diagrams, fit against a target.

Each function returns a :class:`matplotlib.figure.Figure` built without pyplot (the caller's
backend is never switched; files are rendered by the Agg canvas). Every axis states its unit
and the result's sign convention (e.g. "force [N] (rebound +)"); :func:`fv_figures` writes the
set as PNG (and SVG if asked).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from ._figure import figure_axes, new_figure, runs, save_figure, write


REBOUND_COLOUR = "#c0392b"
COMPRESSION_COLOUR = "#2471a3"
_AXIS = {"rebound-positive": ("extension +", "rebound +"), "compression-positive": ("compression +", "compression +")}


def _labels(convention: str) -> tuple[str, str, str]:
    motion, force = _AXIS[convention]
    return f"velocity [m/s] ({motion})", f"force [N] ({force})", f"displacement [mm] ({motion})"


def _colours(n: int):
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(0.1 + 0.8 * i / max(n - 1, 1)) for i in range(n)]


def _point_label(result, i: int) -> str:
    speed = 0.5 * (abs(result["rebound_velocity"][i]) + abs(result["compression_velocity"][i]))
    if result.kind == "measurement":
        return f"{speed:.3g} m/s, {Path(result.sources[i]).stem}"
    return f"{speed:.3g} m/s"


def _title(result) -> str:
    temperature = result["temperature"]
    text = f"{result.kind}"
    if np.all(np.isfinite(temperature)):
        text += f", {np.mean(temperature) - 273.15:.1f} °C"
    return text


def _target_band(ax, target, convention: str) -> None:
    t = target.in_convention(convention)
    for direction, colour in (("rebound", REBOUND_COLOUR), ("compression", COMPRESSION_COLOUR)):
        v, f, tol = t[f"{direction}_velocity"], t[f"{direction}_force"], t[f"{direction}_tolerance"]
        order = np.argsort(v)
        ax.fill_between(v[order], (f - tol)[order], (f + tol)[order], color=colour, alpha=0.15, linewidth=0,
                        label=f"target {direction} ± tolerance")
        ax.plot(v[order], f[order], ls="--", color=colour, lw=1)


def _axes_pair(ax, width: float, height: float, **options):
    if ax is not None:
        first, second = ax
        return first.figure, (first, second)
    fig = new_figure(width, height)
    return fig, tuple(fig.subplots(1, 2, **options))


def _fv_name(result) -> str:
    return result.kind if not result.dataset.attrs.get("parameter_set") else str(result.dataset.attrs["parameter_set"])


def fv_curve(results, target=None, *, labels=None, ax=None, path=None):
    """F–v diagram: averaged loops of every point with the peak points, and the peak curve.

    Parameters
    ----------
    results : FVResult, sequence or mapping label → FVResult
        One characterisation, or several to overlay (one colour each; drawn in the first
        one's sign convention).
    target : FVTarget, optional
        Drawn as a tolerance band on the peak curve.
    labels : sequence of str, optional
        Legend labels of several results.
    ax : pair of matplotlib Axes, optional
        (loops, peak curve) axes to draw into.
    path : str or Path, optional
        Also write the figure to this file.

    Returns
    -------
    matplotlib.figure.Figure
        Left: force vs velocity loops (thin: every cycle, thick: averaged) with the peak
        rebound and compression points; right: peak force vs peak velocity of each direction.
    """
    pairs = runs(results, labels, _fv_name)
    if len(pairs) > 1:
        return write(_fv_overlay(pairs, target, ax), path)
    result = pairs[0][1]
    fig, (ax_loop, ax_peak) = _axes_pair(ax, 11, 4.6)
    vlabel, flabel, _ = _labels(result.convention)
    colours = _colours(result.n_points)
    used = result["cycle_used"] > 0
    for i, colour in enumerate(colours):
        for j in np.flatnonzero(used[i]):
            ax_loop.plot(result["cycle_loop_velocity"][i, j], result["cycle_loop_force"][i, j], color=colour,
                         lw=0.5, alpha=0.35)
        ax_loop.plot(result["loop_velocity"][i], result["loop_force"][i], color=colour, lw=1.5,
                     label=_point_label(result, i))
    for ax in (ax_loop, ax_peak):
        ax.plot(result["rebound_velocity"], result["rebound_force"], "o", color=REBOUND_COLOUR, label="peak rebound"
                if ax is ax_peak else None)
        ax.plot(result["compression_velocity"], result["compression_force"], "s", color=COMPRESSION_COLOUR,
                label="peak compression" if ax is ax_peak else None)
        ax.axhline(0.0, color="black", lw=0.6)
        ax.axvline(0.0, color="black", lw=0.6)
        ax.set_xlabel(vlabel)
        ax.set_ylabel(flabel)
        ax.grid(alpha=0.3)
    for direction, colour in (("rebound", REBOUND_COLOUR), ("compression", COMPRESSION_COLOUR)):
        v, f = result[f"{direction}_velocity"], result[f"{direction}_force"]
        order = np.argsort(np.abs(v))
        ax_peak.plot(v[order], f[order], "-", color=colour, lw=1)
    if target is not None:
        _target_band(ax_peak, target, result.convention)
    slowest = int(np.argmin(np.abs(result["rebound_velocity"]) + np.abs(result["compression_velocity"])))
    ax_peak.plot([0.0], [result["gas_force"][slowest]], "k^", label="gas force (slowest point)")
    ax_loop.set_title("force-velocity loops (thin: cycles, thick: average)")
    ax_peak.set_title("peak force vs peak velocity")
    ax_loop.legend(fontsize="small", title="peak velocity")
    ax_peak.legend(fontsize="small")
    fig.suptitle(f"F-v characteristic ({_title(result)}); sign convention {result.convention}")
    return write(fig, path)


def _fv_overlay(pairs, target, ax):
    convention = pairs[0][1].convention
    fig, (ax_loop, ax_peak) = _axes_pair(ax, 11, 4.6)
    vlabel, flabel, _ = _labels(convention)
    for k, (label, result) in enumerate(pairs):
        result = result.with_convention(convention)
        colour = f"C{k}"
        for i in range(result.n_points):
            ax_loop.plot(result["loop_velocity"][i], result["loop_force"][i], color=colour, lw=1.0,
                         label=label if i == 0 else None)
        for direction, marker in (("rebound", "o"), ("compression", "s")):
            v, f = result[f"{direction}_velocity"], result[f"{direction}_force"]
            order = np.argsort(np.abs(v))
            ax_peak.plot(v[order], f[order], marker + "-", color=colour, lw=1, label=f"{label} {direction}")
    if target is not None:
        _target_band(ax_peak, target, convention)
    for a in (ax_loop, ax_peak):
        a.axhline(0.0, color="black", lw=0.6)
        a.axvline(0.0, color="black", lw=0.6)
        a.set_xlabel(vlabel)
        a.set_ylabel(flabel)
        a.grid(alpha=0.3)
        a.legend(fontsize="small")
    ax_loop.set_title("averaged force-velocity loops")
    ax_peak.set_title("peak force vs peak velocity")
    fig.suptitle(f"F-v characteristics compared; sign convention {convention}")
    return fig


def work_diagram(results, *, labels=None, ax=None, path=None):
    """Force–displacement work diagrams of every point, energy per cycle in the legend.

    ``results`` is one FVResult or several (sequence or mapping label → result; averaged
    loops only, one colour per result); ``ax`` draws into the caller's axes, ``path`` also
    writes a file.

    Returns
    -------
    matplotlib.figure.Figure
        Averaged loop of each point (thin: every cycle) about the mean stroke.
    """
    pairs = runs(results, labels, _fv_name)
    fig, ax = figure_axes(ax, 7, 5)
    if len(pairs) > 1:
        convention = pairs[0][1].convention
        _, flabel, xlabel = _labels(convention)
        for k, (label, result) in enumerate(pairs):
            result = result.with_convention(convention)
            for i in range(result.n_points):
                ax.plot(1e3 * result["loop_displacement"][i], result["loop_force"][i], color=f"C{k}", lw=1.0,
                        label=f"{label}: {np.sum(result['energy']):.4g} J over all points" if i == 0 else None)
        ax.axhline(0.0, color="black", lw=0.6)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(flabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
        ax.set_title(f"Work diagrams compared, {convention}")
        return write(fig, path)
    result = pairs[0][1]
    _, flabel, xlabel = _labels(result.convention)
    used = result["cycle_used"] > 0
    for i, colour in enumerate(_colours(result.n_points)):
        for j in np.flatnonzero(used[i]):
            ax.plot(1e3 * result["cycle_loop_displacement"][i, j], result["cycle_loop_force"][i, j], color=colour,
                    lw=0.5, alpha=0.35)
        ax.plot(1e3 * result["loop_displacement"][i], result["loop_force"][i], color=colour, lw=1.5,
                label=f"{_point_label(result, i)}: {result['energy'][i]:.3g} J/cycle")
    ax.axhline(0.0, color="black", lw=0.6)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(flabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", title="peak velocity, energy dissipated")
    ax.set_title(f"Work diagrams ({_title(result)}), {result.convention}")
    return write(fig, path)


def fit_figure(fit, *, ax=None, path=None):
    """Fitted vs target peak F–v with the tolerance band, and each point's deviation / tolerance.

    Parameters
    ----------
    fit : FVFit
        Outcome of :func:`damperlab.fv.fit_fv`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax, ax_dev) = _axes_pair(ax, 11, 4.6, width_ratios=(3, 2))
    vlabel, flabel, _ = _labels(fit.convention)
    _target_band(ax, fit.target, fit.convention)
    damping = getattr(fit, "force_kind", "total") == "damping"
    sign = 1.0 if fit.convention == "rebound-positive" else -1.0
    for fv, style, name, gas in ((fit.initial_fv, "x", "initial", getattr(fit, "initial_gas_force", 0.0)),
                                 (fit.fitted_fv, "o", "fitted", getattr(fit, "static_gas_force", 0.0))):
        fv = fv.with_convention(fit.convention)
        offset = sign * gas if damping else 0.0  # damping force: the static gas force taken off
        for direction, colour in (("rebound", REBOUND_COLOUR), ("compression", COMPRESSION_COLOUR)):
            ax.plot(fv[f"{direction}_velocity"], fv[f"{direction}_force"] - offset, style, color=colour,
                    mfc="none" if name == "initial" else colour, label=f"{name} {direction}")
    ax.axhline(0.0, color="black", lw=0.6)
    ax.axvline(0.0, color="black", lw=0.6)
    ax.set_xlabel(vlabel)
    ax.set_ylabel(flabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", ncols=2)
    ax.set_title("peak F-v: model vs target" + (" (damping force, static gas force removed)" if damping else ""))
    rows = fit.rows
    short = {"rebound": "reb", "compression": "com", "gas": "gas"}
    labels = [f"{r['speed']:.2g} m/s {short[r['direction']]}" for r in rows]
    y = np.arange(len(rows))
    before = [b["normalised"] for b in fit.initial_rows]
    after = [r["normalised"] for r in rows]
    ax_dev.barh(y - 0.2, before, height=0.4, color="0.7", label="initial")
    ax_dev.barh(y + 0.2, after, height=0.4, color=[REBOUND_COLOUR if r["direction"] == "rebound" else
                                                    COMPRESSION_COLOUR if r["direction"] == "compression" else "0.2"
                                                    for r in rows], label="fitted")
    ax_dev.axvspan(-1, 1, color="green", alpha=0.08, label="inside tolerance")
    ax_dev.axvline(0.0, color="black", lw=0.6)
    ax_dev.set_yticks(y, labels)
    ax_dev.invert_yaxis()
    ax_dev.set_xlabel("(model − target) / tolerance [-] (rebound-positive)")
    ax_dev.legend(fontsize="small")
    ax_dev.grid(axis="x", alpha=0.3)
    ax_dev.set_title("deviation per point")
    state = getattr(fit, "verdict", "converged" if fit.success else "not converged")
    fig.suptitle(f"F-v fit to {fit.target.name} ({state}, {fit.evaluations} F-v evaluations); "
                 f"sign convention {fit.convention}")
    return write(fig, path)


def fv_figures(result, out_dir: str | Path, *, target=None, fit=None, formats: Sequence[str] = ("png",),
               stem: str = "fv") -> list[Path]:
    """Write ``<stem>_curve``, ``<stem>_work`` and, with a fit, ``<stem>_fit`` figures.

    Parameters
    ----------
    result : FVResult
        The characterisation to draw.
    out_dir : path-like
        Folder.
    target : FVTarget, optional
        Tolerance band on the F–v curve.
    fit : FVFit, optional
        Adds the fit figure.
    formats : sequence of str
        File formats, e.g. ``("png", "svg")``.
    stem : str
        File name stem.

    Returns
    -------
    list of Path
    """
    out = Path(out_dir)
    paths = save_figure(fv_curve(result, target), out / f"{stem}_curve", formats)
    paths += save_figure(work_diagram(result), out / f"{stem}_work", formats)
    if fit is not None:
        paths += save_figure(fit_figure(fit), out / f"{stem}_fit", formats)
    return paths
