"""Measured test data: the :class:`Measurement` and readers for the formats a damper lab has.

``read_measurement(path)`` picks the reader from the extension: CSV, MATLAB ``.mat`` (v5 and
v7.3), HDF5, netCDF, NI TDMS, MTS RPC-III, LabVIEW LVM, ASAM MDF4, UFF 58 and the student
dyno's CSV. Every reader converts
to SI and checks the file; a bad file raises :class:`damperlab.InputError` naming the file,
the channel or field and the problem.
"""

from .csvfile import read_csv
from .dyno import parse_dyno_filename, read_dyno_csv
from .hdf5 import read_hdf5, read_netcdf
from .lvm import read_lvm
from .matlab import read_mat
from .mdf4 import read_mdf4
from .read import FORMATS, read_measurement
from .rpc3 import read_rpc3, read_rpc3_header, write_rpc3
from .tdms import read_tdms
from .uff58 import read_uff58
from .types import CHANNELS, Measurement

__all__ = ["CHANNELS", "FORMATS", "Measurement", "parse_dyno_filename", "read_csv", "read_dyno_csv", "read_hdf5",
           "read_lvm", "read_mat", "read_mdf4", "read_measurement", "read_netcdf", "read_rpc3", "read_rpc3_header",
           "read_tdms", "read_uff58", "write_rpc3"]
