"""Lab files as labs write them: CSV layouts (European too), LabVIEW LVM, ASAM MDF4 (asammdf) and UFF 58 (pyuff).

Every file here is written independently of damperlab's readers: text files as Excel, DAQ
programs and LabVIEW lay them out (``lab_writers``), MDF4 by asammdf and UFF 58 by pyuff;
the stored samples in ``tests/data/formats`` come from ``make_samples.py`` there.
"""

from pathlib import Path

import numpy as np
import pytest

import fuzzing
from damperlab.errors import InputError
from damperlab.measurement import read_csv, read_dyno_csv, read_lvm, read_mdf4, read_measurement, read_uff58
from damperlab.units import G0, factor, unit_kind
from lab_writers import uff58_record, write_lab_csv, write_lvm, write_mdf4, write_uff58

DATA = Path(__file__).parent / "data" / "formats"
RATE, N = 1000.0, 300
T = np.arange(N) / RATE
STROKE_MM = 2.0 * np.sin(2 * np.pi * 5 * T) + 0.25
ACC_G = 0.5 * np.cos(2 * np.pi * 37 * T)
SIGNALS = {"Weg": (STROKE_MM, "mm"), "Beschleunigung": (ACC_G, "g")}
MAP = {"stroke": "Weg", "rod_acceleration": "Beschleunigung"}


def _check(m, rtol=1e-8, n=N, rate=RATE):  # text written with 9 significant digits
    assert m.n_samples == n and m.sample_rate == pytest.approx(rate, rel=1e-9)
    np.testing.assert_allclose(m["stroke"], STROKE_MM[:n] * 1e-3, rtol=rtol, atol=rtol * 2e-3)
    np.testing.assert_allclose(m["rod_acceleration"], ACC_G[:n] * G0, rtol=rtol, atol=rtol * 5)
    assert m.units == {"stroke": "m", "rod_acceleration": "m/s^2"}


# --- CSV --------------------------------------------------------------------------------------

CSV_LAYOUTS = {
    "excel-de: ; decimal comma, BOM, CRLF, header block": (
        dict(delimiter=";", decimal=",", header_block=["Prüfstand;Hydropuls 3", "Datum;15.12.2026", ""]),
        "semicolon delimiter, decimal comma"),
    "tab, decimal point": (dict(delimiter="\t", decimal=".", bom=False, crlf=False), "tab delimiter, decimal point"),
    "tab, decimal comma, units row, trailing tab": (
        dict(delimiter="\t", decimal=",", units_row=True, trailing_delimiter=True), "tab delimiter, decimal comma"),
    "comma, comments and key: value block": (
        dict(delimiter=",", decimal=".", bom=False, header_block=["# exported by DAQ 4.2", "Operator: J. Nowak"]),
        "comma delimiter, decimal point"),
    "semicolon, decimal point": (dict(delimiter=";", decimal=".", crlf=False), "semicolon delimiter, decimal point"),
}


@pytest.mark.parametrize("layout", list(CSV_LAYOUTS))
def test_csv_layouts_detected_and_read_exactly(tmp_path, layout):
    options, said = CSV_LAYOUTS[layout]
    path = write_lab_csv(tmp_path / "lab.csv", SIGNALS, RATE, **options)
    m = read_measurement(path, channels=MAP)
    _check(m)
    assert m.metadata["csv_layout"] == said
    assert m.metadata["channel_map"] == MAP and m.metadata["file_units"] == {"stroke": "mm", "rod_acceleration": "g"}


def test_csv_header_block_fields_become_metadata_and_a_stated_rate_is_used(tmp_path):
    path = tmp_path / "no_time.csv"
    rows = "\r\n".join(f"{x:.6f};{a:.6f}".replace(".", ",") for x, a in zip(STROKE_MM, ACC_G))
    path.write_text(f"Prüfstand;Hydropuls 3\r\nSampling rate;1 kHz\r\nWeg [mm];Beschleunigung [g]\r\n{rows}\r\n",
                    encoding="utf-8")
    m = read_csv(path, channels=MAP)
    assert m.sample_rate == 1000.0 and m.metadata["Prüfstand"] == "Hydropuls 3"
    _check(m, rtol=1e-6)


