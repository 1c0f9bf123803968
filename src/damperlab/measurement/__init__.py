"""Measured test data: the :class:`Measurement` and readers for the formats a damper lab has.

``read_measurement(path)`` picks the reader from the extension: CSV, MATLAB ``.mat`` (v5 and
v7.3), HDF5, netCDF, NI TDMS, MTS RPC-III and the student dyno's CSV. Every reader converts
to SI and checks the file; a bad file raises :class:`damperlab.InputError` naming the file,
the channel or field and the problem.
"""

from .csvfile import read_csv
from .dyno import parse_dyno_filename, read_dyno_csv
from .hdf5 import read_hdf5, read_netcdf
from .matlab import read_mat
from .read import FORMATS, read_measurement
from .rpc3 import read_rpc3, read_rpc3_header, write_rpc3
from .tdms import read_tdms
from .types import CHANNELS, Measurement

__all__ = ["CHANNELS", "FORMATS", "Measurement", "parse_dyno_filename", "read_csv", "read_dyno_csv", "read_hdf5",
           "read_mat", "read_measurement", "read_netcdf", "read_rpc3", "read_rpc3_header", "read_tdms",
           "write_rpc3"]
