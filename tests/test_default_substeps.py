"""Default substeps per integrator (issue 23 item 1, step 1): ``topology.default_substeps(params, method)``.

Finding (speed7): ``simulate(method="esdirk3")`` without ``substeps`` took sdirk3's 5 substeps, where esdirk3 with its
redo meets the paper's accuracy at 2 (benchmarks/simulate.py --seeds 0,1,2); the table keeps a measured entry for
every kind of set, and sdirk3's (and sdirk2's) defaults stay what they were.
"""

import pytest

import damperlab as dl
from damperlab.solver import METHODS
from damperlab.topology import DEFAULT_SUBSTEPS, ESDIRK_SUBSTEPS, SEMIACTIVE_SUBSTEPS, default_substeps, substeps_kind


def _cdc_monotube():
    cdc = dl.load_parameters("cdc")
    return dl.replace(dl.load_parameters("monotube"),
                      {"damper.semiactive": dl.parameters.to_dict(cdc.damper.semiactive)})


SETS = {"twin_tube": dl.default_parameters, "monotube": lambda: dl.load_parameters("monotube"),
        "remote_reservoir": lambda: dl.load_parameters("remote_reservoir"),
        "twin_tube_semiactive": lambda: dl.load_parameters("cdc"), "monotube_semiactive": _cdc_monotube}


@pytest.mark.parametrize("kind", sorted(SETS))
def test_every_kind_of_set_has_its_esdirk3_substeps_and_sdirk_keeps_its_own(kind):
    p = SETS[kind]()
    assert substeps_kind(p) == kind
    assert default_substeps(p, "esdirk3") == ESDIRK_SUBSTEPS[kind]
    topology = p.damper.topology
    old = (max(SEMIACTIVE_SUBSTEPS[topology], DEFAULT_SUBSTEPS[topology]) if p.damper.semiactive is not None
           else DEFAULT_SUBSTEPS[topology])
    for method in ("sdirk3", "sdirk2"):
        assert default_substeps(p, method) == old
    assert default_substeps(p) == default_substeps(p, dl.solver.DEFAULT_METHOD)
    assert set(ESDIRK_SUBSTEPS) == set(SETS) and set(METHODS) >= {"sdirk3", "sdirk2", "esdirk3"}


def test_simulate_takes_the_methods_own_default_substeps():
    p = dl.default_parameters()
    drive = dl.RandomDrive(duration=0.05, seed=0)
    runs = {m: dl.simulate(p, drive, settle_time=0.01, method=m, accuracy_estimate=False) for m in ("esdirk3", "sdirk3")}
    assert runs["esdirk3"].attrs["substeps"] == 2  # was sdirk3's 5
    assert runs["sdirk3"].attrs["substeps"] == 5
    explicit = dl.simulate(p, drive, settle_time=0.01, method="esdirk3", substeps=2, accuracy_estimate=False)
    assert (explicit["rod_acceleration"] == runs["esdirk3"]["rod_acceleration"]).all()


def test_esdirk3_takes_three_with_the_condition_on():
    """Lead's decision on gas7's figures: with thermal or gas on esdirk3 at 2 misses 0.02 dB (0.031-0.041)."""
    from damperlab.programmes import with_physics

    p = dl.default_parameters()
    for on in (with_physics(p), with_physics(p, gas=False), with_physics(p, thermal=False)):
        assert default_substeps(on, "esdirk3") == 3 and default_substeps(on, "sdirk3") == 5
    reservoir = dl.replace(dl.load_parameters("remote_reservoir"), {"damper.thermal.enabled": True})
    assert default_substeps(reservoir, "esdirk3") == 4  # the larger of the two