def test_csv_forced_delimiter_and_decimal(tmp_path):
    path = write_lab_csv(tmp_path / "eu.csv", SIGNALS, RATE)
    _check(read_measurement(path, channels=MAP, csv_delimiter=";", csv_decimal=","))
    _check(read_csv(path, channels=MAP, delimiter="semicolon", decimal="comma"))
    with pytest.raises(InputError, match="eu.csv") as info:  # forced wrongly: the data no longer parse
        read_measurement(path, channels=MAP, csv_delimiter=";", csv_decimal=".")
    assert "\n" not in str(info.value)
    with pytest.raises(InputError, match="delimiter '\\|' not supported"):
        read_csv(path, delimiter="|")
    rpc = tmp_path / "x.rsp"
    rpc.write_bytes(b"x" * 600)
    with pytest.raises(InputError, match="this is a rpc3 file"):
        read_measurement(rpc, csv_decimal=",")


def test_csv_time_column_in_another_language_or_unit(tmp_path):
    path = write_lab_csv(tmp_path / "zeit.csv", SIGNALS, RATE, time_column="Zeit [ms]")  # times written in s ...
    m = read_csv(path, channels=MAP)  # ... but labelled ms: the first column in a time unit is the time
    assert m.metadata["time_column"] == "Zeit" and m.sample_rate == pytest.approx(1e6)


UNIT_SPELLINGS = [  # header unit, canonical channel, SI factor (temperature: offset checked apart)
    ("mm", "stroke", 1e-3), ("µm", "stroke", 1e-6), ("μm", "stroke", 1e-6), ("um", "stroke", 1e-6),
    ("in", "stroke", 0.0254), ("m", "stroke", 1.0), ("m/s²", "rod_acceleration", 1.0),
    ("m/s^2", "rod_acceleration", 1.0), ("g", "rod_acceleration", G0), ("N", "damper_force", 1.0),
    ("kN", "damper_force", 1e3), ("lbf", "damper_force", 4.4482216152605)]


@pytest.mark.parametrize("form", ["name [{u}]", "name ({u})", "name / {u}"])
@pytest.mark.parametrize("unit,channel,scale", UNIT_SPELLINGS)
def test_csv_units_from_headers_in_common_spellings(tmp_path, form, unit, channel, scale):
    path = tmp_path / "u.csv"
    header = form.format(u=unit).replace("name", "x")
    path.write_text(f"time [s];{header}\n0;1,5\n0,001;-2\n0,002;4\n", encoding="utf-8")
    m = read_csv(path, channels={channel: "x"})
    np.testing.assert_allclose(m[channel], np.array([1.5, -2, 4]) * scale, rtol=1e-12)


@pytest.mark.parametrize("unit", ["°C", "degC", "deg C", "ºC", "C"])
def test_csv_celsius_spellings(tmp_path, unit):
    path = tmp_path / "t.csv"
    path.write_text(f"time [s],oil [{unit}]\n0,20\n0.5,21\n", encoding="utf-8")
    np.testing.assert_allclose(read_csv(path, channels={"temperature": "oil"})["temperature"], [293.15, 294.15])


def test_unit_kinds_include_velocity_spellings():
    assert unit_kind("in/s") == "velocity" and factor("velocity", "in/s", "test") == 0.0254
    assert unit_kind("m/s²") == "acceleration" and unit_kind("°C") == "temperature" and unit_kind("Volts") is None


