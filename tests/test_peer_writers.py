"""The binary readers against files written by independent implementations (issue 15).

Writers: ``rpc3-file`` (RPC-III), ``hdf5storage`` (MAT v7.3 as MATLAB lays it out),
``scipy.io.savemat`` (MAT v5), npTDMS (its writer, and its test-file generator for
interleaved segments), xarray (netCDF-4 with CF time, netCDF-3). Each file is read back with
:func:`read_measurement`: exact length, values within the format's resolution, units to SI.
"""

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from damperlab.errors import InputError
from damperlab.measurement import read_measurement, read_rpc3_header
from damperlab.units import G0

FS, N = 2000.0, 5000
T = np.arange(N) / FS
ACC_G = 1.2 * np.sin(2 * np.pi * 13.7 * T) + 0.3 * np.sin(2 * np.pi * 171 * T) + 0.05  # [g]
DISP_MM = 6.0 * np.sin(2 * np.pi * 3.1 * T + 0.4)  # [mm]
PEER = Path(__file__).parent / "data" / "peer"


def _check(m, n=N, acc=ACC_G, disp=DISP_MM, atol_acc=1e-12, atol_disp=1e-12, rate=FS):
    assert m.n_samples == n
    assert m.sample_rate == pytest.approx(rate, rel=1e-9)
    assert m.units == {"rod_acceleration": "m/s^2", "tube_displacement": "m"}
    assert np.max(np.abs(m["rod_acceleration"] - acc[:n] * G0)) <= atol_acc * G0
    assert np.max(np.abs(m["tube_displacement"] - disp[:n] * 1e-3)) <= atol_disp * 1e-3


# --- RPC-III: rpc3-file --------------------------------------------------------------------

def _rpc3_file(path, datatype, pts_per_group, n=N, omit_samples=False):
    rpc3 = pytest.importorskip("rpc3")
    channels = [rpc3.Channel("rod_acceleration", "g", 1 / FS, ACC_G[:n]),
                rpc3.Channel("tube_displacement", "mm", 1 / FS, DISP_MM[:n])]
    rpc3.write(str(path), channels, datatype=datatype, pts_per_group=pts_per_group, omit_samples_param=omit_samples)
    return path


def _int16_step(values):
    """rpc3-file's int16 step: peak / (2**15 - 16); rounding errs by at most half of it."""
    return np.max(np.abs(values)) / (2**15 - 16)


@pytest.mark.parametrize("pts_per_group", [2048, 1024])
@pytest.mark.parametrize("datatype", [int, float])
def test_rpc3_file_5000_samples_read_as_5000(tmp_path, datatype, pts_per_group):
    path = _rpc3_file(tmp_path / "peer.rsp", datatype, pts_per_group)
    header = read_rpc3_header(path)
    assert int(header["SAMPLES"]) == N and int(header["FRAMES"]) * int(header["PTS_PER_FRAME"]) > N  # padded
    m = read_measurement(path)
    if datatype is int:
        _check(m, atol_acc=_int16_step(ACC_G) / 2 * 1.001, atol_disp=_int16_step(DISP_MM) / 2 * 1.001)
    else:
        _check(m, atol_acc=1.2e-7 * np.max(np.abs(ACC_G)), atol_disp=1.2e-7 * np.max(np.abs(DISP_MM)))


@pytest.mark.parametrize("datatype", [int, float])
def test_rpc3_file_without_samples_reads_frames_times_points(tmp_path, datatype):
    """No SAMPLES: the length is FRAMES × PTS_PER_FRAME (whole groups here, so nothing is padding)."""
    path = _rpc3_file(tmp_path / "whole.rsp", datatype, 512, n=4096, omit_samples=True)
    assert "SAMPLES" not in read_rpc3_header(path)
    m = read_measurement(path)
    assert m.n_samples == 4096
    tolerance = _int16_step(ACC_G) / 2 * 1.001 if datatype is int else 1.2e-7 * np.max(np.abs(ACC_G))
    assert np.max(np.abs(m["rod_acceleration"] / G0 - ACC_G[:4096])) <= tolerance


