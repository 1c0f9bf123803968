"""Writers of lab files for the tests: text files laid out as labs' programs write them, MDF4 and UFF 58
through the independent libraries (asammdf, pyuff).

``signals`` is ``{column name: (values, unit)}``, all of one length, sampled at ``rate`` [Hz].
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_lab_csv(path, signals, rate, *, delimiter=";", decimal=",", header_block=(), bom=True, crlf=True,
                  units_row=False, time_column="time [s]", digits=9, trailing_delimiter=False):
    """A delimited text file as Excel or a DAQ program exports it (``"%.{digits}g"`` numbers)."""
    newline = "\r\n" if crlf else "\n"
    names = list(signals)
    n = len(next(iter(signals.values()))[0])
    if units_row:
        head = [time_column.split(" [")[0], *names]
        units = ["s", *(signals[name][1] for name in names)]
        lines = [delimiter.join(head), delimiter.join(units)]
    else:
        lines = [delimiter.join([time_column, *(f"{name} [{signals[name][1]}]" for name in names)])]
    time = np.arange(n) / rate
    columns = [time, *(np.asarray(signals[name][0], dtype=float) for name in names)]
    end = delimiter if trailing_delimiter else ""
    for row in zip(*columns):
        text = delimiter.join(f"{value:.{digits}g}" for value in row)
        lines.append((text.replace(".", ",") if decimal == "," else text) + end)
    text = newline.join([*header_block, *lines]) + newline
    Path(path).write_bytes(("\ufeff" if bom else "").encode() + text.encode("utf-8"))
    return Path(path)


def write_lvm(path, signals, rate, *, x_columns="One", decimal=".", segments=1, separator="\t",
              time_pref="Relative", digits=9):
    """A LabVIEW Measurement file (Writer_Version 2 layout), the samples split into ``segments``."""
    sep = separator
    names = list(signals)
    n = len(next(iter(signals.values()))[0])

    def number(value):
        text = f"{value:.{digits}g}"
        return text.replace(".", ",") if decimal == "," else text

    lines = ["LabVIEW Measurement" + sep, "Writer_Version" + sep + "2", "Reader_Version" + sep + "2",
             "Separator" + sep + ("Tab" if sep == "\t" else "Comma"), "Decimal_Separator" + sep + decimal,
             "Multi_Headings" + sep + ("Yes" if segments > 1 else "No"), "X_Columns" + sep + x_columns,
             "Time_Pref" + sep + time_pref, "Operator" + sep + "damperlab tests", "Date" + sep + "2026/12/15",
             "Time" + sep + "04:30:00.000", "***End_of_Header***" + sep, ""]
    bounds = np.linspace(0, n, segments + 1).astype(int)
    for k in range(segments):
        lo, hi = bounds[k], bounds[k + 1]

        def per_channel(values):  # the key sits in the first column; with one X column per channel, the
            if x_columns != "Multi":  # X columns after the first get an empty field
                return sep.join(values)
            return sep.join(field for i, v in enumerate(values) for field in ([v] if i == 0 else ["", v]))

        header = [("Channels", [str(len(names))] + [""] * (len(names) - 1)),
                  ("Samples", [str(hi - lo)] * len(names)),
                  ("Y_Unit_Label", [signals[name][1] for name in names]),
                  ("X_Dimension", ["Time"] * len(names)),
                  ("X0", [number(lo / rate)] * len(names)),
                  ("Delta_X", [number(1 / rate)] * len(names))]
        for key, values in header:
            lines.append(key + sep + per_channel(values) + sep)
        lines.append("***End_of_Header***" + sep * (len(names) + 1))
        if x_columns == "Multi":
            names_row = sep.join(f"X_Value{sep}{name}" for name in names)
        else:
            names_row = sep.join(["X_Value", *names])
        lines.append(names_row + sep + "Comment")
        for i in range(lo, hi):
            values = [number(signals[name][0][i]) for name in names]
            x = number(i / rate)
            if x_columns == "One":
                row = [x, *values]
            elif x_columns == "No":
                row = ["", *values]
            else:
                row = [field for value in values for field in (x, value)]
            lines.append(sep.join(row))
        lines.append("")
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")
    return Path(path)


def write_mdf4(path, signals, rate, *, version="4.10", compression=0, extra_group=None):
    """An MDF file written by asammdf; ``extra_group`` adds ``(signals, rate)`` as a second channel group."""
    from asammdf import MDF, Signal

    mdf = MDF(version=version)
    for group, group_rate in [(signals, rate), *([extra_group] if extra_group else [])]:
        n = len(next(iter(group.values()))[0])
        time = np.arange(n) / group_rate
        mdf.append([Signal(np.asarray(values), time, name=name, unit=unit) for name, (values, unit) in group.items()],
                   comment="damperlab test")
    written = mdf.save(path, overwrite=True, compression=compression)  # asammdf picks .mdf for version 3
    mdf.close()
    return Path(written)


def uff58_record(name, values, rate, unit, *, binary=False, func_type=1, node=1, spec=0):
    """One dataset 58 record (a time response, evenly spaced abscissa) as pyuff writes it."""
    values = np.asarray(values, dtype=float)
    n = values.size
    empty_axis = {"spec_data_type": 0, "len_unit_exp": 0, "force_unit_exp": 0, "temp_unit_exp": 0,
                  "axis_lab": "", "axis_units_lab": ""}
    record = {"type": 58, "binary": int(binary), "id1": name, "id2": "damperlab tests", "id3": "", "id4": "",
              "id5": "", "func_type": func_type, "func_id": 0, "ver_num": 0, "load_case_id": 0,
              "rsp_ent_name": "rig", "rsp_node": node, "rsp_dir": 3, "ref_ent_name": "NONE", "ref_node": 0,
              "ref_dir": 0, "ord_data_type": 4, "num_pts": n, "abscissa_spacing": 1, "abscissa_min": 0.0,
              "abscissa_inc": 1 / rate, "z_axis_value": 0.0, "abscissa_spec_data_type": 17,
              "abscissa_len_unit_exp": 0, "abscissa_force_unit_exp": 0, "abscissa_temp_unit_exp": 0,
              "abscissa_axis_lab": "Time", "abscissa_axis_units_lab": "s", "ordinate_spec_data_type": spec,
              "ordinate_len_unit_exp": 0, "ordinate_force_unit_exp": 0, "ordinate_temp_unit_exp": 0,
              "ordinate_axis_lab": name, "ordinate_axis_units_lab": unit, "data": values, "x": np.arange(n) / rate}
    for axis in ("orddenom", "z_axis"):
        record.update({f"{axis}_{key}": value for key, value in empty_axis.items()})
    return record


def write_uff58(path, signals, rate, *, binary=False, extra_records=()):
    """A UFF file of dataset 58 time records written by pyuff."""
    import pyuff

    path = Path(path)
    if path.exists():
        path.unlink()
    records = [uff58_record(name, values, rate, unit, binary=binary, node=k + 1)
               for k, (name, (values, unit)) in enumerate(signals.items())]
    pyuff.UFF(str(path)).write_sets([*records, *extra_records], mode="add")
    return path
