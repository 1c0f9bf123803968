"""Sign conventions of force–velocity outputs.

Inside damperlab the damper force is the force on the rod, positive in +x, and the stroke is
positive in compression (docs/model.md): a rebound force is positive, a compression force
negative, the stroke velocity is positive in compression. F–v outputs are written in one of
two named conventions, which apply to every *signed* quantity of a result (forces, velocities,
displacements); energies, frequencies and amplitudes are unsigned.

``rebound-positive`` (default, the usual way of drawing a damper diagram)
    Rebound (tension) force positive, extension velocity and displacement positive. The gas
    force, which pushes the damper's ends apart, is negative. The F–v loop lies in the first
    (rebound) and third (compression) quadrants.
``compression-positive``
    Compression force positive, compression velocity and displacement positive; the gas force
    is positive. The loop again lies in the first (now compression) and third quadrants.

In both, the work ∮F dx of a cycle is the energy the damper dissipates (≥ 0).
"""

from __future__ import annotations

import difflib

from ..errors import InputError

REBOUND_POSITIVE = "rebound-positive"
COMPRESSION_POSITIVE = "compression-positive"
CONVENTIONS = (REBOUND_POSITIVE, COMPRESSION_POSITIVE)
DESCRIPTIONS = {
    REBOUND_POSITIVE: "rebound force, extension velocity and displacement positive (gas force negative)",
    COMPRESSION_POSITIVE: "compression force, compression velocity and displacement positive (gas force positive)",
}
SHORT_LABELS = {REBOUND_POSITIVE: "rebound +", COMPRESSION_POSITIVE: "compression +"}


def check_convention(name: str) -> str:
    """``name`` if it is a known convention; InputError suggesting the nearest one otherwise."""
    if name in CONVENTIONS:
        return name
    hint = difflib.get_close_matches(str(name), CONVENTIONS, n=1, cutoff=0.4)
    suggestion = f"; did you mean {hint[0]!r}?" if hint else ""
    raise InputError(f"unknown sign convention {name!r} (known: {', '.join(CONVENTIONS)}){suggestion}")


def sign_from_rebound_positive(name: str) -> float:
    """Factor [-] turning a rebound-positive signed value into convention ``name`` (+1 or −1)."""
    return 1.0 if check_convention(name) == REBOUND_POSITIVE else -1.0
