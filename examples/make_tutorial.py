"""Writes ``examples/tutorial.ipynb`` from the cells below (run: ``python examples/make_tutorial.py``).

The notebook is kept without outputs; ``tests/test_notebook.py`` executes it with nbclient.
"""

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

CELLS = [
    ("md", """# damperlab tutorial: simulate → compare two designs → calibrate → sensitivity → F–v

Every step is short (2 s records, a few iterations, two factors) so that the notebook runs in
well under a minute; drop the shortcuts (`test.duration`, `max_iterations`, the factor subset)
for real work. Nothing is downloaded: the paper's parameter set ships with damperlab."""),
    ("code", """%matplotlib inline
import dataclasses
import tempfile

import damperlab as dl
from damperlab.plotting._figure import new_figure
from damperlab.plotting.simulation import plot_tracking, psd_figure

work = tempfile.mkdtemp(prefix="damperlab-tutorial-")
paper = dl.replace(dl.default_parameters(), {"test.duration": 2.0})  # the paper's set, a 2 s test
drive = dl.RandomDrive.from_test(paper.test)                          # 0-30 Hz random, 1 mm rms, seed 0"""),
    ("md", """## 1. Simulate the paper's random test
A result shows its key numbers; `result["rod_acceleration"]` is the signal in m/s², `result.psd()`
its Welch PSD with the paper's preset and `result.to_xarray()` the whole run with units."""),
    ("code", """result = dl.simulate(paper, drive)
result"""),
    ("md", """## 2. Compare two designs in one figure
A softer topmount (140 kN/m instead of 190 kN/m). Plotting functions take one result, a list, or a
mapping label → result, draw into your axes with `ax=`, and return the figure. Left: dB re 1 µm/s²
(ISO 1683) on a log-frequency axis; right: g²/Hz with 1 Hz resolution in the 0–30 Hz drive band."""),
    ("code", """soft = dataclasses.replace(dl.replace(paper, {"damper.topmount.stiffness": 1.4e5}), name="softer topmount")
soft_result = dl.simulate(soft, drive)
designs = {"paper": result, "softer topmount": soft_result}

fig = new_figure(11, 4)
left, right = fig.subplots(1, 2)
psd_figure(designs, ax=left, units="dB", log_frequency=True)
psd_figure(designs, ax=right, units="g2/Hz", resolution=1.0, f_max=40.0)
fig"""),
    ("code", """plot_tracking(designs)  # the tester's gain and phase; an overshoot above 10 % is flagged"""),
    ("md", """## 3. Calibrate (short)
A synthetic measurement from the virtual rig at a hidden topmount damping of 25 N s/m, with
accelerometer noise; the calibration starts from the paper's 44.75 N s/m and is told the noise floor."""),
    ("code", """from damperlab.calibration import FreeParameter
from damperlab.spectra import white_noise_psd

truth = dl.replace(paper, {"damper.topmount.damping": 25.0})
measurement = dl.synthesize(truth, drive, noise=0.01, seed=3, truth_paths=("damper.topmount.damping",))
fit = dl.calibrate(measurement, paper, free=[FreeParameter.parse("damper.topmount.damping")], method="lm",
                   max_iterations=4, workers=1, noise_floor=white_noise_psd(0.01))
fit"""),
    ("md", """## 4. Sensitivity (short)
The paper's one-at-a-time study cut to two factors and the ±10 % range: which one drives the
rod vibration in each band."""),
    ("code", """from damperlab.executor import make_executor
from damperlab.sensitivity import StudyDefinition, run_oat_study

definition = StudyDefinition()
keep = [f for f in definition.factors if f.name in ("topmount_stiffness", "piston_compression_valve")]
definition = dataclasses.replace(definition, factors=tuple(keep)).with_ranges(["low"])
with make_executor("serial") as executor:
    oat = run_oat_study(definition, fit.parameters, executor, f"{work}/runs", progress=False)
print(oat.summary())"""),
    ("md", """## 5. Force–velocity
The F–v characterisation of the calibrated design on the virtual tester (quick programme)."""),
    ("code", """from damperlab.fv import fv_from_model
from damperlab.plotting.fv import fv_curve

fv = fv_from_model(fit.parameters, "quick")
fv_curve(fv)"""),
    ("code", """fv  # the peak points; fv.to_xarray() holds loops and cycles with units"""),
    ("md", """Next: the same steps from the command line (`damperlab simulate`, `calibrate`, `sensitivity`,
`fv`, `optimize`) and one report of all of them: `damperlab report DIR ...`."""),
]


def build() -> nbformat.NotebookNode:
    cells = [new_markdown_cell(text) if kind == "md" else new_code_cell(text) for kind, text in CELLS]
    return new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                              "language": "python"}})


if __name__ == "__main__":
    path = Path(__file__).with_name("tutorial.ipynb")
    nbformat.write(build(), path)
    print(f"wrote {path}")
