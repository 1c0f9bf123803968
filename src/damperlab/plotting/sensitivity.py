"""Figures of sensitivity studies: Pareto charts, contributor map, PSD overlays, tornado, indices.

Each function returns a :class:`matplotlib.figure.Figure` built without pyplot (so the
caller's backend is never switched; files are rendered by the Agg canvas), and
:func:`oat_figures` / :func:`global_figures` write the whole set as PNG and SVG. Titles say
whether the weights were computed on the log10 or the linear PSD. Bars and cells in red
raise the PSD when the factor increases, blue ones lower it (the paper's Figs. 4–6).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from .._files import safe_name
from ..errors import InputError
from ._figure import new_figure, save_figure, write

RAISES = "#c0392b"   # red: increasing the factor raises the vibration
LOWERS = "#2471a3"   # blue: increasing the factor lowers it


def _grid(n: int, columns: int = 3) -> tuple[int, int]:
    cols = min(columns, n)
    return -(-n // cols), cols


def _range_title(ds, range_name: str) -> str:
    lo, hi = float(ds["range_min"].sel(range=range_name)), float(ds["range_max"].sel(range=range_name))
    return f"range {range_name} (×{lo:g} / ×{hi:g})"


def _label(row: dict) -> str:
    """Factor label, marked when a run of the factor failed (no weight)."""
    return row["label"] + ("" if np.isfinite(row["weight"]) else " (failed)")


def _panels(ax, n: int, rows: int, cols: int, width: float, height: float, **options):
    """``(figure, axes)``: the caller's axes (at least ``n`` of them) or a new grid of rows × cols."""
    if ax is not None:
        axes = np.atleast_1d(np.asarray(ax, dtype=object)).ravel()
        if len(axes) < n:
            raise InputError(f"ax: {n} axes needed (one per panel), {len(axes)} given")
        return axes[0].figure, axes
    fig = new_figure(width, height)
    return fig, np.atleast_1d(fig.subplots(rows, cols, squeeze=False, **options)).ravel()


def _check_range(result, range_name: str) -> None:
    if range_name not in result.ranges:
        raise InputError(f"no range {range_name!r} in the study; available: {', '.join(result.ranges)}")


def pareto_chart(result, range_name: str, bands: Sequence[str] | None = None, *, ax=None, path=None):
    """Signed Pareto chart of the contributors in each band (paper Figs. 5–6).

    Parameters
    ----------
    result : OATResult
        A one-at-a-time study.
    range_name : str
        Range to show, e.g. ``"low"``.
    bands : sequence of str, optional
        Bands to show (one panel each); default all.

    Returns
    -------
    matplotlib.figure.Figure
        Bars are the mean influence w over the band [%], sorted by |w|, red if positive.
    """
    _check_range(result, range_name)
    bands = list(bands or result.bands)
    rows, cols = _grid(len(bands))
    fig, axes = _panels(ax, len(bands), rows, cols, 4.2 * cols, 0.35 * len(result.dataset["factor"]) * rows + 1.6 * rows)
    for ax, band in zip(axes, bands):
        ranking = result.ranking(range_name, band)[::-1]  # largest at the top
        values = [100.0 * r["weight"] for r in ranking]
        colours = [RAISES if v > 0 else LOWERS for v in values]
        ax.barh([_label(r) for r in ranking], np.nan_to_num(values), color=colours)
        ax.axvline(0.0, color="black", linewidth=0.8)
        ax.set_xlim(-100, 100)
        ax.set_xlabel("mean influence w [%]")
        ax.set_title(band)
        ax.grid(axis="x", alpha=0.3)
    for ax in axes[len(bands):]:
        ax.set_visible(False)
    fig.suptitle(f"Vibration contributors, {_range_title(result.dataset, range_name)}, w on the {result.psd_label}")
    return write(fig, path)


