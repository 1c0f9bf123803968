"""Force–velocity (F–v) characterisation of the damper and fitting to a target F–v curve.

::

    from damperlab.fv import fv_from_model, fv_from_measurement, fit_fv, load_target
    sim = fv_from_model(parameters, "default")          # the F-v ladder on the virtual tester
    meas = fv_from_measurement("t1_1_1_18_18_s5_n10_50psi.csv")
    fit = fit_fv(load_target("spec.csv"), disc_valved,   # valve laws to meet a spec
                 ["damper.valves.piston_rebound.bleed_area", "piston_compression"], force_kind="damping")
    print(fit.verdict)                                   # "fitted" or e.g. "converged, 3 of 10 points outside ..."

Sign conventions: :mod:`damperlab.fv.conventions` (rebound-positive by default).
"""

from .characterise import fv_from_measurement, fv_from_model
from .fade import FadeResult, fade_coefficient, fade_from_measurement
from .conventions import COMPRESSION_POSITIVE, CONVENTIONS, REBOUND_POSITIVE
from .fit import DEFAULT_FREE, FVFit, compare_to_target, fit_fv
from .fit_points import FORCE_KINDS, damping_target
from .programme import PRESETS, FVProgramme, load_programme, programme_from_dict, save_programme
from .result import FVResult
from .signals import estimate_velocity, find_reversals, fundamental_frequency
from .target import FVTarget, load_target

__all__ = ["COMPRESSION_POSITIVE", "CONVENTIONS", "DEFAULT_FREE", "FORCE_KINDS", "FVFit", "FVProgramme", "FVResult",
           "FVTarget", "PRESETS", "REBOUND_POSITIVE", "compare_to_target", "damping_target", "estimate_velocity",
           "find_reversals", "fit_fv", "fundamental_frequency", "fv_from_measurement", "fv_from_model",
           "load_programme", "load_target", "programme_from_dict", "save_programme"]
__all__ += ["FadeResult", "fade_coefficient", "fade_from_measurement"]
