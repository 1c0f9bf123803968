"""Figures of a calibration: PSD before/after (paper Fig. 2), time overlay (Fig. 3), trajectories, correlation.

Each function takes a :class:`damperlab.calibration.CalibrationResult` (fresh or loaded with
``CalibrationResult.load``) and returns a :class:`matplotlib.figure.Figure` built without
pyplot (the caller's backend is never switched; PNG files are rendered by Agg);
:func:`calibration_figures` writes them all. Titles of figures made from
virtual-rig data say "synthetic".
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._files import save_figure as save_figure_file

MEASURED = "#222222"
START = "#2471a3"
ESTIMATE = "#c0392b"
METHOD_COLOURS = {"lm": "#c0392b", "trf": "#8e44ad", "gd": "#2471a3", "nm": "#27ae60"}


def _figure(width: float, height: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def _data_label(result) -> str:
    return "synthetic data (virtual rig)" if result.synthetic else "measured data"


def _label(free) -> str:
    unit = "log10 " if free.transform == "log10" else ""
    return f"{free.name} [{free.unit}]" + (f" ({unit.strip()} scale)" if unit else "")


def psd_figure(result):
    """Measured vs model rod-acceleration PSD before and after calibration (paper Fig. 2).

    Top: the PSDs [(m/s^2)^2/Hz] on a log scale; bottom: the eq. 19 residual
    log10(measured/model) per bin at the start and at the estimate, with the band of ±2 rms
    that the sensor noise alone leaves and the lack-of-fit verdict, when they are known.
    """
    fig = _figure(8.0, 6.0)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1.3])
    f = result.frequencies
    fit = result.fit
    top.semilogy(f, result.spectra["measured"], color=MEASURED, lw=1.6, label=_data_label(result))
    top.semilogy(f, result.spectra["start"], color=START, lw=1.1, ls="--",
                 label=f"model, a-priori start (r = {fit['pearson_start']:.4f})")
    top.semilogy(f, result.spectra["estimate"], color=ESTIMATE, lw=1.1,
                 label=f"model, calibrated ({result.method}, r = {fit['pearson']:.4f})")
    top.set_ylabel("rod acceleration PSD [(m/s²)²/Hz]")
    top.legend(fontsize=8)
    top.grid(True, which="both", alpha=0.3)
    top.set_title(f"Rod acceleration spectrum, model vs {_data_label(result)}")
    log_measured = np.log10(result.spectra["measured"])
    for key, colour, label in (("start", START, "start"), ("estimate", ESTIMATE, "calibrated")):
        bottom.plot(f, log_measured - np.log10(result.spectra[key]), color=colour, lw=1.0, label=label)
    bottom.axhline(0.0, color=MEASURED, lw=0.6)
    verdict = result.lack_of_fit or {}
    if verdict.get("draws"):
        level = 2.0 * verdict["noise_rms"]
        bottom.axhspan(-level, level, color=ESTIMATE, alpha=0.15, lw=0, label="±2 rms of noise alone")
    if verdict.get("verdict"):
        bad = verdict.get("trustworthy") is False
        bottom.set_title(("MODEL DISCREPANCY: " if bad else "") + f"residual {verdict['ratio']:.3g}x the "
                         f"{'noise level' if verdict.get('draws') else 'largest noise-only level'}",
                         fontsize=9, color=ESTIMATE if bad else MEASURED)
    bottom.set_xlabel("frequency [Hz]")
    bottom.set_ylabel("ε = log10(meas/model) [-]")
    bottom.legend(fontsize=8)
    bottom.grid(True, alpha=0.3)
    return fig


def time_figure(result, window: tuple[float, float] | None = None):
    """Rod acceleration in the time domain: measured vs calibrated model (paper Fig. 3).

    Parameters
    ----------
    result : CalibrationResult
        The calibration.
    window : tuple of float, optional
        Time span shown [s]; default the 0.25 s that follow the discarded start.
    """
    start = float(result.problem.get("discard", 0.0))
    t0, t1 = window if window is not None else (start, start + 0.25)
    keep = (result.time >= t0) & (result.time <= t1)
    t = result.time[keep]
    fig = _figure(9.0, 4.0)
    ax = fig.subplots()
    ax.plot(t, result.signals["measured"][keep], color=MEASURED, lw=1.4, label=_data_label(result))
    ax.plot(t, result.signals["start"][keep], color=START, lw=0.9, ls="--", label="model, a-priori start")
    ax.plot(t, result.signals["estimate"][keep], color=ESTIMATE, lw=0.9, label=f"model, calibrated ({result.method})")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("rod acceleration [m/s²]")
    ax.set_title(f"Rod acceleration, model vs {_data_label(result)}")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return fig


def trajectory_figure(result):
    """Parameter values and cost per iteration, for every method run (the paper's convergence plots).

    One panel per free parameter (log scale for log10-transformed ones; the true value dashed
    when known) and one for the cost Σε² (log scale).
    """
    n = len(result.free)
    cols = min(3, n + 1)
    rows = -(-(n + 1) // cols)
    fig = _figure(4.0 * cols, 3.0 * rows)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for method, history in result.histories.items():
        colour = METHOD_COLOURS.get(method, MEASURED)
        index = [h["index"] for h in history]
        for ax, free in zip(axes, result.free):
            ax.plot(index, [h["values"][free.path] for h in history], marker="o", ms=3, color=colour, label=method)
        axes[n].plot(index, [max(h["cost"], 1e-300) for h in history], marker="o", ms=3, color=colour, label=method)
    for ax, free in zip(axes, result.free):
        if free.transform == "log10":
            ax.set_yscale("log")
        if result.truth and free.path in result.truth:
            ax.axhline(result.truth[free.path], color=MEASURED, ls=":", lw=1.0, label="truth")
        ax.set_title(free.path, fontsize=9)
        ax.set_xlabel("iteration [-]")
        ax.set_ylabel(_label(free))
        ax.grid(True, alpha=0.3)
    axes[n].set_yscale("log")
    axes[n].set_title("cost", fontsize=9)
    axes[n].set_xlabel("iteration [-]")
    axes[n].set_ylabel("Σ ε² [-]")
    axes[n].grid(True, which="both", alpha=0.3)
    axes[n].legend(fontsize=8)
    for ax in axes[n + 1:]:
        ax.set_visible(False)
    fig.suptitle(f"Convergence of the calibration, {_data_label(result)}")
    return fig


def correlation_figure(result):
    """Heat map of the parameter correlation matrix at the estimate, values written in the cells."""
    corr = np.asarray(result.uncertainty.correlation, dtype=float)
    names = [free.name + ("" if ok else " (not identifiable)")
             for free, ok in zip(result.free, result.uncertainty.identifiable)]
    fig = _figure(3.0 + 1.3 * len(names), 1.5 + 1.1 * len(names))
    ax = fig.subplots()
    image = ax.imshow(np.nan_to_num(corr), cmap="RdBu_r", vmin=-1.0, vmax=1.0)
    for i in range(len(names)):
        for j in range(len(names)):
            finite = np.isfinite(corr[i, j])
            ax.text(j, i, f"{corr[i, j]:+.2f}" if finite else "n/a", ha="center", va="center", fontsize=8,
                    color="white" if finite and abs(corr[i, j]) > 0.6 else "black")
    ax.set_xticks(range(len(names)), names, rotation=30, ha="right", fontsize=8)
    ax.set_yticks(range(len(names)), names, fontsize=8)
    fig.colorbar(image, ax=ax, label="correlation coefficient [-]")
    fig.suptitle(f"Parameter correlation at the estimate, {_data_label(result)}", fontsize=9)
    return fig


def calibration_figures(result, directory, *, dpi: int = 120) -> list[Path]:
    """Write the four figures as PNG into ``directory``; return their paths.

    Files: ``calibration_psd.png`` (Fig. 2), ``calibration_time.png`` (Fig. 3),
    ``calibration_trajectories.png``, ``calibration_correlation.png``.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, make in (("psd", psd_figure), ("time", time_figure), ("trajectories", trajectory_figure),
                       ("correlation", correlation_figure)):
        fig = make(result)
        path = directory / f"calibration_{name}.png"
        save_figure_file(fig, path, dpi=dpi)
        paths.append(path)
    return paths


# --------------------------------------------------------------------------- multi-test calibration

def _test_entry(result, test: str) -> dict:
    return next(t for t in result.problem["tests"] if t["name"] == test)


def _verdict_title(result, test: str) -> tuple[str, str]:
    verdict = result.lack_of_fit.get(test, {})
    bad = verdict.get("trustworthy") is False
    import textwrap

    text = ("LACK OF FIT: " if bad else "") + verdict.get("message", "")
    return "\n".join(textwrap.wrap(text, 95)[:3]), ESTIMATE if bad else MEASURED


def multi_psd_figure(result, test: str):
    """One random test of a :class:`~damperlab.calibration.MultiCalibrationResult`: measured vs model
    PSD at the start and the joint estimate (top) and the eq. 19 residual (bottom), with its
    own lack-of-fit verdict."""
    overlay = result.overlays[test]
    f = np.asarray(overlay["frequency"])
    fig = _figure(8.0, 5.5)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1.3])
    top.semilogy(f, overlay["measured"], color=MEASURED, lw=1.6, label=f"test {test}")
    top.semilogy(f, overlay["start"], color=START, lw=1.1, ls="--", label="model, a-priori start")
    top.semilogy(f, overlay["estimate"], color=ESTIMATE, lw=1.1, label=f"model, joint estimate ({result.method})")
    top.set_ylabel("rod acceleration PSD [(m/s²)²/Hz]")
    top.legend(fontsize=8)
    top.grid(True, which="both", alpha=0.3)
    top.set_title(f"Test {test} (random, weight {_test_entry(result, test)['weight']:g}): rod-acceleration spectrum")
    measured = np.log10(np.asarray(overlay["measured"]))
    for key, colour, label in (("start", START, "start"), ("estimate", ESTIMATE, "joint estimate")):
        bottom.plot(f, measured - np.log10(np.asarray(overlay[key])), color=colour, lw=1.0, label=label)
    bottom.axhline(0.0, color=MEASURED, lw=0.6)
    title, colour = _verdict_title(result, test)
    bottom.set_title(title, fontsize=8, color=colour)
    bottom.set_xlabel("frequency [Hz]")
    bottom.set_ylabel("ε = log10(meas/model) [-]")
    bottom.legend(fontsize=8)
    bottom.grid(True, alpha=0.3)
    return fig


