"""Figures of a design optimisation: PSD before/after, Pareto front, convergence."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._files import save_figure as save_figure_file

from ..spectra import welch_psd
from ._figure import new_figure


def psd_before_after(nominal, optimised, bands, path: str | Path) -> Path:
    """Rod-acceleration PSD of the nominal and optimised designs with the objective's bands shaded."""
    fig = new_figure(7, 4)
    ax = fig.subplots()
    for result, label in ((nominal, "nominal design"), (optimised, "optimised design")):
        f, psd = welch_psd(result["rod_acceleration"], result.sample_rate)
        keep = f <= 500
        ax.semilogy(f[keep], psd[keep], lw=1.2, label=label)
    for lo, hi in bands:
        ax.axvspan(lo, hi, color="grey", alpha=0.12)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("rod acceleration PSD [(m/s²)²/Hz]")
    ax.set_title("Rod acceleration before and after optimisation (shaded: objective bands)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    save_figure_file(fig, path, dpi=120)
    return Path(path)


def pareto(summary: dict, path: str | Path) -> Path:
    """Every evaluated design: vibration change [dB] vs F–v deviation (>1 = outside the band)."""
    fig = new_figure(6, 4.5)
    ax = fig.subplots()
    front = summary["pareto_front"]
    ax.plot([p["fv_deviation"] for p in front], [p["objective_dB"] for p in front], "o-", color="C3",
            label="Pareto front")
    ax.axvline(1.0, color="k", ls="--", lw=0.8, label="edge of the F–v band")
    ax.plot([1 - summary["fv_margin_optimised"]], [summary["objective_dB"]], "*", ms=14, color="C2",
            label="chosen design")
    ax.plot([1 - summary["fv_margin_nominal"]], [0.0], "ks", label="nominal design")
    ax.set_xlabel("F–v deviation, max |force − target| / tolerance [-]")
    ax.set_ylabel("band rms change [dB re nominal]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save_figure_file(fig, path, dpi=120)
    return Path(path)


def convergence(summary: dict, path: str | Path) -> Path:
    """Best penalised objective per generation of the differential evolution."""
    fig = new_figure(6, 3.5)
    ax = fig.subplots()
    gens = [h["generation"] for h in summary["history"]]
    ax.plot(gens, [h["best_penalised_dB"] for h in summary["history"]], "o-")
    ax.set_xlabel("generation [-]")
    ax.set_ylabel("best objective + penalty [dB]")
    ax.grid(alpha=0.3)
    ax.set_xticks(np.arange(len(gens)))
    save_figure_file(fig, path, dpi=120)
    return Path(path)
