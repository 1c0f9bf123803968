"""Physical laws as pure scalar functions in SI units, compiled by numba.

Each function is callable from Python with floats (tests do so) and from the compiled model.
"""
