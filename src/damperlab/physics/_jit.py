"""The one numba decorator used by every compiled law (cached, so a new process reuses the code)."""

from numba import njit

jit = njit(cache=True, fastmath=False, error_model="numpy")
