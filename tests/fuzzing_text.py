"""Fuzz registrations of the text and new-format readers: csv, csv_eu, dyno, lvm, mdf4, uff58.

Imported by ``tests/fuzzing.py`` (which owns the registry, the mutations and the runner); each
writer takes a :class:`fuzzing.Sample` like the binary formats' writers. MDF4 is written by
asammdf and UFF 58 by pyuff (the independent writers); CSV, dyno and LVM files are laid out
as labs' programs write them (see ``tests/lab_writers.py``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import fuzzing
from damperlab.measurement import Measurement, read_dyno_csv
from lab_writers import uff58_record

G0 = 9.80665


def _time(sample):
    return sample.time if sample.time is not None else np.arange(sample.n) / (sample.rate or fuzzing.RATE)


def _text(value, decimal="."):
    text = repr(float(value))
    return text.replace(".", ",") if decimal == "," else text


def write_csv(path, sample=None, *, delimiter=",", decimal=".", european=False):
    """A ``name [unit]`` CSV; ``european``: BOM, CRLF, a header block, ``;`` and decimal comma."""
    sample = sample or fuzzing.default_sample()
    path = Path(path).with_suffix(".csv")
    if european:
        delimiter, decimal = ";", ","
    lines = ["Prüfstand" + delimiter + "Hydropuls 3", "Operator" + delimiter + "fuzz"] if european else []
    names = [f"{name} [{unit}]" if unit else name for name, _, unit in sample.channels]
    columns = [np.asarray(values, float) for _, values, _ in sample.channels]
    if sample.time is None:
        lines.append(f"sample_rate{delimiter}{_text(sample.rate or fuzzing.RATE, decimal)}")
    else:
        names.insert(0, "time [s]")
        columns.insert(0, np.asarray(sample.time, float))
    lines.append(delimiter.join(names))
    n = max((len(c) for c in columns), default=0)
    for i in range(n):
        lines.append(delimiter.join(_text(c[i], decimal) if i < len(c) else "" for c in columns))
    newline = "\r\n" if european else "\n"
    path.write_bytes(("\ufeff" if european else "").encode() + (newline.join(lines) + newline).encode())
    return path


def write_csv_eu(path, sample=None):
    return write_csv(path, sample, european=True)


def write_lvm(path, sample=None):
    """A LabVIEW Measurement file: file header, one segment, X_Value column, per-channel Delta_X."""
    sample = sample or fuzzing.default_sample()
    path = Path(path).with_suffix(".lvm")
    names = [name for name, _, _ in sample.channels]
    k = len(names)
    rate = sample.rate or fuzzing.RATE
    lines = ["LabVIEW Measurement\t", "Writer_Version\t2", "Reader_Version\t2", "Separator\tTab",
             "Decimal_Separator\t.", "Multi_Headings\tNo", "X_Columns\tOne", "Time_Pref\tRelative",
             "***End_of_Header***\t", "\t",
             "Channels\t" + str(k) + "\t" * k, "Samples\t" + "\t".join(str(len(v)) for _, v, _ in sample.channels),
             "Y_Unit_Label\t" + "\t".join(unit for _, _, unit in sample.channels),
             "X_Dimension\t" + "\t".join(["Time"] * k), "X0\t" + "\t".join(["0"] * k)]
    if sample.time is None:
        lines.append("Delta_X\t" + "\t".join([repr(1.0 / rate)] * k))
    lines += ["***End_of_Header***" + "\t" * (k + 1), "\t".join(["X_Value", *names, "Comment"])]
    time = _time(sample)
    n = max((len(v) for _, v, _ in sample.channels), default=0)
    for i in range(n):
        x = repr(float(time[i])) if i < len(time) else ""
        lines.append("\t".join([x, *(repr(float(v[i])) if i < len(v) else "" for _, v, _ in sample.channels)]))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def write_mdf4(path, sample=None):
    """An MDF 4.10 file written by asammdf (one channel group, float64)."""
    from asammdf import MDF, Signal

    sample = sample or fuzzing.default_sample()
    path = Path(path).with_suffix(".mf4")
    if len({len(values) for _, values, _ in sample.channels}) > 1:
        raise ValueError("the channels of one MDF channel group have one length")
    time = _time(sample)
    mdf = MDF(version="4.10")
    mdf.append([Signal(np.asarray(values, float), time[:len(values)], name=name, unit=unit)
                for name, values, unit in sample.channels])
    mdf.save(path, overwrite=True)
    mdf.close()
    return path


def write_uff58(path, sample=None):
    """A UFF file of dataset 58 time records (ASCII) written by pyuff."""
    import pyuff

    sample = sample or fuzzing.default_sample()
    path = Path(path).with_suffix(".uff")
    if not all(np.all(np.isfinite(values)) for _, values, _ in sample.channels):
        raise ValueError("pyuff writes NaN and inf as other numbers")
    if path.exists():
        path.unlink()
    rate = sample.rate or fuzzing.RATE
    records = []
    for k, (name, values, unit) in enumerate(sample.channels):
        record = uff58_record(name, values, rate, unit, node=k + 1)
        if sample.time is not None:
            record.update(abscissa_spacing=0, x=np.asarray(sample.time[:len(values)], float))
        records.append(record)
    pyuff.UFF(str(path)).write_sets(records, mode="add")
    return path


def write_dyno(path, sample=None):
    """A dyno CSV (wall-clock Timestamp, Force (N), Displacement (mm), Temperature (C)) of the default sample.

    The dyno layout is fixed, so only the default sample is written (other samples raise and
    the harness falls back to byte-level mutations); :func:`read_dyno_as_sample` maps it back.
    """
    default = fuzzing.default_sample()
    sample = sample or default
    if [(n, u) for n, _, u in sample.channels] != [(n, u) for n, _, u in default.channels] or sample.time is not None \
            or not all(np.array_equal(a[1], b[1]) for a, b in zip(sample.channels, default.channels)):
        raise ValueError("the dyno layout holds only the default sample")
    path = Path(path).with_suffix(".csv")
    acceleration, displacement = (np.asarray(v, float) for _, v, _ in sample.channels)
    start = np.datetime64("2025-11-14T19:45:00.000000")
    stamps = start + (np.arange(sample.n) * round(1e6 / fuzzing.RATE)).astype("timedelta64[us]")
    lines = ["Timestamp,Raw Force (V),Force (N),Raw Displacement (V),Displacement (mm),Temperature (C)"]
    for stamp, a, x in zip(stamps, acceleration, displacement):
        lines.append(f"{str(stamp).replace('T', ' ')},0.1,{float(a * G0)!r},0.2,{float(x)!r},21.5")
    path.write_text("\n".join(lines) + "\n")
    return path


def read_dyno_as_sample(path) -> Measurement:
    """The dyno file read by the dyno reader, its force and displacement named as the sample's channels."""
    m = read_dyno_csv(path)
    return Measurement({"rod_acceleration": m["damper_force"], "tube_displacement": m["stroke"]}, m.sample_rate,
                       {"rod_acceleration": "m/s^2", "tube_displacement": "m"}, m.metadata)


fuzzing.register("csv", write_csv)
fuzzing.register("csv_eu", write_csv_eu)
fuzzing.register("dyno", write_dyno, read_dyno_as_sample)
fuzzing.register("lvm", write_lvm)
fuzzing.register("mdf4", write_mdf4)
fuzzing.register("uff58", write_uff58, rtol=1e-9)
