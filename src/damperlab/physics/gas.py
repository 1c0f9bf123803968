"""Nitrogen exchange between the chambers, their oil and the reserve's charge (docs/model.md, "Temperature, gas").

One compiled pure function, :func:`exchange`, steps the free gas of the three chambers
(rebound, compression, reserve: index 0, 1, 2), the dissolved gas and the charge sample by
sample over a chunk of a run, from the chunk's signals (see :mod:`damperlab.condition`).
"""

from __future__ import annotations

from ._jit import jit


@jit
def _carry(free, x, up, down, net, gross):
    """Gas [kg] a valve moves from chamber ``up`` to ``down``: the emulsion ``net`` [kg] (up → down),
    forward (gross + net)/2 at the gas fraction of ``up``, backward (gross − net)/2 at that of ``down``."""
    both = max(gross, abs(net))
    g = 0.5 * (x[up] + x[down]) * net + 0.5 * (x[up] - x[down]) * both
    free[up] -= g
    free[down] += g


@jit
def exchange(masses, flows, share, capacity, base_energy, rate, nuclei, release_factor, absorb_factor,
             settle_factor, entrainment, free, added, work):
    """Advance the nitrogen inventory over the samples of a chunk, in place (``free``, ``added``, ``work``).

    Parameters
    ----------
    masses : ndarray, shape (3, n + 1)
        Emulsion of each chamber [kg] at every sample and at the chunk's end (the fast model's).
    flows : ndarray, shape (3, n)
        Emulsion mass flows [kg/s]: piston (0 → 1), base (1 → 2), rod guide (0 → 2).
    share, capacity : ndarray, shape (3, n)
        Each chamber's share of the oil [-] and the gas its oil holds at saturation at its pressure [kg].
    base_energy : ndarray, shape (n,)
        Energy dissipated in the base valve during each sample [J].
    rate : float
        Sample rate [Hz].
    nuclei : float
        Free-gas mass fraction that stays free (re-absorption and settling stop there) [-].
    release_factor, absorb_factor, settle_factor : float
        1 − exp(−1/(rate·τ)) of the release, re-absorption and settling time constants τ.
    entrainment : float
        Charge gas entrained into the reserve's oil per joule through the base valve [kg/J].
    free : ndarray, shape (3,)
        Free gas of each chamber [kg]; updated in place.
    added : ndarray, shape (3,)
        Emulsion each chamber gains other than by the flows [kg] (released minus absorbed,
        entrained, settled); accumulated in place.
    work : ndarray, shape (5,)
        Work array; ``work[3]``, ``work[4]`` hold dissolved gas and charge [kg] on entry and exit.

    Notes
    -----
    Per sample: each valve carries the gas fraction of the chamber its flow leaves, with the
    net emulsion taken from the chambers' mass changes (so equal fractions stay equal); then
    each chamber's oil releases its excess over saturation or re-absorbs its deficit
    (working chambers from their bubbles, the reserve from the charge), charge gas is
    entrained into the reserve, and the reserve's bubbles settle into the charge. Every
    transfer moves gas from one place to another: the total is conserved to round-off.
    """
    x = work[:3]
    dissolved = work[3]
    charge = work[4]
    n = flows.shape[1]
    step = 1.0 / rate
    for k in range(n):
        for i in range(3):
            x[i] = free[i] / (masses[i, k] + added[i])
        rod_guide = flows[2, k] * step
        piston = -(masses[0, k + 1] - masses[0, k]) - rod_guide  # exact: what the rebound chamber lost
        base = piston - (masses[1, k + 1] - masses[1, k])
        _carry(free, x, 0, 1, piston, abs(flows[0, k]) * step)
        _carry(free, x, 1, 2, base, abs(flows[1, k]) * step)
        _carry(free, x, 0, 2, rod_guide, abs(flows[2, k]) * step)
        released = 0.0
        absorbed = 0.0
        for i in range(3):
            delta = share[i, k] * dissolved - capacity[i, k]
            release = max(delta, 0.0) * release_factor
            spare = max(free[i] + release - nuclei * (masses[i, k + 1] + added[i]), 0.0)
            if i < 2:  # a working chamber re-absorbs from its bubbles
                take = min(max(-delta, 0.0) * absorb_factor, spare)
                change = release - take
            else:  # the reserve's oil from the charge; its bubbles settle into the charge
                take = min(max(-delta, 0.0) * absorb_factor, charge)
                entrained = min(entrainment * base_energy[k], charge - take)
                settled = spare * settle_factor
                change = release + entrained - settled
                charge += settled - entrained - take
            free[i] += change
            added[i] += change
            released += release
            absorbed += take
        dissolved += absorbed - released
    work[3] = dissolved
    work[4] = charge
