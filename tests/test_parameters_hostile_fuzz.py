"""Property tests of the parameter loader (issue 9): mutated valid files give a clean
InputError or a valid set, and ``params export`` → load is lossless for any accepted value."""

import re
import signal
from contextlib import contextmanager
from importlib import resources

import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

import damperlab as dl
from damperlab.parameters import field_info, load_parameters, parameter_hash, to_toml
from damperlab.parameters.schema import RANGES

P = dl.default_parameters()
FLAT = dl.flatten(P)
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
REPLACEMENTS = [b'"text"', b"true", b"[1, 2]", b"{}", b'{ value = 1, unit = "bar" }', b"1979-05-27", b"9" * 400,
                b"1e308", b"-0.0", b"nan", b"-inf", '"é\\n"'.encode(), b"[[1]]", b"{ value = {} }", b"{ kind = {} }",
                b"0", b"-1", b"1e-320", b'"8 bar"', b'{ value = 5, unit = "kg" }', b'{ value = 5, source = "a\\nb" }',
                b"[]", b'{ value = 5, unit = "degC" }', b"0x7fffffffffffffff", b'"\\u0000"', b"[0.0, 1e400]"]
NUMBER = re.compile(rb"(?<![\w.])-?\d+(\.\d+)?([eE][-+]?\d+)?")
TIME_LIMIT = 5  # [s] per case: longer is a hang


@contextmanager
def time_limit(seconds):
    def expire(signum, frame):
        raise TimeoutError(f"case took more than {seconds} s")
    old = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@st.composite
def mutated_file(draw):
    data = bytearray(draw(st.sampled_from([BASE, PARTIAL])))
    how = draw(st.sampled_from(["flip", "truncate", "insert", "swap", "huge", "unicode", "lines"]))
    event(f"mutation: {how}")
    if how == "flip":
        for _ in range(draw(st.integers(1, 8))):
            i = draw(st.integers(0, len(data) - 1))
            data[i] ^= draw(st.integers(1, 255))
    elif how == "truncate":
        data = data[:draw(st.integers(0, len(data)))]
    elif how == "insert":
        i = draw(st.integers(0, len(data)))
        data[i:i] = draw(st.binary(min_size=1, max_size=20))
    elif how == "unicode":
        i = draw(st.integers(0, len(data)))
        data[i:i] = draw(st.text(min_size=1, max_size=20)).encode("utf-8", "surrogatepass")
    else:
        lines = bytes(data).split(b"\n")
        assignments = [k for k, line in enumerate(lines) if b" = " in line]
        k = draw(st.sampled_from(assignments))
        key, _, value = lines[k].partition(b" = ")
        if how == "swap":
            lines[k] = key + b" = " + draw(st.sampled_from(REPLACEMENTS))
        elif how == "huge":
            huge = draw(st.sampled_from([b"1e300", b"-1e300", b"1e-300", b"9" * 30, b"1" + b"0" * 400, b"4e-324"]))
            lines[k] = key + b" = " + NUMBER.sub(huge, value, count=1)
        else:  # delete or duplicate a line
            lines[k:k + 1] = [] if draw(st.booleans()) else [lines[k], lines[k]]
        data = bytearray(b"\n".join(lines))
    return bytes(data)


def check_round_trip(params, folder):
    """``params`` exported and read back: equal values, name and hash."""
    path = folder / "export.toml"
    path.write_text(to_toml(params), encoding="utf-8")
    back = load_parameters(path)
    assert back == params
    assert back.name == params.name
    assert parameter_hash(back) == parameter_hash(params)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(raw=mutated_file())
def test_mutated_file_gives_a_clean_error_or_a_valid_set(folder, raw):
    path = folder / "mutated.toml"
    path.write_bytes(raw)
    with time_limit(TIME_LIMIT):
        try:
            params = load_parameters(path)
        except dl.InputError as exc:
            message = str(exc)
            assert message and "\n" not in message and "mutated.toml" in message
            event(f"clean error: {type(exc).__name__}")
            return
        event("a valid set")
        dl.derive(params)
        check_round_trip(params, folder)


def value_in_range(path):
    obj = P
    for part in path.split(".")[:-1]:
        obj = getattr(obj, part)
    low, high, _ = RANGES[f"{type(obj).__name__}.{path.rsplit('.', 1)[1]}"]
    if path == "test.seed":
        return st.integers(low, high)
    return st.floats(min_value=low, max_value=high, allow_nan=False, allow_infinity=False)


SCALARS = [p for p in FLAT if not isinstance(FLAT[p], (list, str))]
VALVES = ["piston_rebound", "piston_compression", "base_compression", "base_intake", "rod_guide"]
NAMES = st.text(st.characters(blacklist_categories=("Cc", "Cs", "Zl", "Zp")), min_size=1, max_size=60).filter(
    str.strip)


@st.composite
def increasing(draw, high):
    points = draw(st.lists(st.floats(min_value=1e-12, max_value=high, allow_nan=False), min_size=1, max_size=6,
                           unique=True))
    return [0.0, *sorted(points)]


@st.composite
def accepted_updates(draw):
    paths = draw(st.lists(st.sampled_from(SCALARS), min_size=1, max_size=4, unique=True))
    updates = {path: draw(value_in_range(path)) for path in paths}
    if draw(st.booleans()):
        dp = draw(increasing(1e9))
        q = draw(increasing(1.0))
        n = min(len(dp), len(q))
        valve = draw(st.sampled_from(VALVES))
        updates[f"damper.valves.{valve}"] = {"delta_p": dp[:n], "flow": q[:n],
                                             "flow_scale": draw(st.floats(1e-3, 1e3))}
    updates["name"] = draw(NAMES)
    return updates


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(updates=accepted_updates())
def test_export_then_load_is_lossless_for_any_accepted_value(folder, updates):
    try:
        params = dl.replace(P, updates)
    except dl.ParameterError as exc:  # a combination the cross-field checks refuse (rod in bore, gas room...)
        assert "\n" not in str(exc)
        assume(False)
    for path, value in updates.items():
        if path in SCALARS:
            assert dl.flatten(params)[path] == value
            assert field_info(path)["unit"] in to_toml(params)
    check_round_trip(params, folder)