def test_csv_windows_1252_and_utf16_text(tmp_path):
    cp = tmp_path / "cp1252.csv"
    cp.write_bytes("Zeit [s];Weg [µm];Öl [°C]\r\n0;1500;20\r\n0,001;2500;20\r\n".encode("cp1252"))
    m = read_csv(cp, channels={"stroke": "Weg", "temperature": "Öl"})
    np.testing.assert_allclose(m["stroke"], [1.5e-3, 2.5e-3])
    u16 = tmp_path / "unicode.txt"  # Excel's "Unicode text": UTF-16 with BOM, tab-delimited
    u16.write_text("time [s]\tstroke [mm]\r\n0\t1,5\r\n0,001\t2,5\r\n", encoding="utf-16")
    np.testing.assert_allclose(read_csv(u16)["stroke"], [1.5e-3, 2.5e-3])


BAD_CSV = {
    "no header above the data": ("0;1\n1;2\n", "no header row above the data"),
    "header and data disagree": ("a [s];b [mm];c [g]\n0;1\n1;2\n", "header .line 1. has 3 columns but the data 2"),
    "a broken row": ("time [s];stroke [mm]\n0;1\n0,001;2\n0,002;x\n0,003;4\n",
                     "unreadable data below the header at line 4: '0,002;x'"),
    "binary": ("\x00\x01\x02", "not a UTF-8 text file"),
    "only text": ("hello\nworld\n", "no data rows"),
    "bad stated rate": ("sample rate: fast\nstroke [mm]\n1\n2\n", "sample_rate 'fast' is not a positive number"),
}


