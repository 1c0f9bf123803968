"""Hostile review, round 4: disc valves, problem files, F–v targets, noise and weights (each a bug found)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import damperlab as dl
from damperlab import valves as vl
from damperlab.calibration.problemfile import read_problem
from damperlab.calibration.testcase import CalibrationTest
from damperlab.cli import main
from damperlab.errors import InputError
from damperlab.fv import FVTarget
from damperlab.fv.target import load_target
from damperlab.parameters import DiscValve, load_parameters
from damperlab.physics.discvalve import annular_plate_stiffness, stack_stiffness
from damperlab.physics.valves import table_arrays, table_flow
from damperlab.spectra import white_noise_psd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from parameter_mutations import DISC, RandomChooser, mutate  # noqa: E402

E, NU, T, A = 2.06e11, 0.3, 2e-4, 0.011
RIGIDITY = E * T ** 3 / (12 * (1 - NU ** 2))
DISC_VALVE = dict(bleed_area=1e-6, port_area=3e-5, seat_radius=0.010, pressure_area=1.5e-4, max_lift=4e-4,
                  clamp_radius=0.004, preload_deflection=5e-5, shim_diameters=(0.022, 0.020),
                  shim_thicknesses=(2e-4, 2e-4))


# --------------------------------------------------------------------------- plate stiffness at both ends

def test_shims_without_a_clamp_radius_are_a_centre_clamped_plate():
    """clamp_radius is optional (default 0): b = 0 took log(0) (ValueError, a traceback from every command).
    The limit b → 0 is the solid plate held at its centre, k = 16π(1+ν)D/((3+ν)a²) (the classical
    simply supported plate under a central load, w = P a² (3+ν)/(16π(1+ν)D))."""
    expected = 16 * math.pi * (1 + NU) * RIGIDITY / ((3 + NU) * A ** 2)
    assert annular_plate_stiffness(0.0, A, T, E, NU) == pytest.approx(expected, rel=1e-12)
    # continuous into the annular solution
    assert annular_plate_stiffness(1e-9 * A, A, T, E, NU) == pytest.approx(expected, rel=1e-6)
    valve = DiscValve(**{**DISC_VALVE, "clamp_radius": 0.0})
    dp, q = vl.valve_points(valve, 870.0)
    assert np.all(np.isfinite(q)) and np.all(np.diff(q) >= 0) and q[-1] > 0


def test_shims_without_a_clamp_radius_in_a_file_through_the_cli(tmp_path, capsys):
    path = tmp_path / "noclamp.toml"
    path.write_text('[damper.valves.base_compression]\nkind = "disc"\nbleed_area = 1e-6\nport_area = 3e-5\n'
                    'seat_radius = 0.01\npressure_area = 1.5e-4\nmax_lift = 4e-4\nshim_diameters = [0.022]\n'
                    'shim_thicknesses = [2e-4]\n')
    assert main(["valves", "--params", str(path), "--out", str(tmp_path / "out"), "--no-figures"]) == 0
    assert "base_compression     disc" in capsys.readouterr().out


@pytest.mark.parametrize("gap", [1e-4, 1e-6, 1e-8, 1e-10])
def test_plate_near_the_clamp_tends_to_the_cantilever_strip(gap):
    """b/a → 1: the closed form cancelled O(1) terms to O((1−β)³) in floats (at 1 − β = 1e-6 it gave
    0.057 of the strip value, at 1e-9 1e-9 of it). The strip limit 3D·2πa/(a − b)³ holds to O(1 − β)."""
    b = A * (1 - gap)
    strip = 3 * RIGIDITY * 2 * math.pi * A / (A - b) ** 3
    assert annular_plate_stiffness(b, A, T, E, NU) / strip == pytest.approx(1.0, abs=2 * gap)


def test_plate_stiffness_unchanged_where_floats_suffice():
    """The float path below β = 0.999 is the shipped one (values of tests/test_disc_valve.py stand)."""
    ks = [annular_plate_stiffness(beta * A, A, T, E, NU) for beta in (0.2, 0.45, 0.8, 0.99, 0.999, 0.9991)]
    assert all(k2 > k1 for k1, k2 in zip(ks, ks[1:]))
    ratio = [annular_plate_stiffness(beta * A, A, T, E, NU) * (A - beta * A) ** 3 / (6 * math.pi * RIGIDITY * A)
             for beta in (0.999, 0.9991)]  # the two paths meet at the switch
    assert ratio[1] == pytest.approx(ratio[0], rel=2e-4)


# --------------------------------------------------------------------------- what `valves` shows is what runs

def test_disc_valve_flow_beyond_its_tabulation_is_the_models():
    """The model runs a disc valve as its table up to max_pressure, continued linearly; valve_flow (the
    `valves` command, the report, its figure) evaluated the law there instead: with max_pressure = 10 bar
    it showed twice the model's flow at 50 bar, with 10 mbar four times."""
    for max_pressure in (1e6, 1e3):
        valve = DiscValve(**{**DISC_VALVE, "max_pressure": max_pressure})
        x, y, d = table_arrays(*vl.valve_points(valve, 870.0))
        dp = np.array([0.5 * max_pressure, 2e6, 5e6])
        model = np.array([table_flow(p, x[None], y[None], d[None], 0, len(x)) for p in dp])
        shown = vl.valve_flow(valve, dp, 870.0)
        np.testing.assert_allclose(shown[1:], model[1:], rtol=1e-9)
        law = vl.disc_valve_flow(valve, dp[:1], 870.0)
        np.testing.assert_allclose(shown[:1], law, rtol=1e-12)  # inside the tabulation: the law


