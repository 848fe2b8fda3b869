"""Particle stress of the pair interactions, split by pair class (SS, LS, LL; or
the pairs of three size classes of a polydisperse suspension).

All sums here are in reduced units (forces F/(6 pi eta0) x lengths); the
stress in sigma0 is ``6 pi / V`` times them (docs/physics.md, "Units": sigma0 =
F0/(6 pi a_S^2) and the drag of a sphere is a).  Components are stored as
(xx, xy, xz, yy, yz, zz).
"""

from __future__ import annotations

from numba import njit

from susp_cli.sim.lubrication import (
    K_XG11, K_XG12, K_XG21, K_XG22, K_XM11, K_XM12, K_XM22, K_YG11, K_YG12, K_YG21, K_YG22,
    K_YH11, K_YH12, K_YH21, K_YH22, K_YM11, K_YM12, K_YM22, XX, XY, XZ, YY, YZ, ZZ,
)

#: the pair classes of the accumulators: unordered pairs of three size classes
#: (observables.PAIR_CLASSES); a bidisperse run books small as 0, large as 2
PAIR_CLASS_NAMES = ("FF", "FM", "FC", "MM", "MC", "CC")
N_SIZE_CLASSES = 3


@njit(cache=True)
def pair_class_index(a, b):
    """Index of the unordered pair of size classes (a, b) in PAIR_CLASS_NAMES."""
    if a > b:
        a, b = b, a
    return a * N_SIZE_CLASSES - (a * (a - 1)) // 2 + (b - a)


@njit(cache=True)
def pair_classes(size_class, pi, pj, out):
    """Pair class of every listed pair from the size classes (0, 1, 2) of its particles."""
    for p in range(pi.shape[0]):
        out[p] = pair_class_index(size_class[pi[p]], size_class[pj[p]])


@njit(cache=True)
def hydro_stresslets(pi, pj, nvec, lub, loglub, active, species, consts, pair_class,
                     vel_rate, vel_contact, out_rate, out_contact, strain_scale):
    """Lubrication stresslets per pair class.

    ``out_rate[c]`` += sum of -(G U1 + H W1) + M:E_hat (per unit shear rate, U1
    the velocities driven by the imposed shear); ``out_contact[c]`` += sum of
    -(G U_C + H W_C) (the velocities driven by contact forces).  The same
    expressions as :func:`~susp_cli.sim.lubrication.pair_velocity_stresslet`
    and ``pair_strain_stresslet`` (which the tests check), evaluated for both
    velocity sets at once: this loop is on every step's critical path.
    ``strain_scale`` (per pair, from ``assemble``) scales the G and H terms of an
    overlapping pair as its strain forcing, and M by its square, so that the
    stresslets stay the transposes of the forcing (power balance).
    """
    for p in range(pi.shape[0]):
        if not active[p]:
            continue
        i = pi[p]
        j = pj[p]
        c = consts[species[i], species[j]]
        lb = lub[p]
        llb = loglub[p]
        n0 = nvec[p, 0]
        n1 = nvec[p, 1]
        n2 = nvec[p, 2]
        xgi = (c[K_XG11] + c[K_XG21]) * lb
        xgj = (c[K_XG12] + c[K_XG22]) * lb
        ygi = (c[K_YG11] + c[K_YG21]) * llb
        ygj = (c[K_YG12] + c[K_YG22]) * llb
        yhi = (c[K_YH11] + c[K_YH21]) * llb
        yhj = (c[K_YH12] + c[K_YH22]) * llb
        sc = strain_scale[p]
        if sc != 1.0:
            xgi *= sc
            xgj *= sc
            ygi *= sc
            ygj *= sc
            yhi *= sc
            yhj *= sc
        k = pair_class[p]
        for which in range(2):
            vel = vel_rate if which == 0 else vel_contact
            out = out_rate if which == 0 else out_contact
            ui0 = vel[6 * i]
            ui1 = vel[6 * i + 1]
            ui2 = vel[6 * i + 2]
            wi0 = vel[6 * i + 3]
            wi1 = vel[6 * i + 4]
            wi2 = vel[6 * i + 5]
            uj0 = vel[6 * j]
            uj1 = vel[6 * j + 1]
            uj2 = vel[6 * j + 2]
            wj0 = vel[6 * j + 3]
            wj1 = vel[6 * j + 4]
            wj2 = vel[6 * j + 5]
            nui = n0 * ui0 + n1 * ui1 + n2 * ui2
            nuj = n0 * uj0 + n1 * uj1 + n2 * uj2
            cx = -(xgi * nui + xgj * nuj)
            # q = -(YG tangential velocity part + YH (W x n)); S += cx n n + (n q + q n)
            q0 = -(ygi * (ui0 - n0 * nui) + ygj * (uj0 - n0 * nuj)
                   + yhi * (wi1 * n2 - wi2 * n1) + yhj * (wj1 * n2 - wj2 * n1))
            q1 = -(ygi * (ui1 - n1 * nui) + ygj * (uj1 - n1 * nuj)
                   + yhi * (wi2 * n0 - wi0 * n2) + yhj * (wj2 * n0 - wj0 * n2))
            q2 = -(ygi * (ui2 - n2 * nui) + ygj * (uj2 - n2 * nuj)
                   + yhi * (wi0 * n1 - wi1 * n0) + yhj * (wj0 * n1 - wj1 * n0))
            out[k, XX] += cx * n0 * n0 + 2.0 * n0 * q0
            out[k, XY] += cx * n0 * n1 + n0 * q1 + n1 * q0
            out[k, XZ] += cx * n0 * n2 + n0 * q2 + n2 * q0
            out[k, YY] += cx * n1 * n1 + 2.0 * n1 * q1
            out[k, YZ] += cx * n1 * n2 + n1 * q2 + n2 * q1
            out[k, ZZ] += cx * n2 * n2 + 2.0 * n2 * q2
        # M : E_hat, per unit shear rate: (3/2) XM nn (nEn) + YM (n En + En n - 2 nn nEn)
        xm = (c[K_XM11] + 2.0 * c[K_XM12] + c[K_XM22]) * lb * sc * sc
        ym = (c[K_YM11] + 2.0 * c[K_YM12] + c[K_YM22]) * llb * sc * sc
        nEn = n0 * n1
        a = 1.5 * xm * nEn - 2.0 * ym * nEn
        e0 = 0.5 * n1
        e1 = 0.5 * n0
        out_rate[k, XX] += a * n0 * n0 + ym * 2.0 * n0 * e0
        out_rate[k, XY] += a * n0 * n1 + ym * (n0 * e1 + n1 * e0)
        out_rate[k, XZ] += a * n0 * n2 + ym * (n2 * e0)
        out_rate[k, YY] += a * n1 * n1 + ym * 2.0 * n1 * e1
        out_rate[k, YZ] += a * n1 * n2 + ym * (n2 * e1)
        out_rate[k, ZZ] += a * n2 * n2
