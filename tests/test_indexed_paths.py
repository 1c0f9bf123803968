"""One element of an array as a parameter: a shim's thickness in replace, fits, calibration and studies."""

import numpy as np
import pytest

import damperlab as dl
from damperlab.errors import ParameterError
from damperlab.parameters import field_info, leaves, value_at
from damperlab.valves import physical_valves

T0 = "damper.valves.piston_rebound.shim_thicknesses[0]"
B0 = "damper.valves.base_compression.shim_thicknesses[0]"


@pytest.fixture(scope="module")
def disc():
    return physical_valves(dl.default_parameters())[0]


def test_indexed_paths_read_write_and_refuse(disc):
    stack = disc.damper.valves.piston_rebound.shim_thicknesses
    assert value_at(disc, T0) == stack[0] and leaves(disc)[T0] == stack[0]
    assert field_info(T0)["unit"] == "m" and field_info(T0)["range"][:2] == (1e-6, 0.01)
    moved = dl.replace(disc, {T0: {"value": 0.5, "unit": "mm"}, T0.replace("[0]", "[2]"): 4e-4})
    assert moved.damper.valves.piston_rebound.shim_thicknesses == (5e-4, stack[1], 4e-4)
    assert dl.parameter_hash(moved) != dl.parameter_hash(disc)
    for bad, match in (({T0.replace("[0]", "[3]"): 1e-4}, "has 3 elements"),
                       ({"damper.topmount.stiffness[0]": 1.0}, "not an array"),
                       ({T0: "thick"}, "expected a number"),
                       ({T0: 1.0}, r"shim_thicknesses\[0\]"),  # 1 m: outside the plausible range
                       ({T0: 1e-4, T0[:-3]: [1e-4] * 3}, "both given")):
        with pytest.raises(ParameterError, match=match):
            dl.replace(disc, bad)


def test_fv_fit_frees_one_shim(disc):
    """A base valve whose face shim is 25 % thicker: the fit finds the thickness from the F–v ladder."""
    from damperlab.fv import FVTarget, fit_fv, fv_from_model

    true = 1.25 * value_at(disc, B0)
    truth = dl.replace(disc, {B0: true})
    result = fv_from_model(truth, "quick")
    target = FVTarget(tuple(result["rebound_velocity"]), tuple(result["rebound_force"]),
                      tuple(0.05 * np.abs(result["rebound_force"])), tuple(-result["compression_velocity"]),
                      tuple(result["compression_force"]), tuple(0.05 * np.abs(result["compression_force"])))
    fit = fit_fv(target, disc, free=[B0], programme="quick")
    assert fit.fitted
    lo, hi = fit.intervals[0]
    assert lo <= true <= hi and fit.values[0] == pytest.approx(true, rel=0.05)


def test_study_factor_on_one_shim_plans_the_key_of_the_set_it_builds(disc):
    from damperlab.sensitivity.runs import plan_run

    run = plan_run(disc, {T0: 3e-4}, "one shim", {"what": "test"})
    assert run.parameter_hash == dl.parameter_hash(dl.replace(disc, {T0: 3e-4}))


def test_calibration_frees_one_shim(disc):
    """A rod-acceleration test (2 s) identifies the piston compression valve's face shim, 20 % thinner;
    from the nominal start alone both lm and trf stop in a local minimum (1.474e-4 m, residual 58x the
    noise: flagged), four starts find it. The base valve's shim barely moves the PSD: not identifiable."""
    p = dl.replace(disc, {"test.duration": 2.0})
    floor = dl.spectra.white_noise_psd(0.01, p.test.output_rate)
    shim = "damper.valves.piston_compression.shim_thicknesses[0]"
    true = 0.8 * value_at(p, shim)
    m = dl.synthesize(dl.replace(p, {shim: true}), noise=0.01, seed=3, truth_paths=[shim])
    bounds = f"{0.5 * value_at(p, shim)}:{1.5 * value_at(p, shim)}"
    r = dl.calibrate(m, p, free=[f"{shim}:{bounds}"], method="lm", multistart=4, noise_floor=floor)
    assert r.uncertainty.lower[0] <= true <= r.uncertainty.upper[0]
    assert r.estimate[0] == pytest.approx(true, rel=0.01) and m.metadata["truth"][shim] == true
    m = dl.synthesize(dl.replace(p, {B0: 0.8 * value_at(p, B0)}), noise=0.01, seed=3)
    r = dl.calibrate(m, p, free=[f"{B0}:{0.5 * value_at(p, B0)}:{1.5 * value_at(p, B0)}"], method="lm",
                     noise_floor=floor)
    assert not r.uncertainty.identifiable[0]