# --------------------------------------------------------------------------- hostile files and values

def _problem(tmp_path, test_lines: str, top: str = "") -> Path:
    (tmp_path / "m.csv").write_text("time,rod_acceleration\n0,0\n")  # read only after the keys are checked
    path = tmp_path / "problem.toml"
    path.write_text(top + '[[test]]\nkind = "random"\nfile = "m.csv"\n' + test_lines)
    return path


@pytest.mark.parametrize("lines, key", [('name = 3\n', "name"),
                                        ('name = "r1"\nweight = 1e300\n', "weight"),
                                        ('name = "r1"\nweight = 1e-300\n', "weight")])
def test_problem_file_refuses_a_non_string_name_and_absurd_weights(tmp_path, lines, key):
    """name = 3 was taken as the test "3"; weight = 1e300 overflowed the sandwich covariance (every
    interval NaN, every unknown 'not identifiable', exit 0)."""
    path = _problem(tmp_path, lines)
    with pytest.raises(InputError, match=f"problem.toml.*{key}") as info:
        read_problem(path)
    assert "\n" not in str(info.value)


def test_calibration_test_weight_is_bounded_in_the_api():
    target = FVTarget((0.1,), (500.0,), (50.0,), (0.1,), (-400.0,), (40.0,))
    for weight in (1e300, 1e-300):
        with pytest.raises(InputError, match="weight"):
            CalibrationTest("t", "fv", target=target, weight=weight)
    assert CalibrationTest("t", "fv", target=target, weight=1e3).weight == 1e3


def test_huge_noise_rms_is_an_input_error_not_an_overflow(tmp_path):
    """noise_rms = 1e308 raised OverflowError from 2·rms² (traceback, exit 1)."""
    with pytest.raises(InputError, match="rms"):
        white_noise_psd(1e308, 2000.0)
    path = _problem(tmp_path, 'name = "r1"\nnoise_rms = 1e308\n')
    (tmp_path / "m.csv").write_text("time,command_displacement,rod_acceleration\n"
                                    + "".join(f"{i / 2000},{0.001 * math.sin(i)},{math.cos(i)}\n"
                                              for i in range(2048)))
    with pytest.raises(InputError, match="problem.toml.*noise_rms"):
        read_problem(path)


def test_a_netcdf_that_is_no_fv_result_is_an_input_error(tmp_path):
    """A measurement .nc (or a corrupt one) given as an F–v target (fv --target, calibrate --target,
    a problem file's fv test, diagnose --golden-fv) raised KeyError/OSError from xarray/h5py."""
    import xarray as xr

    measurement = tmp_path / "measurement.nc"
    xr.Dataset({"rod_acceleration": ("time", np.zeros(8))}, coords={"time": np.arange(8.0)}).to_netcdf(
        measurement, engine="h5netcdf")
    corrupt = tmp_path / "corrupt.nc"
    corrupt.write_bytes(measurement.read_bytes()[:300])
    for path in (measurement, corrupt):
        with pytest.raises(InputError, match=path.name) as info:
            load_target(path)
        assert "\n" not in str(info.value)
    assert main(["fv", "--target", str(measurement), "--out", str(tmp_path / "o"), "--no-figures",
                 "--no-progress"]) == 2


# --------------------------------------------------------------------------- disc valves in the fuzz corpus

def test_mutated_disc_valve_files_load_cleanly_and_tabulate(tmp_path):
    """The shared corpus has a disc-valve sample; every mutation of it is a one-line InputError naming the
    file, or a set whose disc valves tabulate to a finite, monotone law (120 seeded cases, ~1 s)."""
    path = tmp_path / "mutated.toml"
    valid = 0
    for i in range(120):
        _, data = mutate(RandomChooser(4000 + i), DISC)
        path.write_bytes(data)
        try:
            params = load_parameters(path)
        except InputError as exc:
            assert "\n" not in str(exc) and "mutated.toml" in str(exc), str(exc)
            continue
        valid += 1
        for name in ("base_compression", "base_intake"):
            valve = getattr(params.damper.valves, name)
            if isinstance(valve, DiscValve):
                dp, q = vl.valve_points(valve, params.damper.fluid.reference_density)
                assert np.all(np.isfinite(q)) and np.all(np.diff(dp) > 0) and np.all(np.diff(q) >= 0), (i, name)
    assert valid >= 3  # the loop reaches the tabulation, not only the loader
    assert dl.InputError is InputError


