"""CF-1.8 conventions (issue 13, item 9) on every netCDF file the demo's commands write:
``Conventions``, a ``long_name`` on every variable and UDUNITS ``units`` on every numeric one."""

import re
import textwrap

import numpy as np
import pytest
import xarray as xr

from damperlab._netcdf import cf_conventions, udunits
from damperlab.cli import main

# base and derived SI units the outputs use, as UDUNITS-2 spells them
SYMBOLS = {"m", "s", "kg", "N", "Pa", "Hz", "K", "J", "W", "rad", "1"}
FACTOR = re.compile(r"^(?P<sym>[A-Za-z]+|1)(\^?-?\d+)?$")

STUDY = textwrap.dedent("""\
    name = "cf check"
    frequency_range = [0, 100]
    bands = [[0, 50], [50, 100]]
    [ranges]
    low = [0.9, 1.1]
    [[factors]]
    name = "piston_rebound_valve"
    paths = ["damper.valves.piston_rebound.flow_scale"]
    """)


def is_udunits(unit: str) -> bool:
    """A product/quotient of known symbols with integer powers: 'm/s^2', 'm2 s-4 Hz-1', '1'."""
    factors = [f for f in re.split(r"[ /.*]+", unit.strip()) if f]
    return bool(factors) and all((m := FACTOR.match(f)) and m["sym"] in SYMBOLS for f in factors)


@pytest.fixture(scope="module")
def netcdf_files(tmp_path_factory):
    """The netCDF outputs of simulate, synthesize, calibrate, sensitivity and fv (short runs)."""
    root = tmp_path_factory.mktemp("cf")
    short = ["--set", "test.duration=1.0", "--no-progress"]
    measurement = root / "measurement.nc"
    (root / "study.toml").write_text(STUDY)
    commands = [
        ["simulate", *short, "--no-figures", "--out", str(root / "simulate")],
        ["synthesize", *short, "--out", str(measurement)],
        ["calibrate", "--measurement", str(measurement), *short, "--free", "damper.topmount.damping",
         "--max-iterations", "1", "--workers", "1", "--no-figures", "--out", str(root / "calibration")],
        ["sensitivity", "--study", str(root / "study.toml"), *short, "--scheduler", "serial", "--no-figures",
         "--out", str(root / "sensitivity")],
        ["fv", "--programme", "quick", "--no-progress", "--no-figures", "--out", str(root / "fv")],
    ]
    for argv in commands:
        assert main(argv) == 0, argv
    files = sorted(root.rglob("*.nc"))
    names = {p.name for p in files}
    assert {"result.nc", "measurement.nc", "calibration_signals.nc", "oat.nc", "fv.nc"} <= names
    return files


def test_every_netcdf_output_follows_cf_1_8(netcdf_files):
    problems = []
    for path in netcdf_files:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            if ds.attrs.get("Conventions") != "CF-1.8":
                problems.append(f"{path.name}: Conventions {ds.attrs.get('Conventions')!r}")
            for name, var in ds.variables.items():
                if not var.attrs.get("long_name"):
                    problems.append(f"{path.name}:{name}: no long_name")
                if np.issubdtype(var.dtype, np.number):
                    unit = var.attrs.get("units")
                    if not isinstance(unit, str) or not is_udunits(unit):
                        problems.append(f"{path.name}:{name}: units {unit!r}")
    assert problems == []


def test_simulation_result_round_trips_through_cf(netcdf_files):
    from damperlab import SimulationResult

    path = next(p for p in netcdf_files if p.name == "result.nc")
    result = SimulationResult.load(path)
    assert "Conventions" not in result.attrs and result.units["rod_acceleration"] == "m/s^2"
    assert result.to_xarray().attrs["Conventions"] == "CF-1.8"


def test_udunits_spelling():
    assert udunits("-") == "1" and udunits("") == "1" and udunits(None) == "1"
    assert udunits("(m/s^2)^2/Hz") == "m2 s-4 Hz-1" and is_udunits(udunits("(m/s^2)^2/Hz"))
    assert udunits("m/s^2") == "m/s^2" and is_udunits("m/s^2") and not is_udunits("-")
    ds = xr.Dataset({"w": ("f", [0.5], {"units": "-"}), "label": ("f", ["a"])}, coords={"f": ("f", [1.0])})
    cf = cf_conventions(ds)
    assert cf["w"].attrs == {"units": "1", "long_name": "w"} and "units" not in cf["label"].attrs
    assert ds["w"].attrs == {"units": "-"}  # the caller's dataset is left as it was


def test_welch_overlap_in_samples_as_scipy_takes_it():
    from scipy import signal

    from damperlab.errors import InputError
    from damperlab.spectra import welch_psd

    x = np.random.default_rng(3).normal(size=5000)
    _, p = welch_psd(x, 2000.0, noverlap=128)
    _, ref = signal.welch(x, fs=2000.0, window="hamming", nperseg=512, noverlap=128)
    assert np.allclose(p, ref)
    assert np.allclose(p, welch_psd(x, 2000.0, overlap=0.25)[1])  # the fraction gives the same
    for bad in (512, -1, 0.5):
        with pytest.raises(InputError, match="noverlap"):
            welch_psd(x, 2000.0, noverlap=bad)