def contributor_map(result, range_name: str, *, ax=None, path=None):
    """Influence w of every factor in every frequency bin (diverging colour, −100…100 %).

    Parameters
    ----------
    result : OATResult
        A one-at-a-time study.
    range_name : str
        Range to show.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _check_range(result, range_name)
    ds = result.dataset.sel(range=range_name)
    ds = ds.sel(factor=ds["in_range"].values)
    f = ds["frequency"].values
    edges = np.concatenate([[f[0] - (f[1] - f[0]) / 2], (f[:-1] + f[1:]) / 2, [f[-1] + (f[-1] - f[-2]) / 2]])
    if ax is None:
        fig = new_figure(10.0, 1.2 + 0.4 * ds.sizes["factor"])
        ax = fig.subplots()
    else:
        fig = ax.figure
    mesh = ax.pcolormesh(edges, np.arange(ds.sizes["factor"] + 1), 100.0 * ds["weight"].values,
                         cmap="RdBu_r", vmin=-100, vmax=100)
    failed = np.all(np.isnan(ds["weight"].values), axis=1)
    ax.set_yticks(np.arange(ds.sizes["factor"]) + 0.5,
                  [str(v) + (" (failed)" if bad else "") for v, bad in zip(ds["factor_label"].values, failed)])
    ax.set_xlabel("frequency [Hz]")
    ax.set_xlim(max(edges[0], 0.0), edges[-1])
    ax.invert_yaxis()  # first factor at the top
    fig.colorbar(mesh, ax=ax, label="w [%]")
    ax.set_title(f"Contributors per frequency bin, {_range_title(result.dataset, range_name)}, "
                 f"w on the {result.psd_label}")
    return write(fig, path)


def psd_overlays(result, range_name: str, top: int = 3, band: str | None = None, *, ax=None, path=None):
    """PSD at the minimum, nominal and maximum value of the top contributors.

    Parameters
    ----------
    result : OATResult
        A one-at-a-time study.
    range_name : str
        Range to show.
    top : int
        Number of factors (one panel each).
    band : str, optional
        Band whose ranking picks the factors; default: the widest band.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _check_range(result, range_name)
    ds = result.dataset
    if band is None:
        band = result.bands[int(np.argmax(ds["band_high"].values - ds["band_low"].values))]
    chosen = [r for r in result.ranking(range_name, band) if np.isfinite(r["weight"])][:top]
    if not chosen:
        raise InputError(f"range {range_name!r}: no factor with results to show")
    lo, hi = float(ds["range_min"].sel(range=range_name)), float(ds["range_max"].sel(range=range_name))
    unit = ds.attrs["unit"]
    fig, axes = _panels(ax, len(chosen), 1, len(chosen), 4.5 * len(chosen), 3.8)
    f = ds["frequency"].values
    for ax, row in zip(axes, chosen):
        psd = ds["psd"].sel(factor=row["factor"])
        for level, name, style in ((lo, f"min ×{lo:g}", dict(color=LOWERS)), (1.0, "nominal", dict(color="black")),
                                   (hi, f"max ×{hi:g}", dict(color=RAISES))):
            ax.semilogy(f, psd.sel(level=level).values, label=name, linewidth=1.0, **style)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"PSD [({unit})$^2$/Hz]")
        ax.set_title(f"{row['label']} (w = {100 * row['weight']:+.0f} % in {band})")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
    fig.suptitle(f"PSD of {ds.attrs['signal']}, top contributors, {_range_title(ds, range_name)}, "
                 f"ranked on the {result.psd_label}")
    return write(fig, path)