# --------------------------------------------------------------------------- open: the stack's lever rule

# found by review round 4 (the lever-ratio rule gave 3.0 and ~1000); fixed by the contact model of the stack
@pytest.mark.parametrize("backing_span, beam_ratio", [(0.5, 1.641), (0.001, 1.001)])
def test_a_short_backing_shim_stiffens_the_stack_as_beam_theory_says(backing_span, beam_ratio):
    """Near-strip annulus (b/a = 0.99, plate/strip 0.995): face shim to the seat, a backing shim of the
    same thickness whose free span is ``backing_span`` of the face's. Beam theory (contact at the
    backing's tip, R = P(3L − l)/(4l)): k/k_face = 1/(3(1/3 − (3 − λ)²λ/24)), λ = l/L — 1.641 at
    λ = 0.5 and → 1 as λ → 0. The rule gives 3.0 and ~1000."""
    clamp, seat = 0.0099, 0.010
    backing = 2 * (clamp + backing_span * (seat - clamp))
    face = stack_stiffness(clamp, seat, (0.020,), (2e-4,), E, NU)
    both = stack_stiffness(clamp, seat, (0.020, backing), (2e-4, 2e-4), E, NU)
    assert both / face == pytest.approx(beam_ratio, rel=0.1)


@pytest.mark.parametrize("top, key", [('method = "bogus"\n', "method"), ('covariance = "hc4"\n', "covariance")])
def test_problem_file_names_itself_for_a_bad_method_or_covariance(tmp_path, top, key):
    """These were refused only by calibrate_tests, without the file or the key ("unknown method 'bogus'")."""
    with pytest.raises(InputError, match=f"problem.toml: {key} = "):
        read_problem(_problem(tmp_path, 'name = "r1"\n', top))


def test_a_diagnosis_candidate_needs_positive_bounds():
    """A change is log10(part/golden): a candidate free down to 0 (``friction:0:300`` by path) whose
    part estimate landed on that bound raised ValueError (math domain error) in the analysis."""
    from damperlab.diagnosis import PartFit, candidate_parameters, changes

    params = dl.default_parameters()
    cand = candidate_parameters(["damper.friction.max_force:0:300"], params)
    path = cand[0].path
    golden = PartFit("golden", params, {path: 30.0}, {path: 0.01}, {path: True}, {}, {}, {}, {})
    part = PartFit("part", params, {path: 0.0}, {path: 0.01}, {path: True}, {}, {}, {}, {})
    with pytest.raises(InputError, match="max_force"):
        changes(golden, part, cand)
    with pytest.raises(InputError, match="max_force.*positive"):
        dl.diagnose("golden.nc", "part.nc", params, ["damper.friction.max_force:0:300"])


def test_fv_fit_intervals_with_more_unknowns_than_points_flag_the_null_space():
    """With m residuals < n unknowns, the thin SVD had no row for the n − m null directions: every
    unknown got a finite standard error (and 'identifiable') though the target cannot fix them all."""
    from damperlab.fv.fit import _uncertainty

    rng = np.random.default_rng(0)
    _, se = _uncertainty(rng.normal(size=(2, 3)), np.ones(3), 0.0)
    assert np.isinf(se).any()
    jac = rng.normal(size=(8, 3))  # well posed: unchanged, finite
    _, se = _uncertainty(jac, np.ones(3), 0.1)
    assert np.all(np.isfinite(se))


def test_a_long_option_value_is_not_taken_for_a_file_name(tmp_path, capsys):
    """Every string option was tried as an input file for the manifest: a --free list over 255
    characters (ten paths with bounds) raised OSError 'File name too long' (traceback, exit 1)."""
    dyno = Path(__file__).resolve().parent / "data" / "dyno" / "t1_1_1_18_18_s1_n10_100psi.csv"
    free = ",".join(f"damper.valves.piston_rebound.no_such_field_{i}:1e-7:5e-5" for i in range(6))
    assert len(free) > 255
    code = main(["fv", "--measurement", str(dyno), "--fit", "--free", free, "--out", str(tmp_path / "o"),
                 "--no-figures", "--no-progress"])
    assert code == 2
    assert "no_such_field_0" in capsys.readouterr().err


@pytest.mark.parametrize("args", [["fv", "--programme", "a" * 300], ["fv", "--measurement", "a" * 300],
                                  ["calibrate", "--problem", "a" * 300 + ".toml"],
                                  ["diagnose", "--golden", "a" * 300, "--part", "b"]])
def test_a_file_name_too_long_is_a_clean_input_error(tmp_path, capsys, args):
    """Readers ask Path.is_file(), which raises OSError ENAMETOOLONG past 255 bytes (traceback, exit 1)."""
    assert main([*args, "--out", str(tmp_path / "o"), "--no-figures"]) == 2
    err = capsys.readouterr().err
    assert "too long" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
