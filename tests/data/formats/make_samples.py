"""Write the stored sample files of this folder (see README.md): ``python tests/data/formats/make_samples.py``."""

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parents[1]))  # tests/, for lab_writers

from lab_writers import write_lab_csv, write_lvm, write_mdf4, write_uff58  # noqa: E402

RATE, N = 1000.0, 200
T = np.arange(N) / RATE
SIGNALS = {"Weg": (2.0 * np.sin(2 * np.pi * 5 * T) + 0.25, "mm"), "Beschleunigung": (0.5 * np.cos(2 * np.pi * 37 * T), "g")}

if __name__ == "__main__":
    write_lab_csv(HERE / "excel_de_semicolon_comma.csv", SIGNALS, RATE, delimiter=";", decimal=",",
                  header_block=["Prüfstand;Hydropuls 3", "Datum;15.12.2026", ""], digits=8)
    write_lab_csv(HERE / "daq_tab_units_row.txt", SIGNALS, RATE, delimiter="\t", decimal=".", bom=False,
                  units_row=True, trailing_delimiter=True, digits=8)
    write_lvm(HERE / "labview_segments.lvm", SIGNALS, RATE, x_columns="No", decimal=",", segments=2, digits=8)
    write_mdf4(HERE / "asammdf_v410_deflate.mf4", SIGNALS, RATE, version="4.10", compression=2)
    write_uff58(HERE / "pyuff_ascii.uff", SIGNALS, RATE, binary=False)
    write_uff58(HERE / "pyuff_binary.uff", SIGNALS, RATE, binary=True)
