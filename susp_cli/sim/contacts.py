"""Frictional contacts with the critical load model (CLM).

Per contact (surface gap h < 0) between i and j, ``n`` the unit vector from
i to j, ``abar = (a_i + a_j)/2``:

* normal spring ``F_n = k_n abar |h|`` (repulsive: the force on i is
  ``-F_n n``), k_n in F0/a_S^2 so forces are in F0;
* tangential spring ``F_t = k_t abar u_t`` on the stretch ``u_t`` integrated
  from the relative surface velocity (of j with respect to i), force on i is
  ``+F_t``; torques ``T_i = a_i n x F_t``, ``T_j = a_j n x F_t``;
* CLM: frictionless (``u_t = 0``) while ``F_n < F0``; otherwise Coulomb with
  ``|F_t| <= mu (F_n - F0)``, ``u_t`` scaled back onto the bound when it
  slides.  F0 = 1 in these units, whatever the pair.

The lubrication at contact (its value at xi = 0) is the dashpot; there is no
separate damping.
"""

from __future__ import annotations

import math

from numba import njit

from susp_cli.sim.lubrication import XX, XY, XZ, YY, YZ, ZZ

CRITICAL_LOAD = 1.0  # F0 in units of F0


@njit(cache=True)
def contact_forces(radius, pi, pj, nvec, dist, gap, ut, kn, kt, mu, f0, b, fn, ft, frictional, lever_gap=0.0):
    """Contact forces and torques, added into ``b`` (6N, forces then torques per particle).

    ``ut`` (M, 3) is the tangential stretch: projected on the plane normal to
    the current n, reset for open contacts and below the critical load, and
    scaled back onto the Coulomb bound when sliding (in place).  Per pair
    ``fn`` gets the spring normal force (0 if open), ``ft`` the tangential
    force on i and ``frictional`` 1 if F_n >= F0.
    Returns the largest overlap |h|/abar.

    ``lever_gap``: the torque arms are ``a_i + lever_gap h`` and
    ``a_j + lever_gap h``; 0.5 puts both at the contact point (the arms sum to
    the centre distance, so a rigidly rotating pair neither stretches its
    spring nor feels a spurious torque), 0 gives the radii (LF_DEM's).
    """
    max_ov = 0.0
    for p in range(pi.shape[0]):
        h = gap[p]
        if h >= 0.0:
            fn[p] = 0.0
            ft[p, 0] = 0.0
            ft[p, 1] = 0.0
            ft[p, 2] = 0.0
            ut[p, 0] = 0.0
            ut[p, 1] = 0.0
            ut[p, 2] = 0.0
            frictional[p] = 0
            continue
        i = pi[p]
        j = pj[p]
        ai = radius[i]
        aj = radius[j]
        abar = 0.5 * (ai + aj)
        ov = -h / abar
        if ov > max_ov:
            max_ov = ov
        n0 = nvec[p, 0]
        n1 = nvec[p, 1]
        n2 = nvec[p, 2]
        f_n = kn * abar * (-h)
        fn[p] = f_n
        # keep the stretch in the tangent plane of the current contact
        un = ut[p, 0] * n0 + ut[p, 1] * n1 + ut[p, 2] * n2
        ut[p, 0] -= un * n0
        ut[p, 1] -= un * n1
        ut[p, 2] -= un * n2
        if f_n < f0 or mu <= 0.0:
            ut[p, 0] = 0.0
            ut[p, 1] = 0.0
            ut[p, 2] = 0.0
            frictional[p] = 1 if f_n >= f0 else 0
        else:
            frictional[p] = 1
            ktab = kt * abar
            t0 = ktab * ut[p, 0]
            t1 = ktab * ut[p, 1]
            t2 = ktab * ut[p, 2]
            # scaled norm: squares of tiny stretches would underflow and let
            # a force past the bound
            tm = max(abs(t0), abs(t1), abs(t2))
            tn = tm * math.sqrt((t0 / tm) ** 2 + (t1 / tm) ** 2 + (t2 / tm) ** 2) if tm > 0.0 else 0.0
            bound = mu * (f_n - f0)
            if tn > bound:
                s = bound / tn
                ut[p, 0] *= s
                ut[p, 1] *= s
                ut[p, 2] *= s
        ktab = kt * abar
        f0x = ktab * ut[p, 0]
        f0y = ktab * ut[p, 1]
        f0z = ktab * ut[p, 2]
        ft[p, 0] = f0x
        ft[p, 1] = f0y
        ft[p, 2] = f0z
        fx = -f_n * n0 + f0x
        fy = -f_n * n1 + f0y
        fz = -f_n * n2 + f0z
        # n x F_t
        cx = n1 * f0z - n2 * f0y
        cy = n2 * f0x - n0 * f0z
        cz = n0 * f0y - n1 * f0x
        b[6 * i + 0] += fx
        b[6 * i + 1] += fy
        b[6 * i + 2] += fz
        li = ai + lever_gap * h
        lj = aj + lever_gap * h
        b[6 * i + 3] += li * cx
        b[6 * i + 4] += li * cy
        b[6 * i + 5] += li * cz
        b[6 * j + 0] -= fx
        b[6 * j + 1] -= fy
        b[6 * j + 2] -= fz
        b[6 * j + 3] += lj * cx
        b[6 * j + 4] += lj * cy
        b[6 * j + 5] += lj * cz
    return max_ov