def tornado(result, range_name: str, bands: Sequence[str] | None = None, *, ax=None, path=None):
    """Tornado of band rms: change from nominal at each factor's minimum and maximum.

    Parameters
    ----------
    result : OATResult
        A one-at-a-time study.
    range_name : str
        Range to show.
    bands : sequence of str, optional
        Bands (one panel each); default all.

    Returns
    -------
    matplotlib.figure.Figure
        Bars sorted by their span; blue at the minimum, red at the maximum.
    """
    _check_range(result, range_name)
    ds = result.dataset
    unit = ds.attrs["unit"]
    bands = list(bands or result.bands)
    rows, cols = _grid(len(bands))
    fig, axes = _panels(ax, len(bands), rows, cols, 4.2 * cols, 0.35 * len(ds["factor"]) * rows + 1.6 * rows)
    for ax, band in zip(axes, bands):
        ranking = result.ranking(range_name, band)
        ranking.sort(key=lambda r: np.nan_to_num(abs(r["rms_max"] - r["rms_min"]), nan=-1.0))
        labels = [_label(r) for r in ranking]
        nominal = ranking[0]["rms_nominal"] if ranking else float("nan")
        ax.barh(labels, [r["rms_min"] - r["rms_nominal"] for r in ranking], color=LOWERS, label="at min")
        ax.barh(labels, [r["rms_max"] - r["rms_nominal"] for r in ranking], color=RAISES, label="at max")
        ax.axvline(0.0, color="black", linewidth=0.8)
        ax.set_xlabel(f"change of band rms [{unit}]")
        ax.set_title(f"{band} (nominal {nominal:.3g})")
        ax.grid(axis="x", alpha=0.3)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=2, fontsize="small")
    for ax in axes[len(bands):]:
        ax.set_visible(False)
    fig.suptitle(f"Band rms of {ds.attrs['signal']}, {_range_title(ds, range_name)} (linear PSD integrated)")
    return write(fig, path)


def global_indices(result, *, ax=None, path=None):
    """Bar charts of Morris μ* (with σ) or Sobol S1/ST (with confidence intervals) per band.

    Parameters
    ----------
    result : GlobalResult
        A Morris or Sobol study.

    Returns
    -------
    matplotlib.figure.Figure
    """
    ds = result.dataset
    bands = [str(b) for b in ds["band"].values]
    rows, cols = _grid(len(bands))
    n = ds.sizes["factor"]
    fig, axes = _panels(ax, len(bands), rows, cols, 3.0 * cols + 2.5, (0.4 * n + 1.6) * rows, sharey=True)
    y = np.arange(n)
    labels = [str(v) for v in ds["factor_label"].values]
    for ax, band in zip(axes, bands):
        sub = ds.sel(band=band)
        if result.method == "morris":
            ax.barh(y, sub["mu_star"].values, xerr=sub["mu_star_conf"].values, color=RAISES, alpha=0.8, label="μ*")
            ax.plot(sub["sigma"].values, y, "k|", markersize=12, label="σ")
            ax.set_xlabel(f"μ*, σ [{ds.attrs['unit']}]")
        else:
            ax.barh(y - 0.2, sub["S1"].values, height=0.4, xerr=sub["S1_conf"].values, color=LOWERS, label="S1")
            ax.barh(y + 0.2, sub["ST"].values, height=0.4, xerr=sub["ST_conf"].values, color=RAISES, label="ST")
            ax.set_xlabel("Sobol index [-]")
        ax.set_title(band)
        ax.grid(axis="x", alpha=0.3)
    axes[0].set_yticks(y, labels)
    axes[0].invert_yaxis()  # first factor at the top (the axes share y)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=2, fontsize="small")
    for ax in axes[len(bands):]:
        ax.set_visible(False)
    name = ("Morris screening (elementary effects per unit change of the multiplier)" if result.method == "morris"
            else "Sobol indices")
    fig.suptitle(f"{name} of band rms {ds.attrs['signal']} ({int(ds.attrs['n_runs'])} runs, "
                 f"{int(ds.attrs['n_failed'])} failed)")
    return write(fig, path)


def oat_figures(result, out_dir: str | Path, formats: Sequence[str] = ("png", "svg"), top: int = 3) -> list[Path]:
    """Write the Pareto chart, contributor map, PSD overlays and tornado of every range.

    Files are ``oat_<kind>_<range>.<format>`` in ``out_dir``.
    """
    out = Path(out_dir)
    paths: list[Path] = []
    for r in result.ranges:
        for kind, fig in (("pareto", pareto_chart(result, r)), ("map", contributor_map(result, r)),
                          ("psd", psd_overlays(result, r, top=top)), ("tornado", tornado(result, r))):
            paths += save_figure(fig, out / f"oat_{kind}_{safe_name(r)}", formats)
    return paths


def global_figures(result, out_dir: str | Path, formats: Sequence[str] = ("png", "svg")) -> list[Path]:
    """Write the index chart of a Morris or Sobol study as ``global_<method>.<format>``."""
    return save_figure(global_indices(result), Path(out_dir) / f"global_{result.method}", formats)
