"""Pairwise lubrication: leading singular terms of the Jeffrey & Onishi (1984)
two-sphere resistance functions for unequal spheres, regularised at contact.

Conventions (Kim & Karrila, "Microhydrodynamics", ch. 11):

* pair (i, j) = spheres (1, 2), radii a0 = a_i, a1 = a_j, size ratio
  lam = a1/a0, unit vector ``n`` from i to j, dimensionless gap
  ``xi = 2 h / (a0 + a1)`` with ``h = r - a0 - a1``;
* the singular terms are ``~ 1/xi`` (X^A, X^G, X^M) and ``~ log(1/xi)``
  (Y^A, Y^B, Y^C, Y^G, Y^H, Y^M).  The regularised coefficients are
  ``lub = 1/(xi + delta_lub)`` and ``loglub = log(lub)``; at and past
  contact (xi <= 0) the value at xi = 0 is kept (docs/physics.md, "Resistance");
* units: forces F/(6 pi eta0), i.e. the Stokes drag of a sphere of radius a
  is ``a``; the dimensional prefactors of the 11/12/21/22 functions
  (6 pi a0, 3 pi (a0+a1), 4 pi a0^2, pi (a0+a1)^2, 8 pi a0^3 ...) are
  folded into the constants below, divided by 6 pi.

Grand resistance structure for the pair (hydrodynamic force F, torque T,
stresslet S on sphere alpha; velocities relative to the imposed flow)::

    F_a = -sum_b [A_ab U_b + Bt_ab W_b] + sum_b Gt_ab : E
    T_a = -sum_b [B_ab U_b + C_ab W_b]  + sum_b Ht_ab : E
    S_a = -sum_b [G_ab U_b + H_ab W_b]  + sum_b M_ab : E

    A_ab = XA_ab n n + YA_ab (I - n n)
    B_ab = YB_ab [n]x      ( ([n]x)_ik = eps_ikl n_l, so B u = YB u x n )
    Bt_ab = (B_ba)^T,  Gt_ab = (G_ba)^T, Ht_ab = (H_ba)^T
    C_ab = YC_ab (I - n n)                 (X^C has no singular term)

The stresslets are computed without trace removal, as LF_DEM does, so that
the particle pressure has a meaning.  Index order of the constants is given
by the ``K_*`` names below.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# --- indices into the constants vector of a pair ---------------------------
K_XA11, K_XA12, K_XA22 = 0, 1, 2
K_YA11, K_YA12, K_YA22 = 3, 4, 5
K_YB11, K_YB12, K_YB21, K_YB22 = 6, 7, 8, 9
K_YC11, K_YC12, K_YC22 = 10, 11, 12
K_XG11, K_XG12, K_XG21, K_XG22 = 13, 14, 15, 16
K_YG11, K_YG12, K_YG21, K_YG22 = 17, 18, 19, 20
K_YH11, K_YH12, K_YH21, K_YH22 = 21, 22, 23, 24
K_XM11, K_XM12, K_XM22 = 25, 26, 27
K_YM11, K_YM12, K_YM22 = 28, 29, 30
N_CONST = 31

# Stress components are stored as (xx, xy, xz, yy, yz, zz).
XX, XY, XZ, YY, YZ, ZZ = 0, 1, 2, 3, 4, 5


# --- Jeffrey-Onishi leading coefficients g(lam), lam = a_j / a_i ----------
@njit(cache=True)
def g1_XA(l):
    return 2.0 * l * l / (1.0 + l) ** 3


@njit(cache=True)
def g2_YA(l):
    return (4.0 / 15.0) * l * (2.0 + l + 2.0 * l * l) / (1.0 + l) ** 3


@njit(cache=True)
def g2_YB(l):
    return -(1.0 / 5.0) * l * (4.0 + l) / (1.0 + l) ** 2


@njit(cache=True)
def g2_YC(l):
    return (2.0 / 5.0) * l / (1.0 + l)


@njit(cache=True)
def g4_YC(l):
    return (4.0 / 5.0) * l * l / (1.0 + l) ** 4


@njit(cache=True)
def g1_XG(l):
    return 3.0 * l * l / (1.0 + l) ** 3


@njit(cache=True)
def g2_YG(l):
    return (1.0 / 10.0) * l * (4.0 - l + 7.0 * l * l) / (1.0 + l) ** 3


@njit(cache=True)
def g2_YH(l):
    return (1.0 / 10.0) * l * (2.0 - l) / (1.0 + l) ** 2


@njit(cache=True)
def g5_YH(l):
    return (1.0 / 20.0) * l * l * (1.0 + 7.0 * l) / (1.0 + l) ** 2


@njit(cache=True)
def g1_XM(l):
    return (6.0 / 5.0) * l * l / (1.0 + l) ** 3


@njit(cache=True)
def g4_XM(l):
    return (6.0 / 5.0) * l ** 3 / (1.0 + l) ** 3


@njit(cache=True)
def g2_YM(l):
    return (6.0 / 25.0) * l * (1.0 - l + 4.0 * l * l) / (1.0 + l) ** 3


@njit(cache=True)
def g5_YM(l):
    return (3.0 / 50.0) * l * l * (7.0 - 10.0 * l + 7.0 * l * l) / (1.0 + l) ** 3


@njit(cache=True)
def pair_constants(a0, a1):
    """Dimensional leading coefficients of pair (a0, a1) [units of 6 pi eta0].

    Multiply the X entries by ``lub`` and the Y entries by ``loglub``.
    Symmetries (JO 1984): X_ab(l) = X_ba(l) = X_{3-a,3-b}(1/l) for A, C, M;
    B, G: Y_21(l) = -Y_12(1/l), Y_22(l) = -Y_11(1/l); H: Y_21(l) = Y_12(1/l).
    """
    c = np.empty(N_CONST)
    l = a1 / a0
    il = 1.0 / l
    lp1 = 1.0 + l
    ro = a0 + a1
    # normalisations / (6 pi): 6 pi a, 3 pi (a0+a1) ; 4 pi a^2, pi ro^2 ;
    # 8 pi a^3, pi ro^3 ; 4 pi a^2 (G) ; 8 pi a^3 (H) ; 20/3 pi a^3, 5/6 pi ro^3 (M)
    half_ro = 0.5 * ro
    s2_0 = a0 * a0 * (2.0 / 3.0)
    s2_1 = a1 * a1 * (2.0 / 3.0)
    s2_r = ro * ro / 6.0
    s3_0 = a0 ** 3 * (4.0 / 3.0)
    s3_1 = a1 ** 3 * (4.0 / 3.0)
    s3_r = ro ** 3 / 6.0
    m3_0 = a0 ** 3 * (10.0 / 9.0)
    m3_1 = a1 ** 3 * (10.0 / 9.0)
    m3_r = ro ** 3 * (5.0 / 36.0)

    c[K_XA11] = a0 * g1_XA(l)
    c[K_XA12] = half_ro * (-2.0 / lp1) * g1_XA(l)
    c[K_XA22] = a1 * g1_XA(il)
    c[K_YA11] = a0 * g2_YA(l)
    c[K_YA12] = half_ro * (-2.0 / lp1) * g2_YA(l)
    c[K_YA22] = a1 * g2_YA(il)
    c[K_YB11] = s2_0 * g2_YB(l)
    c[K_YB12] = s2_r * (-4.0 / lp1 ** 2) * g2_YB(l)
    c[K_YB21] = s2_r * (4.0 * l * l / lp1 ** 2) * g2_YB(il)
    c[K_YB22] = -s2_1 * g2_YB(il)
    c[K_YC11] = s3_0 * g2_YC(l)
    c[K_YC12] = s3_r * g4_YC(l)
    c[K_YC22] = s3_1 * g2_YC(il)
    c[K_XG11] = s2_0 * g1_XG(l)
    c[K_XG12] = s2_r * (-4.0 / lp1 ** 2) * g1_XG(l)
    c[K_XG21] = s2_r * (4.0 * l * l / lp1 ** 2) * g1_XG(il)
    c[K_XG22] = -s2_1 * g1_XG(il)
    c[K_YG11] = s2_0 * g2_YG(l)
    c[K_YG12] = s2_r * (-4.0 / lp1 ** 2) * g2_YG(l)
    c[K_YG21] = s2_r * (4.0 * l * l / lp1 ** 2) * g2_YG(il)
    c[K_YG22] = -s2_1 * g2_YG(il)
    c[K_YH11] = s3_0 * g2_YH(l)
    c[K_YH12] = s3_r * (8.0 / lp1 ** 3) * g5_YH(l)
    c[K_YH21] = s3_r * (8.0 * l ** 3 / lp1 ** 3) * g5_YH(il)
    c[K_YH22] = s3_1 * g2_YH(il)
    c[K_XM11] = m3_0 * g1_XM(l)
    c[K_XM12] = m3_r * (8.0 / lp1 ** 3) * g4_XM(l)
    c[K_XM22] = m3_1 * g1_XM(il)
    c[K_YM11] = m3_0 * g2_YM(l)
    c[K_YM12] = m3_r * (8.0 / lp1 ** 3) * g5_YM(l)
    c[K_YM22] = m3_1 * g2_YM(il)
    return c


@njit(cache=True)
def lub_length(a0, a1):
    """Length that scales the lubrication cut-off of a pair [a_S] (LF_DEM's rule)."""
    q = a0 / a1
    if 0.5 < q < 2.0:
        return 0.5 * (a0 + a1)
    return min(a0, a1)


@njit(cache=True)
def contact_strain_scale(h, a0, a1):
    """Factor on a pair's strain forcing and G stresslets (M: its square) [1]:
    ``r/(a0 + a1) = 1 + h/(a0 + a1)`` in contact (h < 0), else 1.

    The Jeffrey-Onishi strain functions give the force of the imposed strain on
    a pair at contact distance ``a0 + a1``, where the strain moves the two
    surfaces apart at ``E.(a0 + a1) n``. An overlapping pair is closer
    (r < a0 + a1), so the strain moves it at ``E.r n``. With the resistance
    held at its xi = 0 value (the contact's dashpot), the forcing must follow
    that actual affine motion, or a pair moving affinely would feel a net
    force ``(|h|/(a0 + a1)) R E.(a0 + a1) n``: a spurious repulsion that grows
    with the overlap, 1/delta_lub times more than the spring's O(h) force
    would make it matter. LF_DEM's contact dashpot acts on the actual affine
    velocities (``R_FU^dashpot . U_inf``), which this reproduces.
    """
    if h < 0.0:
        return 1.0 + h / (a0 + a1)
    return 1.0


@njit(cache=True)
def lub_coefficients(h, a0, a1, delta_lub):
    """Regularised (1/xi, log(1/xi)) of a pair at surface gap h [a_S].

    xi = 2h/(a0+a1) is replaced by xi + delta_lub; for h <= 0 (contact) the
    value at xi = 0 is kept.
    """
    xi = 2.0 * h / (a0 + a1)
    if xi < 0.0:
        xi = 0.0
    lub = 1.0 / (xi + delta_lub)
    return lub, math.log(lub)


@njit(cache=True, inline="always")
def _eps_n(a, b, n):
    """([n]x)_ab = eps_abl n_l."""
    if a == b:
        return 0.0
    k = 3 - a - b
    return n[k] if (a, b) in ((0, 1), (1, 2), (2, 0)) else -n[k]


@njit(cache=True, inline="always")
def resistance_scalars(c, lub, loglub):
    """The pair's X^A, Y^A, Y^B, Y^C values at the regularised gap (6 pi eta0 units)."""
    return (c[K_XA11] * lub, c[K_XA12] * lub, c[K_XA22] * lub,
            c[K_YA11] * loglub, c[K_YA12] * loglub, c[K_YA22] * loglub,
            c[K_YB11] * loglub, c[K_YB12] * loglub, c[K_YB21] * loglub, c[K_YB22] * loglub,
            c[K_YC11] * loglub, c[K_YC12] * loglub, c[K_YC22] * loglub)


@njit(cache=True)
def pair_blocks(n, lub, loglub, c, out):
    """The pair's 12x12 resistance matrix, rows/cols (u_i, w_i, u_j, w_j).

    ``out`` (12, 12) is overwritten.  Forces and torques on the pair are
    ``-out @ (u_i, w_i, u_j, w_j)`` (velocities relative to the imposed flow).
    """
    (xa11, xa12, xa22, ya11, ya12, ya22, yb11, yb12, yb21, yb22,
     yc11, yc12, yc22) = resistance_scalars(c, lub, loglub)
    for a in range(3):
        for b in range(3):
            nn = n[a] * n[b]
            tp = (1.0 if a == b else 0.0) - nn
            ex = _eps_n(a, b, n)
            # translation-translation
            out[a, b] = xa11 * nn + ya11 * tp
            out[a, 6 + b] = xa12 * nn + ya12 * tp
            out[6 + a, b] = out[a, 6 + b]
            out[6 + a, 6 + b] = xa22 * nn + ya22 * tp
            # rotation-rotation
            out[3 + a, 3 + b] = yc11 * tp
            out[3 + a, 9 + b] = yc12 * tp
            out[9 + a, 3 + b] = yc12 * tp
            out[9 + a, 9 + b] = yc22 * tp
            # torque from translation: B_ab ; force from rotation: Bt_ab = (B_ba)^T
            out[3 + a, b] = yb11 * ex          # T_i <- u_i
            out[3 + a, 6 + b] = yb12 * ex      # T_i <- u_j
            out[9 + a, b] = yb21 * ex          # T_j <- u_i
            out[9 + a, 6 + b] = yb22 * ex      # T_j <- u_j
    for a in range(3):
        for b in range(3):
            out[a, 3 + b] = out[3 + b, a]            # F_i <- w_i  = (B_11)^T
            out[a, 9 + b] = out[9 + b, a]            # F_i <- w_j  = (B_21)^T
            out[6 + a, 3 + b] = out[3 + b, 6 + a]    # F_j <- w_i  = (B_12)^T
            out[6 + a, 9 + b] = out[9 + b, 6 + a]    # F_j <- w_j  = (B_22)^T


@njit(cache=True)
def pair_strain_forcing(n, lub, loglub, c, out):
    """Forces/torques (Gt:E, Ht:E) on the pair per unit shear rate [6 pi eta0 units].

    Imposed flow u = shear_rate * y e_x (x flow, y gradient): E_hat_xy = E_hat_yx = 1/2.
    ``out`` (12,) = (F_i, T_i, F_j, T_j).  At leading order this equals
    ``-R_pair . U_inf`` for the relative affine motion at contact distance.
    """
    nEn = n[0] * n[1]
    En0 = 0.5 * n[1]
    En1 = 0.5 * n[0]
    # 2 E.n - 2 (nEn) n  (tangential part, doubled)
    t0 = 2.0 * En0 - 2.0 * nEn * n[0]
    t1 = 2.0 * En1 - 2.0 * nEn * n[1]
    t2 = -2.0 * nEn * n[2]
    # n x (E.n)
    c0 = n[1] * 0.0 - n[2] * En1
    c1 = n[2] * En0 - n[0] * 0.0
    c2 = n[0] * En1 - n[1] * En0
    xg_i = (c[K_XG11] + c[K_XG21]) * lub
    xg_j = (c[K_XG12] + c[K_XG22]) * lub
    yg_i = (c[K_YG11] + c[K_YG21]) * loglub
    yg_j = (c[K_YG12] + c[K_YG22]) * loglub
    yh_i = 2.0 * (c[K_YH11] + c[K_YH21]) * loglub
    yh_j = 2.0 * (c[K_YH12] + c[K_YH22]) * loglub
    out[0] = xg_i * nEn * n[0] + yg_i * t0
    out[1] = xg_i * nEn * n[1] + yg_i * t1
    out[2] = xg_i * nEn * n[2] + yg_i * t2
    out[3] = yh_i * c0
    out[4] = yh_i * c1
    out[5] = yh_i * c2
    out[6] = xg_j * nEn * n[0] + yg_j * t0
    out[7] = xg_j * nEn * n[1] + yg_j * t1
    out[8] = xg_j * nEn * n[2] + yg_j * t2
    out[9] = yh_j * c0
    out[10] = yh_j * c1
    out[11] = yh_j * c2


@njit(cache=True, inline="always")
def _sym_add(s, w, p0, p1, p2, q0, q1, q2):
    """s += w * (p q^T + q p^T) in (xx, xy, xz, yy, yz, zz) storage."""
    s[XX] += w * 2.0 * p0 * q0
    s[XY] += w * (p0 * q1 + q0 * p1)
    s[XZ] += w * (p0 * q2 + q0 * p2)
    s[YY] += w * 2.0 * p1 * q1
    s[YZ] += w * (p1 * q2 + q1 * p2)
    s[ZZ] += w * 2.0 * p2 * q2


@njit(cache=True)
def pair_velocity_stresslet(n, lub, loglub, c, ui, wi, uj, wj, s):
    """Adds to ``s`` (6,) the stresslets S_i + S_j = -(G U + H W) of the pair.

    Velocities relative to the imposed flow; units 6 pi eta0 a_S^3 x rate.
    """
    xg_i_i = c[K_XG11] * lub
    xg_i_j = c[K_XG12] * lub
    xg_j_i = c[K_XG21] * lub
    xg_j_j = c[K_XG22] * lub
    yg_i_i = c[K_YG11] * loglub
    yg_i_j = c[K_YG12] * loglub
    yg_j_i = c[K_YG21] * loglub
    yg_j_j = c[K_YG22] * loglub
    yh_i_i = c[K_YH11] * loglub
    yh_i_j = c[K_YH12] * loglub
    yh_j_i = c[K_YH21] * loglub
    yh_j_j = c[K_YH22] * loglub
    # S_a = -sum_b [XG_ab (n.U_b) n n + YG_ab (n U_b + U_b n - 2 n n (n.U_b))
    #              + YH_ab ((W_b x n) n + n (W_b x n))]
    xg = xg_i_i + xg_j_i  # coefficient of (n.u_i) summed over a = i, j
    xgj = xg_i_j + xg_j_j
    ygi = yg_i_i + yg_j_i
    ygj = yg_i_j + yg_j_j
    yhi = yh_i_i + yh_j_i
    yhj = yh_i_j + yh_j_j
    nui = n[0] * ui[0] + n[1] * ui[1] + n[2] * ui[2]
    nuj = n[0] * uj[0] + n[1] * uj[1] + n[2] * uj[2]
    n0, n1, n2 = n[0], n[1], n[2]
    # X^G part: -(xg nui + xgj nuj) n n
    cx = -(xg * nui + xgj * nuj)
    _sym_add(s, 0.5 * cx, n0, n1, n2, n0, n1, n2)
    # Y^G part: -(ygi (n ui + ui n - 2 nn nui) + ygj (...uj))
    t0 = ygi * (ui[0] - n0 * nui) + ygj * (uj[0] - n0 * nuj)
    t1 = ygi * (ui[1] - n1 * nui) + ygj * (uj[1] - n1 * nuj)
    t2 = ygi * (ui[2] - n2 * nui) + ygj * (uj[2] - n2 * nuj)
    _sym_add(s, -1.0, n0, n1, n2, t0, t1, t2)
    # Y^H part: -(YH ((W x n) n + n (W x n)))
    w0 = yhi * (wi[1] * n2 - wi[2] * n1) + yhj * (wj[1] * n2 - wj[2] * n1)
    w1 = yhi * (wi[2] * n0 - wi[0] * n2) + yhj * (wj[2] * n0 - wj[0] * n2)
    w2 = yhi * (wi[0] * n1 - wi[1] * n0) + yhj * (wj[0] * n1 - wj[1] * n0)
    _sym_add(s, -1.0, n0, n1, n2, w0, w1, w2)


@njit(cache=True)
def pair_strain_stresslet(n, lub, loglub, c, s):
    """Adds to ``s`` (6,) the stresslets (M:E_hat) of both spheres, per unit shear rate."""
    xm = (c[K_XM11] + 2.0 * c[K_XM12] + c[K_XM22]) * lub
    ym = (c[K_YM11] + 2.0 * c[K_YM12] + c[K_YM22]) * loglub
    n0, n1, n2 = n[0], n[1], n[2]
    nEn = n0 * n1
    # (3/2) XM n n (nEn) + YM (n (E n) + (E n) n - 2 n n (nEn)),  E n = (n1/2, n0/2, 0)
    _sym_add(s, 0.5 * (1.5 * xm * nEn - 2.0 * ym * nEn), n0, n1, n2, n0, n1, n2)
    _sym_add(s, ym, n0, n1, n2, 0.5 * n1, 0.5 * n0, 0.0)
