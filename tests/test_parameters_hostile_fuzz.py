"""Property tests of the parameter loader (issue 9): mutated valid files give a clean
InputError or a valid set, and ``params export`` → load is lossless for any accepted value."""

import signal
from contextlib import contextmanager

import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

import damperlab as dl
from damperlab.parameters import field_info, load_parameters, parameter_hash, to_toml

from parameter_mutations import mutate

P = dl.default_parameters()
FLAT = dl.flatten(P)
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


class HypothesisChooser:
    """The chooser of :func:`parameter_mutations.mutate` over Hypothesis' ``draw``."""

    def __init__(self, draw):
        self.draw = draw

    def integer(self, lo, hi):
        return self.draw(st.integers(lo, hi))

    def pick(self, seq):
        return self.draw(st.sampled_from(list(seq)))

    def binary(self, n_max):
        return self.draw(st.binary(min_size=1, max_size=n_max))

    def text(self, n_max):
        return self.draw(st.text(min_size=1, max_size=n_max))


@st.composite
def mutated_file(draw):
    how, data = mutate(HypothesisChooser(draw))
    event(f"mutation: {how}")
    return data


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
    if isinstance(FLAT[path], bool):
        return st.booleans()
    low, high, _ = field_info(path)["range"]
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
