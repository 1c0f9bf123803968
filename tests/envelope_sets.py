"""Seeded random parameter sets for the accuracy envelope (suite and benchmarks/envelope.py)."""

from __future__ import annotations

import numpy as np

import damperlab as dl

ENVELOPE_PATHS = (
    "damper.topmount.stiffness", "damper.topmount.damping", "damper.topmount.moving_mass",
    "damper.friction.max_force", "damper.fluid.bulk_modulus", "damper.fluid.gas_oil_mass_ratio",
    "damper.geometry.gas_pressure", "damper.valves.piston_rebound.flow_scale",
    "damper.valves.piston_compression.flow_scale", "damper.valves.base_compression.flow_scale",
    "damper.valves.base_intake.flow_scale", "damper.valves.rod_guide.flow_scale", "test.drive_rms",
)


def envelope_sets(n: int, seed: int, duration: float = 10.0):
    """Yield ``n`` pairs (Parameters, factors): the 13 ENVELOPE_PATHS scaled log-uniformly in 0.5–2."""
    base = dl.replace(dl.default_parameters(), {"test.duration": duration})
    flat = dl.flatten(base)
    rng = np.random.default_rng(seed)
    for _ in range(n):
        factors = dict(zip(ENVELOPE_PATHS, np.exp(rng.uniform(np.log(0.5), np.log(2.0), len(ENVELOPE_PATHS)))))
        yield dl.replace(base, {p: flat[p] * f for p, f in factors.items()}), {p: round(float(f), 4) for p, f
                                                                              in factors.items()}