@njit(cache=True)
def contact_virial(pi, pj, nvec, dist, gap, fn, ft, pair_class, out):
    """Adds sum over contacts of sym(r n (x) F_i) per pair class to ``out`` (3, 6).

    Multiplied by 6 pi / V this is the contact stress in sigma0 (positive
    pressure for compressed contacts: out has a negative trace).
    """
    for p in range(pi.shape[0]):
        if gap[p] >= 0.0:
            continue
        r = dist[p]
        n0 = nvec[p, 0]
        n1 = nvec[p, 1]
        n2 = nvec[p, 2]
        fx = -fn[p] * n0 + ft[p, 0]
        fy = -fn[p] * n1 + ft[p, 1]
        fz = -fn[p] * n2 + ft[p, 2]
        c = pair_class[p]
        out[c, XX] += r * n0 * fx
        out[c, XY] += 0.5 * r * (n0 * fy + n1 * fx)
        out[c, XZ] += 0.5 * r * (n0 * fz + n2 * fx)
        out[c, YY] += r * n1 * fy
        out[c, YZ] += 0.5 * r * (n1 * fz + n2 * fy)
        out[c, ZZ] += r * n2 * fz


@njit(cache=True)
def sliding_velocities(radius, pi, pj, nvec, gap, vel, shear_rate, vt, lever_gap=0.0):
    """Tangential relative surface velocity of j w.r.t. i at each contact.

    ``vel`` (6N) are the non-affine velocities (u', w'); the affine part adds
    ``shear_rate * r_y e_x`` to u_j - u_i and the imposed rotation
    ``w_inf = -shear_rate/2 e_z`` to both spheres.  ``vt`` (M, 3) is zero for
    open pairs.  Returns the largest sliding speed [a_S x rate].
    ``lever_gap`` as in :func:`contact_forces` (the rotation lever arms
    a_i + lever_gap h and a_j + lever_gap h).
    """
    vmax = 0.0
    for p in range(pi.shape[0]):
        if gap[p] >= 0.0:
            vt[p, 0] = 0.0
            vt[p, 1] = 0.0
            vt[p, 2] = 0.0
            continue
        i = pi[p]
        j = pj[p]
        ai = radius[i]
        aj = radius[j]
        n0 = nvec[p, 0]
        n1 = nvec[p, 1]
        n2 = nvec[p, 2]
        r_y = n1 * (ai + aj + gap[p])
        v0 = vel[6 * j + 0] - vel[6 * i + 0] + shear_rate * r_y
        v1 = vel[6 * j + 1] - vel[6 * i + 1]
        v2 = vel[6 * j + 2] - vel[6 * i + 2]
        # minus (l_i w_i + l_j w_j) x n, with w = w' + w_inf and the lever arms l
        li = ai + lever_gap * gap[p]
        lj = aj + lever_gap * gap[p]
        w0 = li * vel[6 * i + 3] + lj * vel[6 * j + 3]
        w1 = li * vel[6 * i + 4] + lj * vel[6 * j + 4]
        w2 = li * vel[6 * i + 5] + lj * vel[6 * j + 5] - 0.5 * shear_rate * (li + lj)
        v0 -= w1 * n2 - w2 * n1
        v1 -= w2 * n0 - w0 * n2
        v2 -= w0 * n1 - w1 * n0
        vn = v0 * n0 + v1 * n1 + v2 * n2
        t0 = v0 - vn * n0
        t1 = v1 - vn * n1
        t2 = v2 - vn * n2
        vt[p, 0] = t0
        vt[p, 1] = t1
        vt[p, 2] = t2
        s = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        if s > vmax:
            vmax = s
    return vmax
