"""Measurement readers: round trips through each format's own library, bad files, real dyno data."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from damperlab.errors import InputError
from damperlab.measurement import (Measurement, parse_dyno_filename, read_dyno_csv, read_measurement,
                                   read_rpc3_header, write_rpc3)
from damperlab.units import G0

DYNO = Path(__file__).parent / "data" / "dyno"
FS = 2000.0
N = 1500


@pytest.fixture
def signals():
    """File-unit signals: acceleration [g], displacement [mm], temperature [degC]."""
    rng = np.random.default_rng(11)
    t = np.arange(N) / FS
    return {"time": t,
            "rod_acceleration": 0.5 * np.sin(2 * np.pi * 40 * t) + 0.05 * rng.standard_normal(N),
            "tube_displacement": 2.0 * np.sin(2 * np.pi * 3 * t),
            "temperature": 25.0 + 0.1 * rng.standard_normal(N)}


def check_si(m, signals, temperature=True):
    """The measurement holds ``signals`` converted to SI, at FS."""
    assert m.sample_rate == pytest.approx(FS, rel=1e-9)
    assert_allclose(m["rod_acceleration"], signals["rod_acceleration"] * G0, rtol=1e-6, atol=1e-9)
    assert_allclose(m["tube_displacement"], signals["tube_displacement"] * 1e-3, rtol=1e-6, atol=1e-12)
    assert m.units["rod_acceleration"] == "m/s^2" and m.units["tube_displacement"] == "m"
    if temperature:
        assert_allclose(m["temperature"], signals["temperature"] + 273.15, rtol=1e-9)
        assert m.metadata["temperature"] == pytest.approx(298.15, abs=0.05)


FILE_UNITS = {"rod_acceleration": "g", "tube_displacement": "mm", "temperature": "degC", "time": "s"}


# --- round trips -------------------------------------------------------------------------------

def test_csv_round_trip(tmp_path, signals):
    path = tmp_path / "test.csv"
    header = ", ".join(f"{name} [{FILE_UNITS[name]}]" for name in signals)
    np.savetxt(path, np.column_stack(list(signals.values())), delimiter=",", header=header, comments="",
               fmt="%.12g")
    m = read_measurement(path)
    check_si(m, signals)
    assert m.metadata["source"] == str(path) and m.metadata["format"] == "csv"
    assert not m.synthetic
    assert list(read_measurement(path, channels=["tube_displacement"]).channels) == ["tube_displacement"]


def test_csv_parenthesised_units_mapping_and_comment_metadata(tmp_path, signals):
    path = tmp_path / "rig.txt"
    lines = ["# synthetic: true", "# operator: bench 2", "Time (ms)\tAccel (m/s2)\tLVDT (mm)"]
    lines += [f"{1e3 * t:.17g}\t{a:.17g}\t{d:.17g}" for t, a, d in
              zip(signals["time"], signals["rod_acceleration"], signals["tube_displacement"])]
    path.write_text("\n".join(lines) + "\n")
    m = read_measurement(path, channels={"rod_acceleration": "Accel", "tube_displacement": "LVDT"})
    assert set(m.channels) == {"rod_acceleration", "tube_displacement"}
    assert_allclose(m["rod_acceleration"], signals["rod_acceleration"])
    assert_allclose(m["tube_displacement"], signals["tube_displacement"] * 1e-3)
    assert m.sample_rate == pytest.approx(FS)
    assert m.synthetic and m.metadata["operator"] == "bench 2"


def test_csv_without_time_takes_stated_rate_and_units_option(tmp_path, signals):
    path = tmp_path / "no_time.csv"
    rows = "\n".join(f"{a:.17g}" for a in signals["rod_acceleration"])
    path.write_text(f"# sample_rate: 2000\nrod_acceleration\n{rows}\n")
    m = read_measurement(path, units={"rod_acceleration": "g"})
    assert m.sample_rate == FS
    assert_allclose(m["rod_acceleration"], signals["rod_acceleration"] * G0)


def test_mat_v5_round_trip(tmp_path, signals):
    from scipy.io import savemat

    path = tmp_path / "test.mat"
    variables = {name: values[:, None] for name, values in signals.items() if name != "time"}  # column vectors
    savemat(path, {**variables, "fs": FS, "units": {k: v for k, v in FILE_UNITS.items() if k != "time"},
                   "operator": "bench 2"})
    m = read_measurement(path)
    check_si(m, signals)
    assert m.metadata["mat_version"] == "5" and m.metadata["operator"] == "bench 2"


def test_mat_v5_with_time_vector(tmp_path, signals):
    from scipy.io import savemat

    path = tmp_path / "timed.mat"
    savemat(path, {"time": signals["time"] + 5.0, "acc": signals["rod_acceleration"]})
    m = read_measurement(path, channels={"rod_acceleration": "acc"}, units={"rod_acceleration": "g"})
    assert m.sample_rate == pytest.approx(FS, rel=1e-9)
    assert m.metadata["start_time"] == pytest.approx(5.0)
    assert_allclose(m.time[[0, -1]], [0.0, (N - 1) / FS])


def _write_mat_v73(path, variables, units):
    """A MATLAB-like v7.3 file: HDF5 with a 512-byte user block, transposed arrays, MATLAB_class."""
    import h5py

    with h5py.File(path, "w", userblock_size=512) as file:
        for name, value in variables.items():
            column = np.asarray(value, dtype=float).reshape(-1, 1)  # a MATLAB n×1 column ...
            file.create_dataset(name, data=column.T)  # ... is stored transposed, shape (1, n)
            file[name].attrs["MATLAB_class"] = np.bytes_("double")
        group = file.create_group("units")
        group.attrs["MATLAB_class"] = np.bytes_("struct")
        for name, unit in units.items():
            group.create_dataset(name, data=np.array([[ord(c)] for c in unit], dtype=np.uint16))  # 1×k row → (k, 1)
            group[name].attrs["MATLAB_class"] = np.bytes_("char")
    text = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."
    with open(path, "r+b") as stream:
        stream.write(text.ljust(116, b" ") + b"\0" * 8 + b"\x00\x02" + b"IM")


def test_mat_v73_round_trip(tmp_path, signals):
    path = tmp_path / "test73.mat"
    variables = {name: values for name, values in signals.items() if name != "time"}
    _write_mat_v73(path, {**variables, "fs": [FS]}, {k: v for k, v in FILE_UNITS.items() if k != "time"})
    assert path.read_bytes()[:10] == b"MATLAB 7.3"
    m = read_measurement(path)
    check_si(m, signals)
    assert m.metadata["mat_version"] == "7.3"


def test_hdf5_round_trip(tmp_path, signals):
    import h5py

    path = tmp_path / "test.h5"
    with h5py.File(path, "w") as file:
        for name in ("rod_acceleration", "tube_displacement", "temperature"):
            file.create_dataset(name, data=signals[name]).attrs["units"] = FILE_UNITS[name]
        file.attrs["sample_rate"] = FS
        file.attrs["synthetic"] = 1
        file.attrs["rig"] = "virtual"
    m = read_measurement(path)
    check_si(m, signals)
    assert m.synthetic and m.metadata["rig"] == "virtual"


def test_netcdf_round_trip_with_time_coordinate(tmp_path, signals):
    import xarray as xr

    path = tmp_path / "test.nc"
    data = {name: ("time", signals[name], {"units": FILE_UNITS[name]})
            for name in ("rod_acceleration", "tube_displacement", "temperature")}
    dataset = xr.Dataset(data, coords={"time": ("time", signals["time"], {"units": "s"})}, attrs={"note": "x"})
    dataset.to_netcdf(path, engine="h5netcdf")
    m = read_measurement(path)
    check_si(m, signals)
    assert m.metadata["format"] == "netcdf" and m.metadata["note"] == "x"


def test_simulation_result_file_reads_as_measurement(tmp_path):
    from damperlab import SimulationResult, default_parameters

    t = np.arange(400) / FS
    signals = {"rod_acceleration": np.sin(2 * np.pi * 50 * t), "stroke": 1e-3 * t, "spool_position": t}
    units = {"rod_acceleration": "m/s^2", "stroke": "m", "spool_position": "-"}
    path = SimulationResult(t, signals, units, default_parameters(), {"output_rate": FS}).save(tmp_path / "run.nc")
    m = read_measurement(path)
    assert set(m.channels) == {"rod_acceleration", "stroke"}  # only canonical measurement channels
    assert m.sample_rate == pytest.approx(FS)
    assert_allclose(m["rod_acceleration"], signals["rod_acceleration"])


def test_tdms_round_trip(tmp_path, signals):
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    path = tmp_path / "test.tdms"
    with TdmsWriter(path) as writer:
        objects = [RootObject(properties={"operator": "bench 2"}), GroupObject("Test")]
        objects += [ChannelObject("Test", name, signals[name],
                                  properties={"wf_increment": 1.0 / FS, "unit_string": FILE_UNITS[name]})
                    for name in ("rod_acceleration", "tube_displacement", "temperature")]
        writer.write_segment(objects)
    m = read_measurement(path)
    check_si(m, signals)
    assert m.metadata["operator"] == "bench 2" and m.metadata["tdms_group"] == "Test"


def _measurement(signals, synthetic=False):
    return Measurement({"rod_acceleration": signals["rod_acceleration"] * G0,
                        "tube_displacement": signals["tube_displacement"] * 1e-3},
                       FS, {"rod_acceleration": "m/s^2", "tube_displacement": "m"}, {"source": "test"}, synthetic)


@pytest.mark.parametrize("data_type", ["SHORT_INTEGER", "FLOATING_POINT"])
def test_rpc3_round_trip(tmp_path, signals, data_type):
    original = _measurement(signals, synthetic=True)
    path = write_rpc3(tmp_path / "test.rsp", original, data_type=data_type, pts_per_frame=256)
    m = read_measurement(path)
    assert m.sample_rate == pytest.approx(FS, rel=1e-12) and m.n_samples == N  # padding of the last frame dropped
    assert m.synthetic and m.units == original.units
    for name, values in original.channels.items():
        peak = np.max(np.abs(values))
        tolerance = peak / 32767 / 2 if data_type == "SHORT_INTEGER" else peak * 1e-7
        assert np.max(np.abs(m[name] - values)) <= tolerance * 1.0001


def test_rpc3_layout_follows_the_format(tmp_path):
    """Header records of 128 bytes in 512-byte blocks, then groups of points channel after channel."""
    a, b = np.arange(1.0, 11.0), -np.arange(1.0, 11.0)
    m = Measurement({"stroke": a, "damper_force": b}, 100.0, {"stroke": "m", "damper_force": "N"})
    path = write_rpc3(tmp_path / "layout.tim", m, data_type="FLOATING_POINT", pts_per_frame=2, frames_per_group=2)
    raw = path.read_bytes()
    header = read_rpc3_header(path)
    assert raw[:6] == b"FORMAT" and raw[128:145] == b"NUM_HEADER_BLOCKS"
    assert list(header)[:3] == ["FORMAT", "NUM_HEADER_BLOCKS", "NUM_PARAMS"]
    assert int(header["NUM_PARAMS"]) == len(header)
    assert (header["CHANNELS"], header["PTS_PER_GROUP"], header["FRAMES"]) == ("2", "4", "5")
    offset = int(header["NUM_HEADER_BLOCKS"]) * 512
    stored = np.frombuffer(raw[offset:], dtype="<f4")
    assert stored.size == 3 * 2 * 4  # three groups of 4 points × 2 channels, last group padded
    assert_allclose(stored[:8], [1, 2, 3, 4, -1, -2, -3, -4])
    assert_allclose(stored[16:24], [9, 10, 0, 0, -9, -10, 0, 0])
    assert_allclose(read_measurement(path)["damper_force"], b)


def test_format_option_overrides_extension(tmp_path, signals):
    path = write_rpc3(tmp_path / "drive.bin", _measurement(signals))
    with pytest.raises(InputError, match="unknown file extension '.bin'"):
        read_measurement(path)
    assert read_measurement(path, format="rpc3").n_samples == N


# --- the Measurement ---------------------------------------------------------------------------

def test_measurement_time_getitem_and_immutability(signals):
    m = _measurement(signals)
    assert m.duration == pytest.approx(N / FS) and m.time[1] == pytest.approx(1 / FS)
    with pytest.raises(KeyError, match="available: rod_acceleration, tube_displacement"):
        m["stroke"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.sample_rate = 1.0
    with pytest.raises(ValueError):
        m["rod_acceleration"][0] = 1.0  # channels are read-only


def test_resample_keeps_the_band_and_removes_aliases():
    t = np.arange(4000) / FS
    m = Measurement({"stroke": 1e-3 * np.sin(2 * np.pi * 10 * t), "damper_force": np.sin(2 * np.pi * 400 * t)},
                    FS, {"stroke": "m", "damper_force": "N"})
    low = m.resample(500.0)
    assert low.sample_rate == 500.0 and low.n_samples == 1000
    assert low.metadata["resampled_from"] == FS
    inner = slice(100, -100)
    assert_allclose(low["stroke"][inner], 1e-3 * np.sin(2 * np.pi * 10 * low.time[inner]), atol=2e-6)
    assert np.max(np.abs(low["damper_force"][inner])) < 0.01  # 400 Hz is above the new 250 Hz Nyquist
    with pytest.raises(InputError, match="not a fraction"):
        m.resample(2000.0 * np.pi)


def test_rate_option_resamples(tmp_path, signals):
    path = write_rpc3(tmp_path / "test.rsp", _measurement(signals))
    assert read_measurement(path, rate=1000.0).n_samples == N // 2


# --- bad files -----------------------------------------------------------------------------------

def _csv(tmp_path, text, name="bad.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _mat_unequal(tmp_path):
    from scipy.io import savemat

    path = tmp_path / "unequal.mat"
    savemat(path, {"rod_acceleration": np.zeros(10), "stroke": np.zeros(12), "fs": FS,
                   "units": {"rod_acceleration": "g", "stroke": "mm"}})
    return path


def _h5_with_inf(tmp_path):
    import h5py

    path = tmp_path / "inf.h5"
    with h5py.File(path, "w") as file:
        file.create_dataset("stroke", data=[0.0, 1.0, np.inf, 2.0]).attrs["units"] = "mm"
        file.attrs["sample_rate"] = FS
    return path


def _tdms_two_increments(tmp_path):
    from nptdms import ChannelObject, TdmsWriter

    path = tmp_path / "rates.tdms"
    with TdmsWriter(path) as writer:
        writer.write_segment([
            ChannelObject("g", "stroke", np.zeros(8), {"wf_increment": 1e-3, "unit_string": "m"}),
            ChannelObject("g", "damper_force", np.zeros(8), {"wf_increment": 2e-3, "unit_string": "N"})])
    return path


def _truncated_rpc(tmp_path):
    path = write_rpc3(tmp_path / "cut.rsp", Measurement({"stroke": np.ones(2048)}, FS, {"stroke": "m"}))
    path.write_bytes(path.read_bytes()[:-100])
    return path


def _garbage(tmp_path, suffix):
    path = tmp_path / f"garbage{suffix}"
    path.write_bytes(bytes(range(256)) * 8)
    return path


BAD_FILES = {
    "missing channel": (lambda p: _csv(p, "time [s], acc [g]\n0, 1\n0.001, 2\n"), "missing channel 'force'",
                        {"channels": {"load_cell_force": "force"}}),
    "no canonical name": (lambda p: _csv(p, "time [s], acc [g]\n0, 1\n0.001, 2\n"), "no channel with a canonical", {}),
    "not a canonical key": (lambda p: _csv(p, "time [s], acc [g]\n0, 1\n0.001, 2\n"), "did you mean 'stroke'",
                            {"channels": {"strok": "acc"}}),
    "NaN": (lambda p: _csv(p, "time [s], stroke [mm]\n0, 1\n0.001, nan\n0.002, 2\n"),
            "channel 'stroke' has 1 NaN/inf value.*sample 1", {}),
    "inf": (_h5_with_inf, "channel 'stroke' has 1 NaN/inf", {}),
    "non-monotonic time": (lambda p: _csv(p, "time [s], stroke [mm]\n0, 1\n0.002, 1\n0.001, 2\n"),
                           "time is not increasing at sample 2", {}),
    "irregular time": (lambda p: _csv(p, "time [s], stroke [mm]\n0, 1\n0.001, 1\n0.002, 1\n0.004, 2\n0.005, 1\n"),
                       "irregular time", {}),
    "rate disagrees with time": (lambda p: _csv(p, "# sample_rate: 500\ntime [s], stroke [mm]\n0, 1\n0.001, 1\n"),
                                 "disagrees with the time vector", {}),
    "mismatched lengths": (_mat_unequal, r"different lengths \(rod_acceleration: 10, stroke: 12\)", {}),
    "unknown unit": (lambda p: _csv(p, "time [s], rod_acceleration [furlong/s^2]\n0, 1\n0.001, 2\n"),
                     "channel 'rod_acceleration'.*unknown acceleration unit 'furlong/s\\^2'", {}),
    "unknown temperature unit": (lambda p: _csv(p, "time [s], temperature [Rankine]\n0, 1\n0.001, 2\n"),
                                 "unknown temperature unit", {}),
    "units for an unread channel": (lambda p: _csv(p, "time [s], stroke [mm]\n0, 1\n0.001, 2\n"),
                                    "units given for channel.* not read: temperature", {"units": {"temperature": "K"}}),
    "no unit": (lambda p: _csv(p, "time [s], stroke\n0, 1\n0.001, 2\n"), "channel 'stroke'.*no unit given", {}),
    "empty file": (lambda p: _csv(p, ""), "empty file", {}),
    "header only": (lambda p: _csv(p, "time [s], stroke [mm]\n"), "no data rows", {}),
    "text in data": (lambda p: _csv(p, "time [s], stroke [mm]\n0, 1\n0.001, oops\n"), "unreadable data", {}),
    "no rate at all": (lambda p: _csv(p, "stroke [mm]\n1\n2\n"), "no time vector and no sample rate", {}),
    "unreadable mat": (lambda p: _garbage(p, ".mat"), "unreadable MAT file", {}),
    "unreadable hdf5": (lambda p: _garbage(p, ".h5"), "unreadable HDF5 file", {}),
    "unreadable netcdf": (lambda p: _garbage(p, ".nc"), "unreadable netCDF file", {}),
    "unreadable tdms": (lambda p: _garbage(p, ".tdms"), "unreadable TDMS file", {}),
    "different tdms increments": (_tdms_two_increments, "different wf_increment", {}),
    "not rpc": (lambda p: _garbage(p, ".rsp"), "not an RPC-III file", {}),
    "truncated rpc": (_truncated_rpc, "truncated RPC-III data", {}),
    "not utf-8 text": (lambda p: _garbage(p, ".csv"), "not a UTF-8 text file", {}),
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_bad_file_gives_input_error_naming_file_and_problem(tmp_path, case):
    make, message, options = BAD_FILES[case]
    path = make(tmp_path)
    with pytest.raises(InputError, match=message) as info:
        read_measurement(path, **options)
    assert str(path) in str(info.value)


def test_missing_file_and_unknown_format(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_measurement(tmp_path / "absent.csv")
    with pytest.raises(InputError, match="unknown format 'xlsx'"):
        read_measurement(_csv(tmp_path, "stroke [mm]\n1\n"), format="xlsx")


# --- the student dyno's real files ---------------------------------------------------------------

@pytest.fixture(scope="module")
def dyno():
    return {path.stem: read_measurement(path) for path in sorted(DYNO.glob("*.csv"))}


def test_dyno_files_load_with_plausible_values(dyno):
    assert len(dyno) == 4
    for name, m in dyno.items():
        assert m.metadata["format"] == "dyno" and set(m.channels) == {"damper_force", "stroke", "temperature"}
        assert m.sample_rate == 300.0 and 295 < m.metadata["native_sample_rate"] < 305
        force, stroke = m["damper_force"], m["stroke"]
        assert -140.0 < force.min() and force.max() < 230.0
        assert 0.036 < np.ptp(stroke) < 0.0385  # ≈ 37 mm stroke
        assert 0.012 < stroke.min() and stroke.max() < 0.051  # about the rig's own zero, not centred
        assert 297.0 < m.metadata["temperature"] < 300.0  # ≈ 25 °C
        assert m.metadata["test_settings"]["gas_precharge_psi"] == float(name.split("_")[-1][:-3])
    assert min(m["damper_force"].min() for m in dyno.values()) < -130.0
    assert max(m["damper_force"].max() for m in dyno.values()) > 220.0


def test_dyno_gas_force_offset(dyno):
    low, high = dyno["t1_1_1_18_18_s5_n10_50psi"], dyno["t1_1_1_18_18_s5_n10_150psi"]
    assert high["damper_force"].mean() > low["damper_force"].mean() + 20.0


def test_dyno_interpolation_keeps_samples_and_resamples(tmp_path):
    stamps = ["2025-11-14 19:00:00.000000", "2025-11-14 19:00:00.003334", "2025-11-14 19:00:00.006666",
              "2025-11-14 19:00:00.010000", "2025-11-14 19:00:00.013334"]
    rows = [f"{s},0,{10.0 * k},0,{20.0 + k},0,{25.0}" for k, s in enumerate(stamps)]
    header = "Timestamp,Force (V),Force (N),Displacement (V),Displacement (mm),Temperature (V),Temperature (C)"
    path = _csv(tmp_path, "\n".join([header] + rows) + "\n", name="t2_3_4_5_6_s1_n3_75psi.csv")
    m = read_dyno_csv(path)
    assert m.sample_rate == 300.0 and m.n_samples == 5  # median step 3.333 ms → 300.03 Hz → 300 Hz grid
    seconds = np.array([0.0, 0.003334, 0.006666, 0.010000, 0.013334])
    assert_allclose(m["damper_force"], np.interp(np.arange(5) / 300.0, seconds, [0.0, 10.0, 20.0, 30.0, 40.0]))
    assert abs(m["damper_force"][1] - 10.0) > 1e-3  # interpolated, not just relabelled
    assert_allclose(m["stroke"][[0, 3]], [0.020, 0.023])
    assert_allclose(m["temperature"], 298.15)
    assert m.metadata["test_settings"]["low_speed_rebound_clicks"] == 6
    assert read_dyno_csv(path, rate=600.0).n_samples == 10


def test_dyno_bad_timestamps(tmp_path):
    header = "Timestamp,Force (V),Force (N),Displacement (V),Displacement (mm),Temperature (V),Temperature (C)\n"
    back = header + "".join(f"2025-11-14 19:00:00.{us:06d},0,1,0,1,0,25\n" for us in (0, 3333, 2000, 9999))
    with pytest.raises(InputError, match="'Timestamp' is not increasing at row 4"):
        read_measurement(_csv(tmp_path, back, name="back.csv"))
    gap = header + "".join(f"2025-11-14 19:00:00.{us:06d},0,1,0,1,0,25\n" for us in (0, 3333, 6666, 99999))
    with pytest.raises(InputError, match="gap of .* a data dropout"):
        read_measurement(_csv(tmp_path, gap, name="gap.csv"))
    missing = "Timestamp,Force (N)\n2025-11-14 19:00:00.000000,1\n2025-11-14 19:00:00.003333,1\n"
    with pytest.raises(InputError, match="missing channel.*'Displacement \\(mm\\)'"):
        read_measurement(_csv(tmp_path, missing + "2025-11-14 19:00:00.006666,1\n", name="cols.csv"))


def test_dyno_file_name_fields():
    fields = parse_dyno_filename("t1_1_1_18_18_s5_n10_150psi")
    assert fields["nominal_speed"] == pytest.approx(0.127) and fields["cycles"] == 10
    assert fields["gas_precharge"] == pytest.approx(150 * 6894.757, rel=1e-6)
    assert "not certain" in fields["certainty"]
    assert set(parse_dyno_filename("my_test")) == {"certainty"}
