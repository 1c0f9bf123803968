"""Cost of reading a measurement file in a child process (the readers' isolation) for valid files.

Reads each binary format's valid sample (400 samples × 2 channels, from ``tests/fuzzing.py``)
and a larger HDF5 file (10^6 samples × 3 channels, 24 MB), in this process
(``DAMPERLAB_ISOLATE_READERS=0`` behaviour) and isolated, and prints the median times::

    .venv/bin/python benchmarks/reader_isolation.py --repeats 15
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import fuzzing  # noqa: E402
import numpy as np  # noqa: E402

from damperlab.measurement import _isolate, read_measurement  # noqa: E402


def _big_hdf5(path: Path) -> Path:
    import h5py

    t = np.arange(10**6) / 10e3
    with h5py.File(path, "w") as file:
        for name, unit in (("rod_acceleration", "g"), ("tube_displacement", "mm"), ("load_cell_force", "N")):
            file.create_dataset(name, data=np.sin(t * (len(name) + 1))).attrs["units"] = unit
        file.attrs["sample_rate"] = 10e3
    return path


def _median_ms(path, repeats):
    read_measurement(path)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        read_measurement(path)
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1e3


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print("| file | in process [ms] | isolated [ms] | overhead [ms] |\n|---|---|---|---|")
    with tempfile.TemporaryDirectory() as directory:
        files = {fmt: fuzzing.FORMATS[fmt].write(Path(directory) / fmt)
                 for fmt in ("mat5", "mat73", "hdf5", "netcdf", "tdms")}
        files["hdf5, 10^6 × 3 (24 MB)"] = _big_hdf5(Path(directory) / "big.h5")
        for name, path in files.items():
            _isolate.ISOLATE = False
            direct = _median_ms(path, args.repeats)
            _isolate.ISOLATE = True
            isolated = _median_ms(path, args.repeats)
            print(f"| {name} | {direct:.1f} | {isolated:.1f} | {isolated - direct:+.1f} |", flush=True)


if __name__ == "__main__":
    main()
