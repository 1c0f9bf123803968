"""Section of ``damperlab valves`` folders: each valve's law, cracking pressure, stiffness and flows."""

from __future__ import annotations

from typing import Sequence

from .blocks import Figures, Part, Section, Table
from .collect import OutputFolder
from .runs import pictures
from .story import Story

FIT_FLAG = 0.10  # a table whose nearest disc valve misses a point by more than this is named in the summary


def valves_section(folders: Sequence[OutputFolder], story: Story) -> Section:
    """One table per folder: kind, cracking pressure, stiffness, flows at reference drops, table-fit errors."""
    ident = "sec-valves"
    section = Section(ident, "Valves: characteristics and physical disc valves", [
        "Each restriction's law: a measured table or a disc valve (bleed orifice + preloaded shim stack; "
        "docs/model.md, \"Physical valves\"). Flows before a table's own flow scale."])
    for f in folders:
        d = f.data if isinstance(f.data, dict) else {}
        rows_in = d.get("valves", [])
        if not rows_in:
            continue
        pressures = list(rows_in[0].get("flow_l_min", {}))
        rows = []
        for r in rows_in:
            fit = r.get("fit") or {}
            rows.append([r.get("valve", ""), r.get("kind", ""), r.get("cracking_pressure_bar", ""),
                         (r["stiffness_N_m"] / 1e3) if "stiffness_N_m" in r else "",
                         *[r.get("flow_l_min", {}).get(p, "") for p in pressures],
                         (100 * fit["max_flow_error"]) if fit else ""])
            if fit and fit.get("max_flow_error", 0.0) > FIT_FLAG:
                story.verdict("valves", "info", f"{f.label}: the nearest disc valve to the {r['valve']} table misses "
                              f"a point by {100 * fit['max_flow_error']:.0f} % (one linear shim stack)", ident)
        discs = sum(r.get("kind") == "disc" for r in rows_in)
        story.run("valves", f.label, f"{discs} of {len(rows_in)} restrictions are disc valves", ident)
        blocks = [Table.of(f"Valve characteristics ({f.label})",
                           ["valve", "kind", "cracking [bar]", "stiffness [N/mm]",
                            *[f"q at {p} [l/min]" for p in pressures], "table fit max error [%]"], rows)]
        section.parts.append(Part(f.label, blocks))
    section.parts.append(Part("Figures", [Figures([p for f in folders for p in pictures(f)])]))
    return section