def multi_fv_figure(result, test: str):
    """One F–v test of a multi-test result: target peak forces with their tolerance bands, and the
    model's peak forces at the start and the joint estimate, against peak velocity (rebound-positive)."""
    overlay = result.overlays[test]
    target = overlay["target"]
    fig = _figure(7.0, 4.8)
    ax = fig.subplots()
    for direction, sign in (("rebound", 1.0), ("compression", -1.0)):
        v = sign * np.asarray(target[f"{direction}_velocity"])
        ax.errorbar(v, target[f"{direction}_force"], yerr=target[f"{direction}_tolerance"], fmt="o", color=MEASURED,
                    ms=4, capsize=3, label="target ± tolerance" if direction == "rebound" else None)
        for key, colour, style, label in (("start", START, "--", "model, a-priori start"),
                                          ("estimate", ESTIMATE, "-", f"model, joint estimate ({result.method})")):
            peaks = overlay[key]
            ax.plot(peaks[f"{direction}_velocity"], peaks[f"{direction}_force"], color=colour, ls=style, marker=".",
                    label=label if direction == "rebound" else None)
    ax.axhline(0.0, color=MEASURED, lw=0.5)
    ax.axvline(0.0, color=MEASURED, lw=0.5)
    ax.set_xlabel("peak velocity [m/s] (rebound > 0)")
    ax.set_ylabel("peak force [N] (rebound > 0)")
    title, colour = _verdict_title(result, test)
    ax.set_title(f"Test {test} (F-v ladder)\n{title}", fontsize=8, color=colour)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return fig


