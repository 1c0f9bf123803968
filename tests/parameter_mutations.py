"""Mutations of valid parameter files, shared by ``tests/test_parameters_hostile_fuzz.py``
(driven by Hypothesis) and ``benchmarks/fuzz_parameters.py`` (driven by a seeded ``random``).

:func:`mutate` takes a *chooser* with ``integer(lo, hi)``, ``pick(seq)``, ``binary(n_max)``
and ``text(n_max)``; :class:`RandomChooser` is one over ``random.Random``.
"""

from __future__ import annotations

import random
import re
from importlib import resources

BASE = resources.files("damperlab.parameters").joinpath("data/czop_wszolek.toml").read_bytes()
PARTIAL = b"""name = "rig 7"
[damper.geometry]
gas_pressure = { value = 5, unit = "bar", source = "charge sheet" }
tube_mass = 1.5
[damper.valves.piston_rebound]
kind = "parametric"
pressure_unit = "bar"
bleed_area = 2e-7
discharge_coefficient = 0.7
crack_pressure = 10
disc_area_gradient = 1e-7
max_disc_area = 5e-6
laminar_pressure = 0.2
max_pressure = 200
[test]
duration = { value = 2000, unit = "ms" }
seed = 3
"""
DISC = b"""name = "disc valves"
[damper.valves.base_compression]
kind = "disc"
bleed_area = { value = 1.2, unit = "mm^2", source = "drawing" }
port_area = { value = 30, unit = "mm^2" }
seat_radius = { value = 10, unit = "mm" }
clamp_radius = { value = 4, unit = "mm" }
pressure_area = { value = 1.5, unit = "cm^2" }
max_lift = { value = 0.4, unit = "mm" }
preload_deflection = { value = 0.05, unit = "mm" }
spring_stiffness = 0
shim_diameters = { value = [22, 20, 18], unit = "mm", source = "stack card" }
shim_thicknesses = { value = [0.2, 0.2, 0.15], unit = "mm" }
youngs_modulus = 2.06e11
poisson_ratio = 0.3
max_pressure = { value = 300, unit = "bar" }
[damper.valves.base_intake]
kind = "disc"
bleed_area = 1e-12
port_area = 2e-5
seat_radius = 0.008
pressure_area = 1e-4
max_lift = 1e-3
spring_stiffness = 2000
preload_deflection = 1e-3
"""
SAMPLES = (BASE, PARTIAL, DISC)
KINDS = ("flip", "truncate", "insert", "swap", "huge", "unicode", "lines", "unit")
# values of other types, wrong units, hostile strings and numbers put in place of a value
REPLACEMENTS = (b'"text"', b"true", b"[1, 2]", b"{}", b'{ value = 1, unit = "bar" }', b"1979-05-27", b"9" * 400,
                b"1e308", b"-0.0", b"nan", b"-inf", '"é\\n"'.encode(), b"[[1]]", b"{ value = {} }", b"{ kind = {} }",
                b"0", b"-1", b"1e-320", b'"8 bar"', b'{ value = 5, unit = "kg" }', b'{ value = 5, source = "a\\nb" }',
                b"[]", b'{ value = 5, unit = "degC" }', b"0x7fffffffffffffff", b'"\\u0000"', b"[0.0, 1e400]",
                b'"' + "漢字\u2028".encode() + b'"', b"{ value = 1, unit = [] }",
                b'{ value = { x = { value = 1, unit = "m" } } }', b'{ value = [], unit = "bar" }', b'{ unit = "bar" }',
                b'{ value = 1, unit = "bar", extra = 1 }', b'{ value = [1, "a"], unit = "l/min" }')
UNITS = (b"bar", b"kg", b"mm", b"degC", b"", b"l/min", b"%", b"rad/s", b"N/mm", b"ms", b"Pa", b"m", "°F".encode())
HUGE = (b"1e300", b"-1e300", b"1e-300", b"9" * 30, b"1" + b"0" * 400, b"4e-324")
NUMBER = re.compile(rb"(?<![\w.])-?\d+(\.\d+)?([eE][-+]?\d+)?")


def mutate(choose, data: bytes | None = None) -> tuple[str, bytes]:
    """One mutation of ``data`` (default: a sample picked by ``choose``); returns (kind, bytes)."""
    data = bytearray(choose.pick(SAMPLES) if data is None else data)
    how = choose.pick(KINDS)
    if how == "flip":
        for _ in range(choose.integer(1, 8)):
            i = choose.integer(0, len(data) - 1)
            data[i] ^= choose.integer(1, 255)
    elif how == "truncate":
        data = data[:choose.integer(0, len(data))]
    elif how == "insert":
        i = choose.integer(0, len(data))
        data[i:i] = choose.binary(20)
    elif how == "unicode":
        i = choose.integer(0, len(data))
        data[i:i] = choose.text(20).encode("utf-8", "surrogatepass")
    else:
        lines = bytes(data).split(b"\n")
        k = choose.pick([k for k, line in enumerate(lines) if b" = " in line])
        key, _, value = lines[k].partition(b" = ")
        if how == "swap":
            lines[k] = key + b" = " + choose.pick(REPLACEMENTS)
        elif how == "unit":  # the value, kept, with a unit that may or may not fit the field
            unit = b'unit = "' + choose.pick(UNITS) + b'"'
            value = value.split(b"#")[0].strip() if not value.lstrip().startswith(b"{") else value.strip()
            if value.startswith(b"{"):  # already { value = ..., source = ... }
                lines[k] = key + b" = { " + unit + b", " + value[1:].lstrip()
            else:
                lines[k] = key + b" = { value = " + value + b", " + unit + b" }"
        elif how == "huge":
            lines[k] = key + b" = " + NUMBER.sub(choose.pick(HUGE), value, count=1)
        else:  # delete or duplicate a line
            lines[k:k + 1] = [] if choose.integer(0, 1) else [lines[k], lines[k]]
        data = bytearray(b"\n".join(lines))
    return how, bytes(data)


class RandomChooser:
    """The chooser of :func:`mutate` over a seeded ``random.Random``."""

    def __init__(self, seed: int):
        self.rng = random.Random(seed)

    def integer(self, lo: int, hi: int) -> int:
        return self.rng.randint(lo, hi)

    def pick(self, seq):
        return self.rng.choice(list(seq))

    def binary(self, n_max: int) -> bytes:
        return bytes(self.rng.randrange(256) for _ in range(self.rng.randint(1, n_max)))

    def text(self, n_max: int) -> str:
        points = [self.rng.choice((self.rng.randrange(32, 127), self.rng.randrange(0x80, 0x2FFF),
                                   self.rng.randrange(0x1F300, 0x1F6FF), self.rng.randrange(0, 32)))
                  for _ in range(self.rng.randint(1, n_max))]
        return "".join(map(chr, points))
