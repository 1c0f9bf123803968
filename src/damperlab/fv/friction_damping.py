"""The bristle micro-damping σ1 identified from a low-velocity rig test: the slow sine, then a small fast sine.

σ1 acts only while the bristles deflect (σ1·ż, ż ≈ 0 in steady sliding), so the default slow sine
(:func:`~damperlab.fv.friction_loop.friction_test_drive`, two reversals a cycle at 3 mm/s) barely
sees it: its Cramér–Rao standard error is 46 % of the default σ1 at 0.5 N of load-cell noise
(``python benchmarks/friction_fit.py --sigma1``). The programme here (``damperlab friction --programme
bristle-damping``) adds a second record after it, a ±0.5 mm sine at 2 Hz (:data:`DAMPING_AMPLITUDE`,
:data:`DAMPING_FREQUENCY`; 6.3 mm/s peak, any servo-hydraulic rig tracks it), whose reversals four
times a second each pass through the pre-sliding range where σ1 acts. :func:`fit_bristle_damping`
fits both records at once (:func:`~damperlab.fv.friction_joint.fit_shared_law`): one law F_0, F_S/F_C,
v_S, σ0, σ1 shared, the gas force and the valves' low-speed damping per record; A_p, σ2 and the side
friction held at the start set's values. Recovery and the intervals' coverage over noise seeds:
``python benchmarks/friction_fit.py --programme bristle-damping``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..drives import SineDrive
from ..errors import InputError
from ..parameters import Parameters
from .friction_joint import SharedLawFit, check_records, fit_shared_law
from .friction_loop import FrictionRecord, friction_test_drive, run_friction_test

NAMES = ("max_force", "breakaway_ratio", "stribeck_velocity", "bristle_stiffness", "bristle_damping")
"""The shared LuGre parameters :func:`fit_bristle_damping` identifies (``damper.friction.<name>``)."""
DAMPING_AMPLITUDE = 5e-4
"""The second record's sine amplitude [m] [J]: a few pre-sliding travels (F_C/σ0 ≈ 0.1 mm on the default set), so each
reversal passes through pre-sliding into sliding; in session 9's Cramér–Rao comparison (benchmarks/friction_fit.py
--sigma1, soft mount) ±0.2 mm at 5 Hz gave 36 % against ±0.5 mm at 2 Hz's 20 % (6 cycles each)."""
DAMPING_FREQUENCY = 2.0
"""Its frequency [Hz] [J]: 6.3 mm/s peak at ±0.5 mm, near the slow sine's speeds (valves in their linear low-speed range)."""
DAMPING_CYCLES = 30
"""Its default number of cycles [-]: 15 s of test (the σ1 error this gives is measured in docs/model.md, "Friction")."""
MOUNT_FREQUENCY = 200.0
"""[Hz] [J]: below this natural frequency sqrt(k/m)/2π of the rod on its mount (``damper.topmount``) the fit warns that
σ1 is biased. Measured noise-free (``benchmarks/friction_fit.py --programme bristle-damping [--topmount-scale 10]``;
100× in a one-off run of the same fit): σ1 −16 % at the default set's 69 Hz rubber topmount, −0.6 % at 10× its
stiffness (219 Hz), −0.1 % at 100×. Why (session 11, ``--sources``, tests/test_friction_mount.py): fitted to the
friction force alone σ1 is recovered, to the damper force (no mount in it) most of the bias remains, and it nearly
vanishes on stiff chambers; the rod's inertia is a small part, and reading the model through the mount
(``mount=True``) does not mend it. The bias is the chambers' first-order lag model's error under the stroke's fast
swings on a soft mount (σ1 and the compression chamber's lag both shape the force just after a reversal)."""
DAMPING_OUTPUT_RATE = 1000.0
"""Sampling of the second record [Hz] (and 2 solver substeps: 0.5 ms steps). Measured on the default set's records
(noise-free, not a test): 8 substeps moved σ1 by 0.2 % of σ1 (0.04 of its standard error), 4 kHz sampling by 0.6 %."""


