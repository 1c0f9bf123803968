"""damperlab: model-based design of twin-tube hydraulic dampers on a servo-hydraulic tester.

The public API::

    import damperlab as dl
    p = dl.default_parameters()
    result = dl.simulate(p, dl.RandomDrive.from_test(p.test))
    result["rod_acceleration"]
"""

from .drives import RandomDrive, ReplayDrive, SineDrive
from .errors import DamperlabError, InputError, ParameterError, SimulationError
from .parameters import (Parameters, default_parameters, derive, flatten, load_parameters, parameter_hash,
                         replace, save_parameters, to_toml)
from .result import SimulationResult
from .simulation import simulate, solver_error
from .calibration import calibrate
from .synthesize import synthesize, write_measurement

__all__ = ["DamperlabError", "InputError", "ParameterError", "Parameters", "RandomDrive", "ReplayDrive",
           "SimulationError", "SimulationResult", "SineDrive", "default_parameters", "derive", "flatten",
           "load_parameters", "parameter_hash", "replace", "save_parameters", "simulate", "solver_error",
           "to_toml", "calibrate", "synthesize", "write_measurement"]
