"""Make the shipped heat-gun files from the source repository's originals (run once, by hand).

    python tests/data/dyno/heat_gun/trim.py SOURCE_FOLDER           # write the two files here
    python tests/data/dyno/heat_gun/trim.py SOURCE_FOLDER --check   # what the decimation changes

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


def trim(source: Path, target: Path, parity: int = 0) -> None:
    with open(source, newline="", encoding="utf-8-sig") as stream:
        rows = list(csv.reader(stream))
    header = rows[0]
    index = [header.index(name) for name in KEEP]
    with open(target, "w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(list(KEEP))
        for row in rows[1 + parity::STEP]:
            writer.writerow([row[i] if digits is None else f"{float(row[i]):.{digits}f}"
                             for i, digits in zip(index, KEEP.values())])


def check(folder: Path) -> None:
    """Fade coefficients and per-cycle damping peaks of the originals against both row parities."""
    import tempfile

    import numpy as np

    from damperlab.fv import fade_from_measurement

    with tempfile.TemporaryDirectory() as tmp:
        for name in FILES:
            full = fade_from_measurement(folder / name, force_positive="rebound")
            for parity in (0, 1):
                trim(folder / name, Path(tmp) / name, parity)
                half = fade_from_measurement(Path(tmp) / name, force_positive="rebound")
                for d in ("rebound", "compression"):
                    n = min(full.n_cycles, half.n_cycles)
                    diff = half.cycles[f"{d}_force"][:n] - full.cycles[f"{d}_force"][:n]
                    gas = half.cycles["gas_force"][:n] - full.cycles["gas_force"][:n]
                    raw = half.cycles[f"{d}_peak"][:n] - full.cycles[f"{d}_peak"][:n]
                    print(f"{name[:12]} parity {parity} {d:>11}: fade {100 * half.directions[d]['per_K']:+.3f} "
                          f"(original {100 * full.directions[d]['per_K']:+.3f}) %/K; peak change {diff.mean():+.2f} "
                          f"+- {diff.std():.2f} N (raw peak {raw.mean():+.2f} +- {raw.std():.2f} N, gas force {gas.mean():+.2f} "
                          f"+- {gas.std():.2f} N); residual sd of the original "
                          f"{full.directions[d]['residual_sd']:.2f} N")


if __name__ == "__main__":
    folder = Path(sys.argv[1])
    if "--check" in sys.argv:
        check(folder)
    else:
        for name in FILES:
            trim(folder / name, Path(__file__).with_name(name))