@pytest.mark.parametrize("case", list(BAD_CSV))
def test_bad_csv_gives_one_line_input_error_naming_the_file(tmp_path, case):
    text, message = BAD_CSV[case]
    path = tmp_path / "bad.csv"
    path.write_bytes(text.encode("utf-8"))
    with pytest.raises(InputError, match=message) as info:
        read_measurement(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


# --- dyno CSV: the csv module's errors (issue 9) --------------------------------------------------

@pytest.mark.parametrize("body", ['"' + "x" * 200_000 + '"', '2025-11-14 19:45:00.0,"1\n'])
def test_dyno_csv_errors_are_input_errors(tmp_path, body):
    path = tmp_path / "t1_1_1_18_18_s5_n10_50psi.csv"
    path.write_text("Timestamp,Force (N),Displacement (mm),Temperature (C)\n" + body + "\n")
    with pytest.raises(InputError, match=str(path)):
        read_dyno_csv(path)


# --- LabVIEW LVM ---------------------------------------------------------------------------------

LVM_LAYOUTS = {"one X column": dict(), "no X column, decimal comma, 3 header blocks":
               dict(x_columns="No", decimal=",", segments=3), "an X column per channel": dict(x_columns="Multi"),
               "comma separator, 2 header blocks": dict(separator=",", segments=2),
               "absolute time": dict(time_pref="Absolute")}


@pytest.mark.parametrize("layout", list(LVM_LAYOUTS))
def test_lvm_layouts(tmp_path, layout):
    options = LVM_LAYOUTS[layout]
    m = read_measurement(write_lvm(tmp_path / "test.lvm", SIGNALS, RATE, **options), channels=MAP)
    _check(m)
    assert m.metadata["format"] == "lvm" and m.metadata["lvm_segments"] == options.get("segments", 1)
    assert m.metadata["Operator"] == "damperlab tests"


def test_lvm_rate_from_per_channel_delta_x(tmp_path):
    path = write_lvm(tmp_path / "t.lvm", SIGNALS, 2048.0, x_columns="No")
    assert read_lvm(path, channels=MAP).sample_rate == 2048.0
    text = path.read_text().replace("Delta_X\t0.00048828125\t0.00048828125", "Delta_X\t0.00048828125\t0.001")
    path.write_text(text)
    assert read_lvm(path, channels={"stroke": "Weg"}).sample_rate == 2048.0  # only the selected channel counts
    with pytest.raises(InputError, match=r"different Delta_X \(Weg: 0.000488281 s, Beschleunigung: 0.001 s\)"):
        read_lvm(path, channels=MAP)


BAD_LVM = {
    "not LabVIEW": (lambda text: "Hello\n" + text, "not a LabVIEW LVM file"),
    "no end of header": (lambda text: text.replace("***End_of_Header***", "***End***"), "without its"),
    "bad number": (lambda text: text.replace("\n0.002\t", "\n0.002x\t", 1), "unreadable number '0.002x'"),
    "negative Delta_X": (lambda text: text.replace("Delta_X\t0.001", "Delta_X\t-0.001"), "must be a positive"),
    "channel count": (lambda text: text.replace("Channels\t2", "Channels\t3"), "'Channels' says 3"),
    "no data": (lambda text: text.split("X_Value")[0] + "X_Value\tWeg\tBeschleunigung\tComment\n",
                "no data rows below the column names"),
}


@pytest.mark.parametrize("case", list(BAD_LVM))
def test_bad_lvm_gives_input_error(tmp_path, case):
    change, message = BAD_LVM[case]
    path = write_lvm(tmp_path / "bad.lvm", SIGNALS, RATE)
    path.write_text(change(path.read_text()))
    with pytest.raises(InputError, match=message) as info:
        read_measurement(path, channels=MAP)
    assert str(path) in str(info.value)


# --- ASAM MDF4 (written by asammdf) -------------------------------------------------------------

@pytest.mark.parametrize("version,compression", [("4.10", 0), ("4.10", 2), ("3.30", 0)])
def test_mdf_written_by_asammdf(tmp_path, version, compression):
    slow = {"Öltemperatur": (np.full(30, 40.0), "°C")}
    path = write_mdf4(tmp_path / "test.mf4", SIGNALS, RATE, version=version, compression=compression,
                      extra_group=(slow, 100.0))
    m = read_measurement(path, channels=MAP)
    _check(m, rtol=0)
    assert m.metadata["mdf_version"] == version and m.metadata["format"] == "mdf4"
    temperature = read_mdf4(path, channels={"temperature": "Öltemperatur"})
    assert temperature.sample_rate == pytest.approx(100.0) and temperature["temperature"][0] == 313.15
    with pytest.raises(InputError, match="'Weg' and 'Öltemperatur' have different time bases"):
        read_mdf4(path, channels={"stroke": "Weg", "temperature": "Öltemperatur"})
    with pytest.raises(InputError, match="missing channel 'Kraft'"):
        read_mdf4(path, channels={"damper_force": "Kraft"})


def _cycles_offset(raw: bytes) -> int:
    """Offset of the first channel group's cycle count in an MDF 4 file (##CG block, after its links)."""
    at = raw.index(b"##CG")
    links = int.from_bytes(raw[at + 16:at + 24], "little")
    return at + 24 + 8 * links + 8


def test_mdf_declared_size_checked_before_reading(tmp_path):
    path = write_mdf4(tmp_path / "big.mf4", SIGNALS, RATE)
    raw = bytearray(path.read_bytes())
    at = _cycles_offset(bytes(raw))
    assert int.from_bytes(raw[at:at + 8], "little") == N  # the field really is the record count
    raw[at:at + 8] = (10**12).to_bytes(8, "little")
    path.write_bytes(bytes(raw))
    with pytest.raises(InputError, match="declares 1000000000000 records"):
        read_mdf4(path, channels=MAP)


def test_mdf_corrupt_files(tmp_path):
    path = write_mdf4(tmp_path / "cut.mf4", SIGNALS, RATE)
    raw = path.read_bytes()
    for data in (raw[:len(raw) // 3], b"MDF     4.10    " + bytes(200), b"\x00" * 64):
        path.write_bytes(data)
        with pytest.raises(InputError, match=str(path)) as info:
            read_measurement(path, channels=MAP)
        assert "\n" not in str(info.value)


# --- UFF 58 (written by pyuff) ---------------------------------------------------------------------

@pytest.mark.parametrize("binary", [False, True])
def test_uff58_written_by_pyuff(tmp_path, binary):
    frf = uff58_record("H1", np.ones(N), RATE, "g/N", binary=binary, func_type=4)  # an FRF: not a channel
    path = write_uff58(tmp_path / "test.uff", SIGNALS, RATE, binary=binary, extra_records=[frf])
    m = read_measurement(path, channels=MAP)
    _check(m, rtol=0 if binary else 1e-10)
    assert m.metadata["uff_records"] == {"Weg": 1, "Beschleunigung": 2}
    with pytest.raises(InputError, match="missing channel 'H1'"):
        read_uff58(path, channels={"damper_force": "H1"})


def test_uff58_refuses_frf_only_and_mixed_rates(tmp_path):
    path = tmp_path / "frf.uff"
    import pyuff

    pyuff.UFF(str(path)).write_sets([uff58_record("H1", np.ones(64), RATE, "g/N", func_type=4)], mode="add")
    with pytest.raises(InputError, match="no time-series record"):
        read_uff58(path)
    mixed = tmp_path / "mixed.uff"
    pyuff.UFF(str(mixed)).write_sets([uff58_record("Weg", STROKE_MM, RATE, "mm"),
                                      uff58_record("Beschleunigung", ACC_G, 2 * RATE, "g")], mode="add")
    with pytest.raises(InputError, match="different sample rates"):
        read_uff58(mixed, channels=MAP)


def test_uff58_corrupt_files(tmp_path):
    path = write_uff58(tmp_path / "cut.uff", SIGNALS, RATE)
    raw = path.read_bytes()
    for data in (raw[:len(raw) // 2], raw.replace(b"    58", b"    5x"), b"    -1\n    58\n" + bytes(100)):
        path.write_bytes(data)
        with pytest.raises(InputError, match=str(path)):
            read_measurement(path, channels=MAP)


# --- stored samples (tests/data/formats, see its README) ------------------------------------------

SAMPLES = {"excel_de_semicolon_comma.csv": 1e-6, "daq_tab_units_row.txt": 1e-6, "labview_segments.lvm": 1e-6,
           "asammdf_v410_deflate.mf4": 0, "pyuff_ascii.uff": 1e-10, "pyuff_binary.uff": 0}


@pytest.mark.parametrize("name", list(SAMPLES))
def test_stored_samples(name):
    m = read_measurement(DATA / name, channels=MAP)
    _check(m, rtol=SAMPLES[name], n=200)


# --- bounded fuzzing (benchmarks/fuzz.py runs thousands) ------------------------------------------

@pytest.mark.parametrize("fmt", ["csv", "csv_eu", "dyno", "lvm", "mdf4", "uff58"])
def test_fuzz_cases_give_clean_errors_or_correct_results(tmp_path, fmt):
    outcomes = {}
    for index in range(10):
        case = fuzzing.make_case(fmt, index, tmp_path, seed=15)
        outcome, detail = fuzzing.run_case(case, fmt, time_limit=20)
        outcomes.setdefault(outcome, []).append((case.mutation, detail))
    bad = {k: v for k, v in outcomes.items() if k in ("wrong", "bad_message", "traceback", "hang", "crash")}
    assert not bad, bad


def test_lvm_saved_as_txt_is_read_as_lvm(tmp_path):
    path = write_lvm(tmp_path / "t.lvm", SIGNALS, RATE)
    text = path.rename(tmp_path / "export.txt")
    m = read_measurement(text, channels=MAP)
    assert m.metadata["format"] == "lvm"
    _check(m)


def test_mdf_file_that_aborted_asammdf_gives_an_input_error(tmp_path):
    """Fuzz case 1192 (seed 0, a bit flip): asammdf 8.8.28's compiled code aborted the process in get_master."""
    case = fuzzing.make_case("mdf4", 1192, tmp_path, seed=0)
    outcome, detail = fuzzing.run_case(case, "mdf4", time_limit=30)
    assert outcome in ("clean", "correct", "result"), detail