def multi_sine_figure(result, test: str):
    """One sine test of a multi-test result: rod-acceleration amplitude and phase per harmonic,
    measured and modelled at the start and the joint estimate."""
    overlay = result.overlays[test]
    k = np.asarray(overlay["harmonic"])
    fig = _figure(7.0, 5.0)
    top, bottom = fig.subplots(2, 1, sharex=True)
    for key, colour, marker, label in (("measured", MEASURED, "o", f"test {test}"),
                                       ("start", START, "s", "model, a-priori start"),
                                       ("estimate", ESTIMATE, "^", f"model, joint estimate ({result.method})")):
        top.semilogy(k, overlay[key]["amplitude"], marker=marker, ls="--" if key == "start" else "-", color=colour,
                     label=label)
        bottom.plot(k, np.degrees(overlay[key]["phase"]), marker=marker, ls="--" if key == "start" else "-",
                    color=colour)
    top.set_ylabel("rod acceleration amplitude [m/s²]")
    top.legend(fontsize=8)
    top.grid(True, which="both", alpha=0.3)
    title, colour = _verdict_title(result, test)
    top.set_title(f"Test {test} (sine, {overlay['frequency']:.4g} Hz)\n{title}", fontsize=8, color=colour)
    bottom.set_xlabel("harmonic of the drive frequency [-]")
    bottom.set_ylabel("phase [°]")
    bottom.set_xticks(k)
    bottom.grid(True, alpha=0.3)
    return fig


