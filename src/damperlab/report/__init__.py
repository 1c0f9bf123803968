"""The HTML report: one offline file telling what simulate, calibrate, sensitivity, fv and
optimize found — summary and verdicts first, then named tables and figures.

::

    from damperlab.report import build_report
    build_report(["demo-output"], "demo-output/report.html")
"""

from .build import build_report
from .collect import KIND_FILES, OutputFolder, ParameterSet, find_outputs, find_parameter_sets

__all__ = ["KIND_FILES", "OutputFolder", "ParameterSet", "build_report", "find_outputs", "find_parameter_sets"]
