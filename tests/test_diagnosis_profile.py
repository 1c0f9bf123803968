"""One-sided profile intervals of a screen's refit (issue 26): a change whose effect stops at a bound (a
disc valve that no longer opens) is bounded on one side by the profile of the lack-of-fit statistic."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import optimize, stats

from damperlab.diagnosis import Change
from damperlab.diagnosis.profile import profile, profiled
from damperlab.diagnosis.screening import Sensitivities

KNEE = 0.03  # decades: parameter "pa" stops acting beyond it (the valve no longer opens)


class _Knee:
    """A stand-in for a part's tests (no model runs; the residual in noise units): ``pa`` acts up to
    :data:`KNEE` decades and not beyond, ``pb`` is linear and apart; data = the truth + unit noise."""

    def __init__(self, truth: dict, seed: int, m: int = 80):
        rng = np.random.default_rng(1000 + seed)
        x = np.linspace(0.0, 1.0, m)
        self.a = 400.0 * (1.0 + x) / math.sqrt(m)  # ‖a‖·KNEE ≈ 15 noise units: the knee is well seen
        self.b = 200.0 * np.cos(7.0 * x) / math.sqrt(m)
        self.data = self.output(truth) + rng.standard_normal(m)

    def output(self, d: dict) -> np.ndarray:
        return self.a * min(d.get("pa", 0.0), KNEE) + self.b * d.get("pb", 0.0)

    def model(self, updates):
        return self.output({p: math.log10(v) for p, v in updates.items()})

    def residual_of(self, output):
        return self.data - output


def _sens(problem) -> Sensitivities:
    free = tuple(SimpleNamespace(path=p, lower=0.5, upper=2.0, transform="log10") for p in ("pa", "pb"))
    slope = -np.column_stack([problem.a, problem.b])  # dε/dδ at the golden values (δ = 0 < KNEE)
    return Sensitivities(["pa", "pb"], {"pa": 1.0, "pb": 1.0}, free, slope, np.zeros_like(slope),
                         problem.residual_of(problem.model({})), 0.15, {}, 5, 0.0, problem)


def _fitted(problem) -> dict:
    """The least-squares estimate (what the refit finds), by hand: pb linear, pa along its bounded line."""
    def cost(da):
        r = problem.data - problem.a * min(da, KNEE)
        db = float(problem.b @ r / (problem.b @ problem.b))
        return float(np.sum((r - problem.b * db) ** 2)), db

    grid = np.linspace(-math.log10(2), math.log10(2), 121)  # the cost is flat beyond the knee: a grid first
    i = int(np.argmin([cost(d)[0] for d in grid]))
    best = optimize.minimize_scalar(lambda d: cost(d)[0], bounds=(grid[max(i - 1, 0)], grid[min(i + 1, 120)]),
                                    method="bounded")
    return {"pa": 10.0 ** best.x, "pb": 10.0 ** cost(best.x)[1]}


@pytest.mark.parametrize("truth_pa, one_sided", [(0.06, True), (0.0, False)])
def test_profile_interval_covers_the_truth(truth_pa, one_sided):
    """Over 100 noise seeds the profile interval at 95 % (chi-square of one degree of freedom) holds the
    truth (measured: 95/100 beyond the knee, 90/100 on the slope; 375/400 = 93.8 % on the slope over 400
    seeds, the linearised width 0.0065 decades against the profile's mean 0.0067), one-sided (open
    above) when the truth lies beyond the knee, closed when it lies on the slope."""
    t = float(stats.chi2.isf(0.05, 1))
    hits, opened = 0, 0
    for seed in range(100):
        problem = _Knee({"pa": truth_pa, "pb": -0.05}, seed)
        sens = _sens(problem)
        pr = profile(sens, _fitted(problem), "pa", t)
        hits += pr["lower"] <= truth_pa <= pr["upper"]
        opened += pr["open"] == "above"
        if one_sided and pr["open"] == "above":
            assert KNEE - 0.01 < pr["lower"] < KNEE, pr  # the knee bounds it from below: "≥ about +7 %"
    assert hits >= 88, (hits, opened)  # 3.2 standard deviations below 95 of 100
    assert (opened >= 95) if one_sided else (opened == 0), (hits, opened)


def test_profile_does_not_depend_on_its_devices(monkeypatch):
    """Points, halvings and Gauss–Newton steps are numerical devices: the bound moves by less than the
    coarser setting's resolution ((bound − estimate)/points/2**halvings, decades)."""
    import damperlab.diagnosis.profile as mod

    problem = _Knee({"pa": 0.06, "pb": -0.05}, 3)
    sens, values = _sens(problem), _fitted(problem)
    found = []
    for points, halvings, adjust in ((8, 8, 1), (16, 10, 2), (5, 6, 1)):
        monkeypatch.setattr(mod, "POINTS", points)
        monkeypatch.setattr(mod, "BISECTIONS", halvings)
        monkeypatch.setattr(mod, "ADJUST", adjust)
        pr = profile(sens, values, "pa", 3.84)
        assert pr["open"] == "above" and pr["upper"] == math.inf
        found.append(pr["lower"])
    assert max(found) - min(found) < 0.3 / 5 / 2 ** 6, found