def test_rpc3_file_without_samples_and_partial_frame_keeps_the_declared_length(tmp_path):
    """Without SAMPLES a reader cannot tell padding from data: it reads what FRAMES declares."""
    path = _rpc3_file(tmp_path / "padded.rsp", float, 1024, omit_samples=True)
    header = read_rpc3_header(path)
    declared = int(header["FRAMES"]) * int(header["PTS_PER_FRAME"])
    m = read_measurement(path)
    assert m.n_samples == declared == 5120
    assert_allclose(m["rod_acceleration"][:N] / G0, ACC_G, atol=1e-6)


def test_rpc3_values_agree_with_the_peer_reader(tmp_path):
    rpc3 = pytest.importorskip("rpc3")
    path = _rpc3_file(tmp_path / "both.rsp", int, 1024)
    channels, _ = rpc3.read(str(path), as_dict=True)
    m = read_measurement(path)
    assert_allclose(m["rod_acceleration"], channels["rod_acceleration"].data * G0, rtol=1e-6, atol=1e-6)
    assert_allclose(m["tube_displacement"], channels["tube_displacement"].data * 1e-3, rtol=1e-6, atol=1e-9)


def _mts_header(records: dict, blocks: int) -> bytes:
    """Records padded with spaces after a NUL, as MTS RPC software writes them."""
    raw = b"".join(key.encode().ljust(32, b"\0") + (value.encode() + b"\0").ljust(96, b" ")
                   for key, value in records.items())
    return raw.ljust(blocks * 512, b"\0")


