"""Particle stress of the pair interactions, split by pair class (SS, LS, LL).

All sums here are in reduced units (forces F/(6 pi eta0) x lengths); the
stress in sigma0 is ``6 pi / V`` times them (PHYSICS.md units: sigma0 =
F0/(6 pi a_S^2) and the drag of a sphere is a).  Components are stored as
(xx, xy, xz, yy, yz, zz).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from susp_cli.sim.lubrication import pair_strain_stresslet, pair_velocity_stresslet

CLASS_NAMES = ("SS", "LS", "LL")


@njit(cache=True)
def pair_classes(species, pi, pj, out):
    """0 for small-small, 1 for large-small, 2 for large-large pairs."""
    for p in range(pi.shape[0]):
        out[p] = species[pi[p]] + species[pj[p]]


@njit(cache=True)
def hydro_stresslets(pi, pj, nvec, lub, loglub, active, species, consts, pair_class,
                     vel_rate, vel_contact, out_rate, out_contact):
    """Lubrication stresslets per pair class.

    ``out_rate[c]`` += sum of -(G U1 + H W1) + M:E_hat (per unit shear rate, U1
    the velocities driven by the imposed shear); ``out_contact[c]`` += sum of
    -(G U_C + H W_C) (the velocities driven by contact forces).
    """
    s = np.empty(6)
    sc = np.empty(6)
    for p in range(pi.shape[0]):
        if not active[p]:
            continue
        i = pi[p]
        j = pj[p]
        c = consts[species[i] * 2 + species[j]]
        n_p = nvec[p]
        s[:] = 0.0
        sc[:] = 0.0
        pair_velocity_stresslet(n_p, lub[p], loglub[p], c,
                                vel_rate[6 * i:6 * i + 3], vel_rate[6 * i + 3:6 * i + 6],
                                vel_rate[6 * j:6 * j + 3], vel_rate[6 * j + 3:6 * j + 6], s)
        pair_strain_stresslet(n_p, lub[p], loglub[p], c, s)
        pair_velocity_stresslet(n_p, lub[p], loglub[p], c,
                                vel_contact[6 * i:6 * i + 3], vel_contact[6 * i + 3:6 * i + 6],
                                vel_contact[6 * j:6 * j + 3], vel_contact[6 * j + 3:6 * j + 6], sc)
        k = pair_class[p]
        for q in range(6):
            out_rate[k, q] += s[q]
            out_contact[k, q] += sc[q]