def multi_intervals_figure(result):
    """Each unknown's joint estimate and interval relative to its bound range, the truth when known,
    and its identifiability status (jointly, or per test)."""
    n = len(result.names)
    fig = _figure(8.0, 1.2 + 0.55 * n)
    ax = fig.subplots()
    for i, (name, unknown) in enumerate(zip(result.names, result.unknowns)):
        lo, hi = (float(unknown.to_unit(x)) for x in result.intervals[name])
        y = n - 1 - i
        status = result.status[name]
        colour = ESTIMATE if status == "not identifiable" else START if status == "identifiable only jointly" \
            else MEASURED
        ax.plot([lo, hi], [y, y], color=colour, lw=3, solid_capstyle="butt")
        ax.plot(float(unknown.to_unit(result.values[name])), y, "o", color=colour)
        if result.truth and name in result.truth:
            ax.plot(float(unknown.to_unit(result.truth[name])), y, "x", color=MEASURED, ms=8,
                    label="truth" if i == 0 else None)
        ax.text(1.02, y, status, fontsize=7, va="center", color=colour, transform=ax.get_yaxis_transform())
    ax.set_yticks(range(n), [f"{name} [{u.unit}]" for name, u in zip(result.names, result.unknowns)][::-1],
                  fontsize=7)
    ax.set_xlim(-0.02, 1.02)
    ax.set_xlabel("position in the bound range (unit coordinate) [-]")
    ax.set_title(f"Joint estimates and {result.uncertainty.level:.0%} intervals over {len(result.tests)} tests",
                 fontsize=9)
    ax.grid(True, axis="x", alpha=0.3)
    if result.truth:
        ax.legend(fontsize=8, loc="lower left")
    return fig


def multi_calibration_figures(result, directory, *, dpi: int = 120) -> list[Path]:
    """Write the multi-test figures as PNG into ``directory``; return their paths.

    Files: ``calibration_multi_<test>.png`` per test (PSD, F–v or harmonics overlay),
    ``calibration_multi_intervals.png``, ``calibration_multi_correlation.png``.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    makers = {"random": multi_psd_figure, "fv": multi_fv_figure, "sine": multi_sine_figure}
    figures = [(f"multi_{test}", makers[result.overlays[test]["kind"]](result, test)) for test in result.tests]
    figures.append(("multi_intervals", multi_intervals_figure(result)))
    figures.append(("multi_correlation", correlation_figure(_CorrelationView(result))))
    paths = []
    for name, fig in figures:
        path = directory / f"calibration_{name}.png"
        save_figure_file(fig, path, dpi=dpi)
        paths.append(path)
    return paths


class _CorrelationView:
    """What :func:`correlation_figure` reads, from a multi-test result (names with their test)."""

    def __init__(self, result):
        class _Named:
            def __init__(self, name):
                self.name = name.rsplit(".", 1)[-1]

        self.uncertainty = result.uncertainty
        self.free = [_Named(name) for name in result.names]
        self.synthetic = bool(result.truth)


__all__ = ["calibration_figures", "correlation_figure", "multi_calibration_figures", "multi_fv_figure",
           "multi_intervals_figure", "multi_psd_figure", "multi_sine_figure", "psd_figure", "time_figure", "trajectory_figure"]