@pytest.mark.parametrize("suffix, time_type", [(".drv", "DRIVE"), (".tim", "RESPONSE"), (".rsp", "RESPONSE")])
def test_rpc3_headers_as_mts_writes_them(tmp_path, suffix, time_type):
    """Counts as reals, no DATA_TYPE (int16), space-padded values, big-endian data, extra keys."""
    n, per_frame, frames_per_group = 1000, 256, 2
    frames = -(-n // per_frame)
    groups = -(-frames // frames_per_group)
    per_group = per_frame * frames_per_group
    scale = 6.0 / 32752
    stored = np.zeros(groups * per_group)
    stored[:n] = np.round(DISP_MM[:n] / scale)
    records = {"FORMAT": "BINARY_IEEE_BIG_END", "NUM_HEADER_BLOCKS": "4", "NUM_PARAMS": "16",
               "FILE_TYPE": "TIME_HISTORY", "TIME_TYPE": time_type, "DELTA_T": "5.000000E-04",
               "CHANNELS": "1", "PTS_PER_FRAME": "2.560000E+02", "PTS_PER_GROUP": "512", "FRAMES": f"{frames}",
               "HALF_FRAMES": "0", "REPEATS": "1", "DESC.CHAN_1": "tube_displacement",
               "UNITS.CHAN_1": "mm", "SCALE.CHAN_1": f"{scale:.8E}", "PARTITIONS": "1"}
    path = tmp_path / f"mts{suffix}"
    path.write_bytes(_mts_header(records, 4) + stored.astype(">i2").tobytes())
    m = read_measurement(path)
    assert m.n_samples == frames * per_frame  # no SAMPLES: whole frames, the last group's padding dropped
    assert m.sample_rate == pytest.approx(FS)
    assert np.max(np.abs(m["tube_displacement"][:n] - DISP_MM[:n] * 1e-3)) <= scale / 2 * 1e-3 * 1.001


@pytest.mark.parametrize("key, value, message", [
    ("CHANNELS", str(10**12), "truncated RPC-III data"),
    ("NUM_HEADER_BLOCKS", str(10**12), "NUM_HEADER_BLOCKS=1000000000000 needs"),
    ("FRAMES", "1e10", "truncated RPC-III data"),
    ("SAMPLES", "6000", "SAMPLES=6000 is more than"),
    ("PTS_PER_GROUP", "-3", "must be a positive number"),
])
def test_rpc3_declared_sizes_checked_before_allocating(tmp_path, key, value, message):
    path = _rpc3_file(tmp_path / "bomb.rsp", int, 1024)
    raw = bytearray(path.read_bytes())
    header = read_rpc3_header(path)
    index = list(header).index(key)
    raw[index * 128 + 32:(index + 1) * 128] = value.encode().ljust(96, b"\0")
    path.write_bytes(bytes(raw))
    with pytest.raises(InputError, match=message) as info:
        read_measurement(path)
    assert str(path) in str(info.value)


# --- MAT v7.3: hdf5storage; MAT v5: scipy.io.savemat ---------------------------------------------

@pytest.mark.parametrize("column", [False, True])
def test_mat73_written_by_hdf5storage(tmp_path, column):
    hdf5storage = pytest.importorskip("hdf5storage")
    shape = (-1, 1) if column else (1, -1)
    path = tmp_path / "peer73.mat"
    hdf5storage.savemat(str(path), {"rod_acceleration": ACC_G.reshape(shape), "tube_displacement": DISP_MM.reshape(shape),
                                    "fs": FS, "units": {"rod_acceleration": "g", "tube_displacement": "mm"},
                                    "operator": "bench 2"}, fmt="7.3", store_python_metadata=False)
    import h5py

    with h5py.File(path, "r") as file:  # MATLAB's layout: class attributes, column-major storage
        assert file["rod_acceleration"].attrs["MATLAB_class"] == b"double"
        assert file["rod_acceleration"].shape == ((1, N) if column else (N, 1))  # an n×1 column is stored 1×n
        assert file["units"].attrs["MATLAB_class"] == b"struct"
    m = read_measurement(path)
    _check(m)
    assert m.metadata["mat_version"] == "7.3" and m.metadata["operator"] == "bench 2"


@pytest.mark.parametrize("oned_as", ["row", "column"])
@pytest.mark.parametrize("compress", [False, True])
def test_mat5_written_by_scipy(tmp_path, oned_as, compress):
    from scipy.io import savemat

    path = tmp_path / "peer5.mat"
    savemat(path, {"rod_acceleration": ACC_G, "tube_displacement": DISP_MM, "time": T + 2.0,
                   "units": {"rod_acceleration": "g", "tube_displacement": "mm", "time": "s"}, "rig": "MTS 849"},
            oned_as=oned_as, do_compression=compress)
    m = read_measurement(path)
    _check(m)
    assert m.metadata["start_time"] == pytest.approx(2.0) and m.metadata["rig"] == "MTS 849"


def test_mat5_struct_of_units_and_rate_in_ms(tmp_path):
    from scipy.io import savemat

    path = tmp_path / "ms.mat"
    savemat(path, {"rod_acceleration": ACC_G.reshape(-1, 1), "tube_displacement": DISP_MM.reshape(-1, 1),
                   "time": (T * 1e3).reshape(-1, 1), "units": {"rod_acceleration": "g", "tube_displacement": "mm",
                                                               "time": "ms"}})
    _check(read_measurement(path))


def test_mat73_declaring_1e10_samples_is_refused_before_allocating(tmp_path):
    import h5py

    path = tmp_path / "bomb73.mat"
    with h5py.File(path, "w", userblock_size=512) as file:
        file.create_dataset("rod_acceleration", shape=(1, 10**10), dtype="f8")  # never written: fill values
        file["rod_acceleration"].attrs["MATLAB_class"] = np.bytes_("double")
        file.create_dataset("fs", data=[[FS]])
    assert path.stat().st_size < 20_000
    with pytest.raises(InputError, match=r"declares shape \(1, 10000000000\).*more than a \d+-byte file"):
        read_measurement(path)


def test_hdf5_declaring_1e10_samples_is_refused_before_allocating(tmp_path):
    import h5py

    path = tmp_path / "bomb.h5"
    with h5py.File(path, "w") as file:
        file.create_dataset("rod_acceleration", shape=(10**10,), dtype="f8", chunks=(4096,), compression="gzip")
        file.attrs["sample_rate"] = FS
    with pytest.raises(InputError, match="declares shape .* even compressed"):
        read_measurement(path)


# --- TDMS: npTDMS ------------------------------------------------------------------------------

def test_tdms_several_segments_with_waveform_properties(tmp_path):
    nptdms = pytest.importorskip("nptdms")
    path = tmp_path / "peer.tdms"
    cuts = [0, 1000, 1001, 3500, N]
    with nptdms.TdmsWriter(path) as writer:
        for k, (start, stop) in enumerate(zip(cuts[:-1], cuts[1:])):
            properties = {"wf_increment": 1 / FS, "wf_start_offset": 0.0, "wf_samples": stop - start}
            objects = [nptdms.RootObject({"operator": "bench 2"}), nptdms.GroupObject("Measured")] if k == 0 else []
            objects += [nptdms.ChannelObject("Measured", "rod_acceleration", ACC_G[start:stop],
                                             {**properties, "unit_string": "g"} if k == 0 else {}),
                        nptdms.ChannelObject("Measured", "tube_displacement", DISP_MM[start:stop].astype(np.float32),
                                             {**properties, "unit_string": "mm"} if k == 0 else {})]
            writer.write_segment(objects)
    m = read_measurement(path)
    _check(m, atol_disp=6e-7 * 6)  # float32 displacement
    assert m.metadata["operator"] == "bench 2" and m.metadata["tdms_group"] == "Measured"


def test_tdms_interleaved_segments_from_nptdms_generator(tmp_path):
    util = pytest.importorskip("nptdms.test.util")
    float64 = 10

    def props(unit):
        return {"wf_increment": (float64, util.hexlify_value("<d", 1 / FS)),
                "unit_string": (0x20, util.hexlify_value("<I", len(unit)) + util.string_hexlify(unit))}

    generated = util.GeneratedFile()
    halves = [(0, 2600), (2600, N)]
    for k, (start, stop) in enumerate(halves):
        channels = [util.channel_metadata("/'Measured'/'rod_acceleration'", float64, stop - start,
                                          props("g") if k == 0 else None),
                    util.channel_metadata("/'Measured'/'tube_displacement'", float64, stop - start,
                                          props("mm") if k == 0 else None)]
        metadata = util.segment_objects_metadata(*channels)
        data = np.column_stack([ACC_G[start:stop], DISP_MM[start:stop]]).astype("<f8").tobytes()  # interleaved
        generated.add_segment(("kTocMetaData", "kTocRawData", "kTocNewObjList", "kTocInterleavedData"), metadata,
                              data, binary_data=True)
    path = tmp_path / "interleaved.tdms"
    path.write_bytes(generated._get_contents())
    _check(read_measurement(path))


# --- netCDF: xarray -----------------------------------------------------------------------------

def _dataset(time, time_attrs=None):
    import xarray as xr

    return xr.Dataset({"rod_acceleration": ("time", ACC_G, {"units": "g"}),
                       "tube_displacement": ("time", DISP_MM, {"units": "mm"})},
                      coords={"time": ("time", time, time_attrs or {})})


def test_netcdf_cf_datetime_time(tmp_path):
    start = np.datetime64("2024-05-01T12:00:00", "ns")
    time = start + (np.arange(N) * 500_000).astype("timedelta64[ns]")  # 2 kHz
    path = tmp_path / "cf.nc"
    _dataset(time).to_netcdf(path, engine="h5netcdf")
    import h5py

    with h5py.File(path, "r") as file:
        assert " since 2024-05-01" in str(file["time"].attrs["units"])
    m = read_measurement(path)
    _check(m)
    assert m.metadata["time_reference"].startswith("2024-05-01")


def test_netcdf_cf_timedelta_time(tmp_path):
    path = tmp_path / "td.nc"
    _dataset((np.arange(N) * 500).astype("timedelta64[us]")).to_netcdf(path, engine="h5netcdf")
    _check(read_measurement(path))


def test_netcdf_explicit_cf_units_and_classic_format(tmp_path):
    path = tmp_path / "classic.nc"
    _dataset(T * 1e3, {"units": "milliseconds since 2024-05-01 00:00:00"}).to_netcdf(path, engine="scipy")
    assert path.read_bytes()[:3] == b"CDF"
    m = read_measurement(path)
    _check(m)
    assert m.metadata["time_reference"] == "2024-05-01 00:00:00"


def test_netcdf_unknown_cf_time_unit_is_refused(tmp_path):
    path = tmp_path / "months.nc"
    _dataset(T, {"units": "fortnights since 2024-05-01"}).to_netcdf(path, engine="h5netcdf")
    with pytest.raises(InputError, match="unknown CF time unit 'fortnights since 2024-05-01'"):
        read_measurement(path)


# --- committed samples ------------------------------------------------------------------------------

@pytest.mark.parametrize("name, n", [("rpc3file_int16_2048.rsp", N), ("rpc3file_float32_1024.rsp", N)])
def test_committed_peer_samples(name, n):
    m = read_measurement(PEER / name)
    assert m.n_samples == n and m.sample_rate == pytest.approx(FS)
    assert np.max(np.abs(m["rod_acceleration"] / G0 - ACC_G)) <= _int16_step(ACC_G) / 2 * 1.001
