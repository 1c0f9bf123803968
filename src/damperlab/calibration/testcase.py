"""One test of a multi-test calibration: what was measured, how it is compared, its weight and settings.

The kinds and their residuals are described in :mod:`damperlab.calibration.multitest`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError

KINDS = ("random", "fv", "sine")


WEIGHTS = (1e-6, 1e6)  # relative weights [J]: a million either way is beyond any sensible one (1e300 overflowed
# the intervals' squared scores: every interval NaN, every unknown "not identifiable")

@dataclass(frozen=True)
class CalibrationTest:
    """One test of a multi-test calibration.

    Parameters
    ----------
    name : str
        Unique name (letters, digits, ``_-.``); per-test unknowns are ``<path>@<name>``.
    kind : {"random", "fv", "sine"}
        ``random``: a rig measurement replayed through the model, log-PSD residual;
        ``fv``: an F–v ladder target, peak-force residual; ``sine``: a rig measurement with a
        sine drive, replayed, harmonics residual.
    measurement : Measurement or path-like, optional
        The rig measurement (``random``, ``sine``), read by :func:`damperlab.measurement.read_measurement`.
    target : FVTarget or path-like, optional
        The F–v target (``fv``), read by :func:`damperlab.fv.load_target`.
    weight : float
        Weight w_t > 0 of the test in the cost (see the module notes).
    set : mapping, optional
        Fixed parameter values of this test only, ``{path: value}`` (e.g.
        ``{"test.initial_temperature": 340.0}``); a per-test unknown starts from it.
    band : tuple of float
        ``random``: band of the residual [Hz].
    discard, fade_in : float
        ``random``, ``sine``: start transient left out, fade-in of the replay [s].
    welch : mapping, optional
        ``random``: Welch overrides.
    drive_channel : str, optional
        ``random``, ``sine``: channel replayed.
    noise_floor : float
        ``random``, ``sine``: accelerometer noise PSD [(m/s^2)^2/Hz]; sets the bootstrap and the
        lack-of-fit test of this test (0: not known; a sine test needs it).
    force_noise : float, optional
        ``fv``: standard deviation of a measured peak force [N]; None: the residual is scaled
        by the target's tolerance, and the lack-of-fit of this test is a band check.
    programme : FVProgramme or str, optional
        ``fv``: the ladder (default: the ``quick`` preset at the target's velocities and
        stroke amplitudes). Give the programme the target was measured with where it is
        known: the default commands the velocities the target *reached*, and the tester's
        lag then moves each point (on the ``quick`` ladder at a known truth, up to 2.4 N per
        point, 0.24 of a 10 N force noise; none with the target's own programme).
    truth : mapping, optional
        Known true values ``{path: value}`` (synthetic tests), for reports.
    harmonics : int
        ``sine``: harmonics of the drive frequency compared (those above the noise).
    """

    name: str
    kind: str = "random"
    measurement: Any = None
    target: Any = None
    weight: float = 1.0
    set: Mapping[str, float] = field(default_factory=dict)
    band: tuple = (0.0, 500.0)
    discard: float = 0.5
    fade_in: float = 0.1
    welch: Mapping | None = None
    drive_channel: str | None = None
    noise_floor: float = 0.0
    force_noise: float | None = None
    programme: Any = None
    truth: Mapping[str, float] | None = None
    harmonics: int = 3

    def __post_init__(self):
        name = str(self.name)
        if not name or any(not (c.isalnum() or c in "_-.") for c in name):
            raise InputError(f"test name {self.name!r}: use letters, digits and _ - . only")
        if self.kind not in KINDS:
            raise InputError(f"test {name}: kind {self.kind!r} is not one of {', '.join(KINDS)}")
        if self.kind in ("random", "sine") and self.measurement is None:
            raise InputError(f"test {name}: a {self.kind} test needs a measurement")
        if isinstance(self.harmonics, bool) or not isinstance(self.harmonics, int) or not 1 <= self.harmonics <= 50:
            raise InputError(f"test {name}: harmonics must be an integer from 1 to 50, got {self.harmonics!r}")
        if self.kind == "fv" and self.target is None:
            raise InputError(f"test {name}: an fv test needs a target")
        weight = self.weight
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not (
                WEIGHTS[0] <= weight <= WEIGHTS[1]):
            raise InputError(f"test {name}: weight must be a number from {WEIGHTS[0]:g} to {WEIGHTS[1]:g} "
                             f"(relative weights), got {weight!r}")
        if self.force_noise is not None and not (isinstance(self.force_noise, (int, float))
                                                 and math.isfinite(self.force_noise) and self.force_noise > 0):
            raise InputError(f"test {name}: force_noise must be a positive force [N], got {self.force_noise!r}")
        if not (isinstance(self.noise_floor, (int, float)) and math.isfinite(self.noise_floor)
                and self.noise_floor >= 0):
            raise InputError(f"test {name}: noise_floor must be a non-negative PSD, got {self.noise_floor!r}")
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "weight", float(weight))
        object.__setattr__(self, "set", {str(k): v for k, v in dict(self.set or {}).items()})


__all__ = ["KINDS", "WEIGHTS", "CalibrationTest"]
