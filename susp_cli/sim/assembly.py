"""Per-step assembly: pair geometry, the resistance matrix values in a reused
upper-triangular CSR pattern, and the strain forcing (R_FE : E); and, for
tests and benchmarks, the whole matrix as scipy CSR (:func:`resistance_matrix_csr`).

The pair kernels come from :mod:`susp_cli.sim.lubrication`, which imports
nothing from here: physics of one pair below, the sum over pairs above.

Degrees of freedom are interleaved per particle, (u_x, u_y, u_z, w_x, w_y,
w_z), so particle i owns rows 6i..6i+5.  The pattern holds one dense 6x6
block per particle and one per pair of the neighbour list (pairs inside the
skin but beyond the lubrication range carry explicit zeros), so it only
changes when the neighbour list is rebuilt.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from susp_cli.sim.box import pair_displacement
from susp_cli.sim.lubrication import (
    N_CONST,
    _eps_n,
    contact_strain_scale,
    resistance_scalars,
    lub_coefficients,
    lub_length,
    pair_blocks,
    pair_constants,
    pair_strain_forcing,
)


def constants_table(*radii: float) -> np.ndarray:
    """Lubrication constants of every ordered pair of species, ``tab[s_i, s_j]``.

    Species k has radius ``radii[k]`` [a_S]: ``constants_table(1, delta)`` for a
    bidisperse suspension (0 small, 1 large), one radius per size class of a
    polydisperse one.  Shape (K, K, N_CONST) for K radii.
    """
    k = len(radii)
    if k < 1:
        raise ValueError("constants_table needs at least one radius")
    tab = np.empty((k, k, N_CONST))
    for si in range(k):
        for sj in range(k):
            tab[si, sj] = pair_constants(float(radii[si]), float(radii[sj]))
    return tab


@njit(cache=True)
def drag_diagonal(radius):
    """Diagonal of the one-body Stokes drag: a (translation), 4/3 a^3 (rotation) [6 pi eta0]."""
    n = radius.shape[0]
    d = np.empty(6 * n)
    for i in range(n):
        a = radius[i]
        for k in range(3):
            d[6 * i + k] = a
            d[6 * i + 3 + k] = (4.0 / 3.0) * a * a * a
    return d


@njit(cache=True)
def build_pattern(n, pi, pj):
    """Upper-triangular CSR pattern of the 6N x 6N matrix for pair list (pi < pj, sorted).

    Returns (indptr, indices, diag_ptr[N,6], pair_ptr[M,6]): ``diag_ptr[i,a]``
    is the data index of entry (6i+a, 6i+a) (the row continues with columns
    6i+a+1 .. 6i+5); ``pair_ptr[p,a]`` the index of (6 pi[p] + a, 6 pj[p]),
    followed by the 5 next columns.
    """
    m = pi.shape[0]
    deg = np.zeros(n, np.int64)
    for p in range(m):
        deg[pi[p]] += 1
    first = np.zeros(n + 1, np.int64)  # first pair index of particle i as pi
    for i in range(n):
        first[i + 1] = first[i] + deg[i]
    indptr = np.zeros(6 * n + 1, np.int64)
    for i in range(n):
        for a in range(6):
            r = 6 * i + a
            indptr[r + 1] = indptr[r] + (6 - a) + 6 * deg[i]
    nnz = indptr[6 * n]
    indices = np.empty(nnz, np.int64)
    diag_ptr = np.empty((n, 6), np.int64)
    pair_ptr = np.empty((m, 6), np.int64)
    for i in range(n):
        for a in range(6):
            r = 6 * i + a
            k = indptr[r]
            diag_ptr[i, a] = k
            for b in range(a, 6):
                indices[k] = 6 * i + b
                k += 1
            for p in range(first[i], first[i + 1]):
                pair_ptr[p, a] = k
                j = pj[p]
                for b in range(6):
                    indices[k] = 6 * j + b
                    k += 1
    return indptr, indices, diag_ptr, pair_ptr


@njit(cache=True)
def pair_geometry(pos, radius, L, offset, pi, pj, nvec, dist, gap, img):
    """Centre distance, unit vector i->j, surface gap h and LE image index per pair."""
    for p in range(pi.shape[0]):
        i = pi[p]
        j = pj[p]
        dx, dy, dz, m = pair_displacement(pos[i], pos[j], L, offset)
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        dist[p] = r
        nvec[p, 0] = dx / r
        nvec[p, 1] = dy / r
        nvec[p, 2] = dz / r
        gap[p] = r - radius[i] - radius[j]
        img[p] = m


@njit(cache=True)
def assemble(radius, species, pi, pj, nvec, gap, consts, lub_max_gap, delta_lub,
             diag_ptr, pair_ptr, data, b_strain, lub, loglub, active, strain_scale, at_separation=True):
    """Fill the matrix values and the strain forcing for the current geometry.

    ``data`` (nnz) is overwritten with drag + lubrication; ``b_strain`` (6N) with
    R_FE:E_hat (forces/torques per unit shear rate).  Per pair, ``lub``,
    ``loglub``, ``active`` (inside the lubrication range or in contact) and
    ``strain_scale`` (:func:`~susp_cli.sim.lubrication.contact_strain_scale`,
    the overlapping pair's strain forcing follows its actual separation; 1
    everywhere with ``at_separation=False``, SimParams.contact_strain_forcing
    "contact") are stored for the stress computation.
    """
    n = radius.shape[0]
    data[:] = 0.0
    b_strain[:] = 0.0
    for i in range(n):
        a = radius[i]
        for k in range(3):
            data[diag_ptr[i, k]] += a
            data[diag_ptr[i, 3 + k]] += (4.0 / 3.0) * a * a * a
    frc = np.empty(12)
    for p in range(pi.shape[0]):
        i = pi[p]
        j = pj[p]
        ai = radius[i]
        aj = radius[j]
        h = gap[p]
        if h >= lub_max_gap * lub_length(ai, aj):
            active[p] = False
            lub[p] = 0.0
            loglub[p] = 0.0
            strain_scale[p] = 1.0
            continue
        active[p] = True
        lc, llc = lub_coefficients(h, ai, aj, delta_lub)
        lub[p] = lc
        loglub[p] = llc
        c = consts[species[i], species[j]]
        n_p = nvec[p]
        _scatter_pair(n_p, lc, llc, c, diag_ptr[i], diag_ptr[j], pair_ptr[p], data)
        pair_strain_forcing(n_p, lc, llc, c, frc)
        sc = contact_strain_scale(h, ai, aj) if at_separation else 1.0
        strain_scale[p] = sc
        if sc != 1.0:
            for k in range(12):
                frc[k] *= sc
        for k in range(6):
            b_strain[6 * i + k] += frc[k]
            b_strain[6 * j + k] += frc[6 + k]


@njit(cache=True)
def _scatter_pair(n, lub, loglub, c, dpi, dpj, ppp, data):
    """Add the pair's resistance (the blocks of ``pair_blocks``) into the upper CSR values.

    Same entries as :func:`~susp_cli.sim.lubrication.pair_blocks`, written
    straight into the pattern (the tests compare both).
    """
    (xa11, xa12, xa22, ya11, ya12, ya22, yb11, yb12, yb21, yb22,
     yc11, yc12, yc22) = resistance_scalars(c, lub, loglub)
    for a in range(3):
        for b in range(3):
            nn = n[a] * n[b]
            tp = (1.0 if a == b else 0.0) - nn
            ex_ab = _eps_n(a, b, n)
            ex_ba = -ex_ab
            if b >= a:
                data[dpi[a] + b - a] += xa11 * nn + ya11 * tp
                data[dpj[a] + b - a] += xa22 * nn + ya22 * tp
                data[dpi[3 + a] + b - a] += yc11 * tp
                data[dpj[3 + a] + b - a] += yc22 * tp
            # force <- own rotation: (B_11)^T, (B_22)^T
            data[dpi[a] + 3 + b - a] += yb11 * ex_ba
            data[dpj[a] + 3 + b - a] += yb22 * ex_ba
            # rows of i, columns of j
            data[ppp[a] + b] = xa12 * nn + ya12 * tp
            data[ppp[a] + 3 + b] = yb21 * ex_ba        # F_i <- w_j = (B_21)^T
            data[ppp[3 + a] + b] = yb12 * ex_ab        # T_i <- u_j = B_12
            data[ppp[3 + a] + 3 + b] = yc12 * tp


@njit(cache=True)
def upper_matvec(indptr, indices, data, x, y):
    """y = A x for a symmetric A stored as its upper triangle (CSR)."""
    nrow = indptr.shape[0] - 1
    y[:] = 0.0
    for r in range(nrow):
        acc = 0.0
        xr = x[r]
        for k in range(indptr[r], indptr[r + 1]):
            c = indices[k]
            v = data[k]
            acc += v * x[c]
            if c != r:
                y[c] += v * xr
        y[r] += acc


def lubricated_pairs_dense(pos, radius, L, offset, lub_max_gap, delta_lub):
    """Brute-force list of lubricated pairs and their 12x12 blocks (tests, benchmarks)."""
    from susp_cli.sim.neighbors import neighbor_pairs

    pi, pj = neighbor_pairs(pos, radius, L, offset, lub_max_gap, 0.0)
    sizes, species = np.unique(radius, return_inverse=True)
    species = species.astype(np.int64)
    tab = constants_table(*sizes)
    m = len(pi)
    nvec = np.empty((m, 3))
    dist = np.empty(m)
    gap = np.empty(m)
    img = np.empty(m, np.int64)
    pair_geometry(pos, radius, L, offset, pi, pj, nvec, dist, gap, img)
    keep = []
    blocks = []
    blk = np.empty((12, 12))
    for p in range(m):
        ai, aj = radius[pi[p]], radius[pj[p]]
        if gap[p] >= lub_max_gap * lub_length(ai, aj):
            continue
        lc, llc = lub_coefficients(gap[p], ai, aj, delta_lub)
        pair_blocks(nvec[p], lc, llc, tab[species[pi[p]], species[pj[p]]], blk)
        keep.append(p)
        blocks.append(blk.copy())
    keep = np.asarray(keep, dtype=np.int64)
    return pi[keep], pj[keep], np.asarray(blocks).reshape(-1, 12, 12)


def resistance_matrix_csr(pos, radius, L, offset, lub_max_gap=0.5, lub_regularization=1e-3):
    """Full symmetric 6N x 6N resistance matrix (Stokes drag + lubrication) as scipy CSR.

    A convenience for tests and solver benchmarks (the engine fills the same
    values into a reused pattern).  Units: 6 pi eta0 (drag of a sphere = a).
    """
    import scipy.sparse as sp

    pi, pj, blocks = lubricated_pairs_dense(np.asarray(pos, float), np.asarray(radius, float),
                                            float(L), float(offset), float(lub_max_gap),
                                            float(lub_regularization))
    n = len(radius)
    rows, cols, vals = [], [], []
    d = drag_diagonal(np.asarray(radius, float))
    rows.append(np.arange(6 * n))
    cols.append(np.arange(6 * n))
    vals.append(d)
    idx6 = np.arange(6)
    for p in range(len(pi)):
        ids = np.concatenate([6 * pi[p] + idx6, 6 * pj[p] + idx6])
        rr, cc = np.meshgrid(ids, ids, indexing="ij")
        rows.append(rr.ravel())
        cols.append(cc.ravel())
        vals.append(blocks[p].ravel())
    m = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(6 * n, 6 * n))
    return m.tocsr()
