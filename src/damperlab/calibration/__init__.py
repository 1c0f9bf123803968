"""Calibration of the model to a measured rod-acceleration spectrum (the paper's section 3).

The pipeline: :class:`CalibrationProblem` (measurement replayed through the model, eq. 19
residual over a band, free parameters with bounds and transforms) → an optimiser
(:mod:`~damperlab.calibration.optimisers`: ``lm``, ``trf``, ``gd``, ``nm`` or ``compare``) →
:mod:`~damperlab.calibration.uncertainty` and the lack-of-fit test
(:mod:`~damperlab.calibration.lackoffit`) at the optimum → :class:`CalibrationResult`
(calibrated TOML, ``calibration.json``, signals; reloadable). One call does it all::

    from damperlab.calibration import calibrate
    result = calibrate("test.csv", free=["damper.topmount.damping", "rig.servo_valve.damping_ratio"])
    print(result.summary())
    result.save("calibration")

Several tests at once (random tests, F–v ladders; shared or per-test unknowns, joint
intervals, per-test lack of fit): :func:`calibrate_tests` with :class:`CalibrationTest`
(:mod:`~damperlab.calibration.multitest`, ``multicheck``, ``multiresult``, ``problemfile``).
"""

from .calibrate import calibrate
from .evaluation import Evaluator, ModelPool
from .free import TABLE3, FreeParameter, free_parameters
from .multicalibrate import calibrate_tests
from .multiresult import MultiCalibrationResult
from .multitest import CalibrationTest, MultiProblem
from .lackoffit import effective_segments, lack_of_fit, noise_bootstrap
from .optimisers import METHODS, MethodRun, compare, comparison_table, run_method, start_points
from .problem import CalibrationProblem, pearson
from .result import CalibrationResult
from .uncertainty import Uncertainty, parameter_uncertainty

__all__ = ["METHODS", "TABLE3", "CalibrationProblem", "CalibrationResult", "CalibrationTest",
           "MultiCalibrationResult", "MultiProblem", "calibrate_tests", "Evaluator", "FreeParameter", "MethodRun",
           "ModelPool", "Uncertainty", "calibrate", "compare", "comparison_table", "effective_segments",
           "free_parameters", "lack_of_fit", "noise_bootstrap", "parameter_uncertainty", "pearson", "run_method",
           "start_points"]
