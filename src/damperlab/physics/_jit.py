"""The one numba decorator used by every compiled function (cached, so a new process reuses the code).

Compiled without numba's reference-counting runtime (``_nrt=False``): none of these
functions allocates (the solver's work arrays come from Python), and with the runtime on,
the atomic reference count taken on every array argument of every call was about 40 % of
a solver step (measured with ``perf``; see benchmarks/simulate.py for the effect).
"""

from numba import njit

jit = njit(cache=True, fastmath={"arcp", "contract"}, error_model="numpy", _nrt=False)
