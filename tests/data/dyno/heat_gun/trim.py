"""Make the shipped heat-gun files from the source repository's originals (run once, by hand).

    python tests/data/dyno/heat_gun/trim.py SOURCE_FOLDER

Keeps the ``Timestamp`` column verbatim and the rig-calibrated ``Force (N)``,
``Displacement (mm)`` and ``Temperature (C)`` columns, rounded to 0.01 N, 0.001 mm and
0.001 °C: under half of each channel's ADC step (0.0326 N, 0.00159 mm, 0.00822 °C), so every
recorded ADC code is still recoverable. Drops the three raw-voltage columns (each an exact
linear image of its calibrated column) and every second row (first row kept): 300 Hz to 150 Hz.
"""

import csv
import sys
from pathlib import Path

FILES = ("t2_2_2_12_12_s5_n100_100psi_with_heat_gun.csv", "t2_3_3_24_24_s5_n100_100psi_with_heat_gun.csv")
KEEP = {"Timestamp": None, "Force (N)": 2, "Displacement (mm)": 3, "Temperature (C)": 3}  # column → decimals
STEP = 2  # keep every STEP-th data row


def trim(source: Path, target: Path) -> None:
    with open(source, newline="", encoding="utf-8-sig") as stream:
        rows = list(csv.reader(stream))
    header = rows[0]
    index = [header.index(name) for name in KEEP]
    with open(target, "w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(list(KEEP))
        for row in rows[1::STEP]:
            writer.writerow([row[i] if digits is None else f"{float(row[i]):.{digits}f}"
                             for i, digits in zip(index, KEEP.values())])


if __name__ == "__main__":
    folder = Path(sys.argv[1])
    for name in FILES:
        trim(folder / name, Path(__file__).with_name(name))
