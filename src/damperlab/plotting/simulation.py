"""Figures of one simulation: rod-acceleration PSD (paper's Welch preset) and a time window."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._files import save_figure as save_figure_file

from ..result import SimulationResult
from ..spectra import welch_psd


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_psd(result: SimulationResult, path: str | Path, *, f_max: float = 500.0, label: str | None = None) -> Path:
    """Rod-acceleration PSD, Welch 512-sample Hamming, 50 % overlap, log scale, 0–``f_max`` Hz."""
    plt = _pyplot()
    f, psd = welch_psd(result["rod_acceleration"], result.sample_rate)
    keep = f <= f_max
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(f[keep], psd[keep], lw=1.2, label=label or result.parameters.name)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("rod acceleration PSD [(m/s²)²/Hz]")
    ax.set_title("Rod acceleration PSD (Welch, Hamming 512, 50 % overlap, fs = "
                 f"{result.sample_rate:.0f} Hz)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure_file(fig, path, dpi=120)
    plt.close(fig)
    return Path(path)


def plot_time_window(result: SimulationResult, path: str | Path, *, start: float | None = None,
                     length: float = 0.5) -> Path:
    """Drive, damper force and rod acceleration over a ``length`` [s] window."""
    plt = _pyplot()
    t = result.time
    start = t[len(t) // 2] if start is None else start
    sel = (t >= start) & (t < start + length)
    fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
    axes[0].plot(t[sel], 1e3 * result["command_displacement"][sel], lw=1, label="command")
    axes[0].plot(t[sel], 1e3 * result["tube_displacement"][sel], lw=1, label="actuator (tube)")
    axes[0].set_ylabel("displacement [mm]")
    axes[0].legend(fontsize=8, loc="upper right")
    axes[1].plot(t[sel], result["damper_force"][sel], lw=1, color="C2", label="damper force on rod (+x)")
    axes[1].plot(t[sel], result["load_cell_force"][sel], lw=1, color="C3", alpha=0.7, label="load cell")
    axes[1].set_ylabel("force [N]")
    axes[1].legend(fontsize=8, loc="upper right")
    axes[2].plot(t[sel], result["rod_acceleration"][sel], lw=0.8, color="C4")
    axes[2].set_ylabel("rod acceleration [m/s²]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle("Time window (+x from the top fixation toward the actuator)", fontsize=9)
    fig.tight_layout()
    save_figure_file(fig, path, dpi=120)
    plt.close(fig)
    return Path(path)


def plot_tracking(response: dict, path: str | Path) -> Path:
    """Gain and phase of command → actuator displacement."""
    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
    a1.plot(response["frequency"], response["gain"], "o-")
    a1.axhline(1.0, color="k", lw=0.5)
    a1.set_ylabel("gain |x_act / x_cmd| [-]")
    a2.plot(response["frequency"], response["phase"], "o-", color="C1")
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("frequency [Hz]")
    for ax in (a1, a2):
        ax.grid(True, alpha=0.3)
    fig.suptitle("Tester tracking of the drive (H1 estimate)", fontsize=9)
    fig.tight_layout()
    save_figure_file(fig, path, dpi=120)
    plt.close(fig)
    return Path(path)
