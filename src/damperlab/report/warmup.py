"""Section of ``damperlab warmup`` folders: the paper's test before and after a warm-up."""

from __future__ import annotations

from typing import Sequence

from .blocks import Figures, Part, Section, Table
from .collect import OutputFolder
from .runs import pictures
from .story import Story

CHANGE_FLAG = 20.0  # [%] a band whose rms moves more than this is named in the summary


def warmup_section(folders: Sequence[OutputFolder], story: Story) -> Section:
    """Temperature and free gas reached by the warm-up, band rms before/after, the two figures."""
    ident = "sec-warmup"
    section = Section(ident, "Warm-up: temperature, aeration and the random test", [
        "The paper's random test before and after a warm-up with the thermal and gas-release physics on "
        "(docs/model.md, the paper's aeration finding)."])
    for f in folders:
        d = f.data if isinstance(f.data, dict) else {}
        start, end = d.get("initial_condition", {}), d.get("final_condition", {})
        warm = d.get("warm_up", {})
        if not start or not end:
            continue
        what = (f"{warm.get('duration_s', 0) / 60:.0f} min at {warm.get('velocity_m_s', float('nan')):.3g} m/s: "
                f"{start['temperature'] - 273.15:.1f} → {end['temperature'] - 273.15:.1f} °C, free gas "
                f"{start['free_gas'] * 1e6:.3g} → {end['free_gas'] * 1e6:.3g} mg")
        story.run("warm-up", f.label, what, ident)
        rows = [[f"{lo:g}–{hi:g}", a, b, c] for (lo, hi), a, b, c in zip(
            d.get("bands_Hz", []), d.get("rod_acceleration_rms_before_m_s2", []),
            d.get("rod_acceleration_rms_after_m_s2", []), d.get("change_percent", []))]
        moved = [f"{r[0]} Hz {r[3]:+.0f} %" for r in rows if abs(r[3]) > CHANGE_FLAG]
        if moved:
            story.verdict("warm-up", "warn", f"{f.label}: after the warm-up the rod acceleration moves by "
                          + ", ".join(moved), ident)
        story.key("oil temperature after the warm-up", f"{end['temperature'] - 273.15:.1f} °C", f.label, ident)
        blocks = [Table.of(f"Rod-acceleration rms per band before and after the warm-up ({f.label})",
                           ["band [Hz]", "before [m/s²]", "after [m/s²]", "change [%]"], rows, note=what)]
        section.parts.append(Part(f.label, blocks))
    section.parts.append(Part("Figures", [Figures([p for f in folders for p in pictures(f)])]))
    return section