def damping_test_drive(cycles: int = DAMPING_CYCLES) -> SineDrive:
    """The second record's drive: ±:data:`DAMPING_AMPLITUDE` at :data:`DAMPING_FREQUENCY` for ``cycles`` cycles."""
    if not (isinstance(cycles, (int, np.integer)) and not isinstance(cycles, bool) and cycles >= 2):
        raise InputError(f"bristle-damping test cycles = {cycles!r}: must be a whole number >= 2")
    return SineDrive(amplitude=DAMPING_AMPLITUDE, frequency=DAMPING_FREQUENCY, cycles=int(cycles))


def run_damping_tests(params: Parameters, slow: SineDrive | None = None, cycles: int = DAMPING_CYCLES, *,
                      noise: float = 0.0, seed: int = 0, substeps: int = 2,
                      method: str | None = None) -> list[FrictionRecord]:
    """The programme on the virtual tester: the slow sine (``slow``, default the friction test's) and the small sine.

    Noise of rms ``noise`` [N] is drawn with seed ``seed`` for the slow record and ``seed + 1`` for the second;
    ``method`` as :func:`~damperlab.fv.friction_loop.run_friction_test`.
    """
    fast = damping_test_drive(cycles)
    return [run_friction_test(params, slow or friction_test_drive(), noise=noise, seed=seed, substeps=substeps,
                              method=method),
            run_friction_test(params, fast, output_rate=DAMPING_OUTPUT_RATE, noise=noise, seed=seed + 1,
                              substeps=substeps, method=method)]


@dataclass(frozen=True)
class BristleDampingFit(SharedLawFit):
    """Result of :func:`fit_bristle_damping` (:class:`~damperlab.fv.friction_joint.SharedLawFit`, ``names``
    :data:`NAMES`, F_C at each record with the held A_p; ``warnings``: σ1 not determined by the records)."""

    source = "bristle damping fit"


def mount_warning(start: Parameters) -> list[str]:
    """The warning of :data:`MOUNT_FREQUENCY` when ``start``'s rod on its mount rings below it (else none)."""
    mount = start.damper.topmount
    natural = math.sqrt(mount.stiffness / mount.moving_mass) / (2 * math.pi)
    if natural >= MOUNT_FREQUENCY:
        return []
    return [f"bristle damping fit: the rod on its mount (damper.topmount, {mount.stiffness:.4g} N/m, "
            f"{mount.moving_mass:.4g} kg) rings at {natural:.3g} Hz, below {MOUNT_FREQUENCY:g} Hz: the loop model biases "
            "sigma1 there (-16 % at the default set's 69 Hz, -0.6 % at 219 Hz: the chambers' lag model under the "
            "rod's swings on its mount); test the damper pinned stiffly to the load cell "
            "(docs/model.md, \"Friction\")"]


def fit_bristle_damping(records, start: Parameters, *, level: float = 0.95, discard: float = 0.25,
                        chamber_lag: bool = True, seal_swing: bool = False, mount: bool = False) -> BristleDampingFit:
    """Fit one LuGre law, σ1 included, to the programme's records (module docstring).

    Parameters
    ----------
    records : sequence of FrictionRecord
        :func:`run_damping_tests`, or measurements of the same programme (at least two records; at least one
        of them must reverse inside a few pre-sliding travels for σ1 to be determined).
    start : Parameters
        Supplies A_p, σ2 and the side friction (held).
    level, discard, chamber_lag, seal_swing, mount
        As :func:`~damperlab.fv.friction_loop.fit_friction_loop` (``mount`` does not mend σ1's bias on a soft
        mount: :data:`MOUNT_FREQUENCY`).
    """
    records = check_records(records, "bristle damping fit", 2)
    fit = fit_shared_law(records, start, NAMES, level=level, discard=discard, chamber_lag=chamber_lag,
                         seal_swing=seal_swing, mount=mount, what="bristle damping fit", result=BristleDampingFit,
                         warnings=mount_warning(start))
    undetermined = []
    for name, (low, high) in zip(NAMES, fit.intervals):  # every one of NAMES is a positive quantity
        if not low > 0.0:
            advice = " (run more cycles of the small sine)" if name == "bristle_damping" else ""
            undetermined.append(f"bristle damping fit: {name}'s {level:.0%} interval [{low:.4g}, {high:.4g}] reaches "
                                f"zero: the records do not determine it{advice}")
    return dataclasses.replace(fit, warnings=fit.warnings + tuple(undetermined)) if undetermined else fit
