"""Figures of a design optimisation: PSD before/after, Pareto front, convergence.

One sign convention throughout (as in ``optimize.json`` and the CLI): the vibration change
is the band rms of a design re the nominal one in dB, negative = less vibration. Each
function takes one summary (``DesignResult.to_dict()`` / ``optimize.json``) or several
(a sequence or a mapping label → summary, overlaid), an optional ``ax=`` and ``path``, and
returns the Figure.
"""

from __future__ import annotations

from pathlib import Path

from ._figure import figure_axes, runs, write
from .simulation import psd_figure

CHANGE_LABEL = "band rms change [dB re nominal]\n(negative = less vibration)"


def _name(summary) -> str | None:
    return summary.get("optimised_parameter_set") if isinstance(summary, dict) else None


def _is_summary(item) -> bool:
    return isinstance(item, dict) and "pareto_front" in item


def psd_before_after(nominal, optimised, bands, path: str | Path | None = None, *, ax=None, **options):
    """Rod-acceleration PSD of the nominal and optimised designs with the objective's bands shaded.

    ``options`` go to :func:`damperlab.plotting.simulation.psd_figure` (``units``,
    ``log_frequency``, ``resolution``…).
    """
    options.setdefault("title", "Rod acceleration before and after optimisation (shaded: objective bands)")
    return psd_figure({"nominal design": nominal, "optimised design": optimised}, bands=bands, ax=ax, path=path,
                      **options)


def pareto(summaries, path: str | Path | None = None, *, labels=None, ax=None):
    """Every Pareto-optimal design: vibration change [dB] vs F–v deviation (> 1 = outside the band)."""
    fig, ax = figure_axes(ax, 6.5, 4.5)
    pairs = runs(summaries, labels, _name, _is_summary)
    for k, (label, summary) in enumerate(pairs):
        front = summary["pareto_front"]
        prefix = f"{label}: " if len(pairs) > 1 else ""
        ax.plot([p["fv_deviation"] for p in front], [p["objective_dB"] for p in front], "o-", color=f"C{k}",
                label=f"{prefix}Pareto front")
        ax.plot([1 - summary["fv_margin_optimised"]], [summary["objective_dB"]], "*", ms=14, color=f"C{k}",
                markeredgecolor="k", label=f"{prefix}chosen design ({summary['objective_dB']:+.2f} dB)")
    first = pairs[0][1]
    ax.axvline(1.0, color="k", ls="--", lw=0.8, label="edge of the F–v band")
    ax.plot([1 - first["fv_margin_nominal"]], [0.0], "ks", label="nominal design (0 dB)")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("F–v deviation, max |force − target| / tolerance [1]")
    ax.set_ylabel(CHANGE_LABEL)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return write(fig, path)


def convergence(summaries, path: str | Path | None = None, *, labels=None, ax=None):
    """Best penalised objective per generation (0 = the initial population)."""
    fig, ax = figure_axes(ax, 6.5, 3.5)
    for k, (label, summary) in enumerate(runs(summaries, labels, _name, _is_summary)):
        gens = [h["generation"] for h in summary["history"]]
        ax.plot(gens, [h["best_penalised_dB"] for h in summary["history"]], "o-", color=f"C{k}", label=label)
        ax.set_xticks(gens)
    ax.set_xlabel("generation [1] (0 = initial population)")
    ax.set_ylabel("best change + F–v penalty [dB]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return write(fig, path)