def test_a_profiled_change_is_stated_one_sided_and_moved():
    problem = _Knee({"pa": 0.06, "pb": 0.0}, 4)
    sens = _sens(problem)
    values = _fitted(problem)
    c = Change("pa", "pa", "-", 1.0, values["pa"], values["pa"] - 1.0, -1.0, math.inf, 0.1, False, False)
    out = profiled(c, profile(sens, values, "pa", 9.0), min_change=0.0)
    assert out.moved and out.identifiable and out.one_sided == "above" and out.upper == math.inf
    assert out.text().startswith("pa ≥ +") and "open above" in out.text(), out.text()
    assert 10 ** (KNEE - 0.01) - 1 < out.lower < 10 ** KNEE - 1, out.lower
    # a knee below the smallest change called moved is not stated as moved
    assert not profiled(c, profile(sens, values, "pa", 9.0), min_change=0.10).moved


class _Turning:
    """A stand-in whose other parameter's column turns with the profiled one (benchmark case 4: the gas
    charge's and the bleeds' effects change with the oil volume, the gas volume shrinking): ``pb`` acts
    as b·(1 + K·pa), nearly parallel to ``pa``'s a; data = the truth + unit noise."""

    K = 3.0

    def __init__(self, truth: dict, seed: int, m: int = 80):
        rng = np.random.default_rng(2000 + seed)
        x = np.linspace(0.0, 1.0, m)
        self.a = 300.0 * (1.0 + x) / math.sqrt(m)
        self.b = 300.0 * (1.0 + x + 0.3 * np.cos(5.0 * x)) / math.sqrt(m)
        self.data = self.output(truth) + rng.standard_normal(m)

    def output(self, d: dict) -> np.ndarray:
        pa, pb = d.get("pa", 0.0), d.get("pb", 0.0)
        return self.a * pa + self.b * pb * (1.0 + self.K * pa)

    model, residual_of = _Knee.model, _Knee.residual_of


def _least(problem, fixed_pa=None):
    """The least-squares fit (both free, or ``pa`` held), by hand: pb is linear given pa."""
    def cost(pa):
        column = problem.b * (1.0 + problem.K * pa)
        r = problem.data - problem.a * pa
        pb = float(column @ r / (column @ column))
        return float(np.sum((r - column * pb) ** 2)), pb

    if fixed_pa is not None:
        return cost(fixed_pa)[0]
    pa = optimize.minimize_scalar(lambda d: cost(d)[0], bounds=(-0.3, 0.3), method="bounded",
                                  options={"xatol": 1e-10}).x
    return {"pa": 10.0 ** pa, "pb": 10.0 ** cost(pa)[1]}


def _turning_sens(problem) -> Sensitivities:
    """The screen's slopes at the golden values (δ = 0): a and b, the turn K·pa unseen."""
    free = tuple(SimpleNamespace(path=p, lower=0.5, upper=2.0, transform="log10") for p in ("pa", "pb"))
    return Sensitivities(["pa", "pb"], {"pa": 1.0, "pb": 1.0}, free, -np.column_stack([problem.a, problem.b]),
                         np.zeros((problem.a.size, 2)), problem.residual_of(problem.model({})), 0.15, {}, 5, 0.0, problem)


def test_profile_follows_a_turning_valley():
    """The others are re-fitted at each point of the profile: its interval is the exact profile's
    (pb re-fitted by least squares at each pa) and holds the truth as often as the level says. One
    Gauss–Newton step along the golden estimate's slopes (before: benchmark case 4's oil volume +19.7 %
    named [+20.1, +22.3] %) left S too high off the estimate. Measured over these 100 seeds (t = 3.84):
    66/100 held before, 96/100 now (the exact profile's 96/100); mean half-width 0.0155 decades before,
    0.0328 now, 0.0327 exact."""
    t, truth = float(stats.chi2.isf(0.05, 1)), {"pa": 0.08, "pb": 0.05}
    hits = 0
    for seed in range(100):
        problem = _Turning(truth, seed)
        sens = _turning_sens(problem)
        values = _least(problem)
        pr = profile(sens, values, "pa", t)
        hits += pr["lower"] <= truth["pa"] <= pr["upper"]
        if seed < 5:  # each bound where the exact profile crosses t (within the halvings' resolution)
            least = _least(problem, math.log10(values["pa"]))
            for bound in (pr["lower"], pr["upper"]):
                assert abs(_least(problem, bound) - least - t) < 0.5, (seed, bound)
    assert hits >= 88, hits


def test_the_refitted_profile_does_not_depend_on_its_devices(monkeypatch):
    """The re-fit's steps, tolerance and local difference step are numerical devices: finer settings
    move the bounds by less than the halvings' resolution ((bound − estimate)/points/2**halvings)."""
    import damperlab.diagnosis.profile as mod

    problem = _Turning({"pa": 0.08, "pb": 0.05}, 7)
    sens, values = _turning_sens(problem), _least(problem)
    found = []
    for adjust, tolerance, step in ((6, 0.01, math.log10(1.01)), (12, 0.001, math.log10(1.002))):
        monkeypatch.setattr(mod, "ADJUST", adjust)
        monkeypatch.setattr(mod, "ADJUST_TOLERANCE", tolerance)
        monkeypatch.setattr(mod, "LOCAL_STEP", step)
        pr = profile(sens, values, "pa", 3.84)
        found.append((pr["lower"], pr["upper"]))
    resolution = (math.log10(2.0) - math.log10(values["pa"])) / mod.POINTS / 2 ** mod.BISECTIONS
    assert all(abs(a - b) <= 2 * resolution for a, b in zip(*found)), (found, resolution)
