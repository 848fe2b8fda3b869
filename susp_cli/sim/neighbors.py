"""Neighbour search in the Lees-Edwards box, O(N) up to size ratio 12 and beyond.

A pair (i, j) is a neighbour when the minimum-image centre distance is
``r < a_i + a_j + gap_factor * lub_length(a_i, a_j) + skin`` [a_S].

Scheme (docs/physics.md, "Neighbour search"): particles are split into radius
classes (factor-2 bins above the smallest radius present; a bidisperse
system has one class per species when delta >= 2).  Each class has its own
cell grid, with cells half as wide as the class's own pair range (wider
when the class is sparse, so a grid never has more cells than particles).  A
pair is found once, from the larger particle's side: a particle searches
the grids of its own class (keeping j > i) and of the smaller classes,
over the cells its own range reaches.  So small particles search a
short stencil of small cells, and a large particle searches a wide
stencil of small cells plus a short one of large cells: the cost per
particle does not grow with N, and cells never have to be as big as the
largest pair range.

The stencil is built from the particle's own coordinate (not its cell):
rows ``floor((y - rc)/s) .. floor((y + rc)/s)``; a row past the top (or
bottom) of the box is the image box at +L (-L), whose x cells are shifted
by the Lees-Edwards offset, so for those rows the x range is
``floor((x - rc -/+ offset)/s) .. floor((x + rc -/+ offset)/s)``.  Taking
the range from the exact offset gives the extra x cell that a non-integer
offset needs.  When the range would wrap onto itself (pair range close to
L/2), the class is scanned in full instead, so no pair is counted twice.
Every candidate is then tested with the exact minimum-image distance of
:func:`susp_cli.sim.box.pair_displacement`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .box import displacement, pair_displacement, wrap_positions

# Cell size relative to a class's own pair range.  1.0 gives the classic
# 27-cell stencil for same-class pairs; half-size cells test fewer candidates
# (the z cells of a row are scanned as one run, so more cells cost little).
_CELL_FACTOR = 0.5
# Slack added to stencil ranges, relative to L: covers the rounding of
# cell indices and of image coordinates (positions are O(L), errors O(eps L)).
_STENCIL_SLACK = 1e-10


@njit(cache=True)
def lub_length(a_i, a_j):
    """Length that scales the lubrication cut-off gap of a pair [a_S].

    ``(a_i + a_j)/2`` when ``0.5 < a_i/a_j < 2``, else ``min(a_i, a_j)``
    (LF_DEM's rule; docs/physics.md, "Resistance").  Written in terms of (larger, smaller) so
    it is exactly symmetric in its arguments.
    """
    big = max(a_i, a_j)
    small = min(a_i, a_j)
    if big < 2.0 * small:
        return 0.5 * (a_i + a_j)
    return small


@njit(cache=True)
def pair_cutoff(a_i, a_j, gap_factor, skin):
    """Neighbour range of a pair, ``a_i + a_j + gap_factor * lub_length + skin`` [a_S]."""
    return a_i + a_j + gap_factor * lub_length(a_i, a_j) + skin


@njit(cache=True)
def _range_bound(a_i, lo, hi, gap_factor, skin):
    """Largest pair range of a particle of radius a_i with any radius in [lo, hi].

    ``pair_cutoff(a_i, b)`` grows with b except for a drop at b = 2 a_i
    (where lub_length switches from the mean to the smaller radius), so the
    supremum is the value at hi, or the limit just below 2 a_i if that lies
    in the interval.
    """
    best = pair_cutoff(a_i, hi, gap_factor, skin)
    if lo < 2.0 * a_i and 2.0 * a_i <= hi:
        best = max(best, 3.0 * a_i + 1.5 * gap_factor * a_i + skin)
    return best


@njit(cache=True)
def _within(xi, yi, zi, ai, xj, yj, zj, aj, L, offset, gap_factor, skin):
    """Is the minimum-image distance of the pair below its neighbour range?"""
    dx, dy, dz, m = displacement(xi, yi, zi, xj, yj, zj, L, offset)
    rc = pair_cutoff(ai, aj, gap_factor, skin)
    return dx * dx + dy * dy + dz * dz < rc * rc


@njit(cache=True)
def _grow(buf, size):
    new = np.empty(2 * buf.shape[0] + 16, dtype=buf.dtype)
    new[:size] = buf[:size]
    return new


@njit(cache=True)
def _cell_1d(x, s, n):
    c = int(math.floor(x / s))
    if c < 0:
        c = 0
    elif c >= n:
        c = n - 1
    return c


@njit(cache=True)
def _sort_pairs(lo, hi, size, n):
    """Sort (lo, hi) pairs by (lo, hi): counting sort on lo, then each row's hi."""
    start = np.zeros(n + 1, dtype=np.int64)
    for k in range(size):
        start[lo[k] + 1] += 1
    for i in range(n):
        start[i + 1] += start[i]
    fill = start[:-1].copy()
    pi = np.empty(size, dtype=np.int64)
    pj = np.empty(size, dtype=np.int64)
    for k in range(size):
        i = lo[k]
        pj[fill[i]] = hi[k]
        fill[i] += 1
    for i in range(n):
        b = start[i]
        e = start[i + 1]
        for k in range(b, e):
            pi[k] = i
        if e - b > 32:
            pj[b:e] = np.sort(pj[b:e])
        else:  # short rows: insertion sort, no allocation
            for k in range(b + 1, e):
                v = pj[k]
                q = k - 1
                while q >= b and pj[q] > v:
                    pj[q + 1] = pj[q]
                    q -= 1
                pj[q + 1] = v
    return pi, pj


@njit(cache=True)
def neighbor_pairs(pos, radius, L, offset, gap_factor, skin):
    """All pairs i < j within range, sorted by (i, j), via per-class cell lists.

    ``pos`` (N, 3) [a_S] (wrapped into the box internally, so any LE image
    of a particle will do), ``radius`` (N,) [a_S], ``offset`` the
    Lees-Edwards x shift of the +y image [a_S], ``gap_factor`` [1] and
    ``skin`` [a_S] >= 0.  A pair is listed when the minimum-image centre
    distance is below :func:`pair_cutoff`.  Returns ``(pi, pj)`` int64
    arrays of equal length.
    """
    n = pos.shape[0]
    if gap_factor < 0.0 or skin < 0.0:
        raise ValueError("neighbor_pairs: gap_factor and skin must be >= 0")
    if n < 2:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    amin = radius.min()
    if not amin > 0.0:
        raise ValueError("neighbor_pairs: radii must be > 0")
    # the cells need positions in the box; wrapping changes no pair distance
    pos = pos.copy()
    wrap_positions(pos, L, offset)

    # --- radius classes (factor-2 bins) -------------------------------------
    cls = np.empty(n, dtype=np.int64)
    ncls = 1
    for i in range(n):
        c = int(math.floor(math.log2(radius[i] / amin)))
        if c < 0:
            c = 0
        cls[i] = c
        if c + 1 > ncls:
            ncls = c + 1
    ccount = np.zeros(ncls, dtype=np.int64)
    clo = np.full(ncls, np.inf)
    chi = np.zeros(ncls)
    for i in range(n):
        c = cls[i]
        ccount[c] += 1
        clo[c] = min(clo[c], radius[i])
        chi[c] = max(chi[c], radius[i])

    # --- one cell grid per class --------------------------------------------
    V = L * L * L
    ncell = np.zeros(ncls, dtype=np.int64)     # cells per side
    csize = np.zeros(ncls)                      # cell side
    cbase = np.zeros(ncls + 1, dtype=np.int64)  # first cell of each grid
    for c in range(ncls):
        if ccount[c] == 0:
            ncell[c] = 0
        else:
            target = max(_CELL_FACTOR * pair_cutoff(chi[c], chi[c], gap_factor, skin),
                         (V / ccount[c]) ** (1.0 / 3.0))
            k = int(math.floor(L / target))
            ncell[c] = max(1, k)
            csize[c] = L / ncell[c]
        cbase[c + 1] = cbase[c] + ncell[c] ** 3
    ntot = cbase[ncls]

    # counting sort of particles by (class, cell); sorted copies of the
    # coordinates keep the candidate loop on contiguous memory
    key = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cls[i]
        nc = ncell[c]
        s = csize[c]
        ix = _cell_1d(pos[i, 0], s, nc)
        iy = _cell_1d(pos[i, 1], s, nc)
        iz = _cell_1d(pos[i, 2], s, nc)
        key[i] = cbase[c] + (ix * nc + iy) * nc + iz
    cstart = np.zeros(ntot + 1, dtype=np.int64)
    for i in range(n):
        cstart[key[i] + 1] += 1
    for k in range(ntot):
        cstart[k + 1] += cstart[k]
    fill = cstart[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    sx = np.empty(n)
    sy = np.empty(n)
    sz = np.empty(n)
    sr = np.empty(n)
    for i in range(n):  # in index order, so each cell lists its particles ascending
        k = fill[key[i]]
        order[k] = i
        sx[k] = pos[i, 0]
        sy[k] = pos[i, 1]
        sz[k] = pos[i, 2]
        sr[k] = radius[i]
        fill[key[i]] += 1

    # --- search -------------------------------------------------------------
    size = 0
    lo_buf = np.empty(16 * n + 64, dtype=np.int64)
    hi_buf = np.empty(16 * n + 64, dtype=np.int64)
    slack = _STENCIL_SLACK * L
    for i in range(n):
        p = cls[i]
        ai = radius[i]
        xi = pos[i, 0]
        yi = pos[i, 1]
        zi = pos[i, 2]
        for q in range(p + 1):
            if ccount[q] == 0:
                continue
            same = q == p
            rc = _range_bound(ai, clo[q], chi[q], gap_factor, skin) + slack
            nc = ncell[q]
            s = csize[q]
            base = cbase[q]
            if int(math.floor(2.0 * rc / s)) + 2 > nc:
                # the range wraps around the box: scan the whole class once
                for k in range(cstart[base], cstart[base + nc * nc * nc]):
                    j = order[k]
                    if same and j <= i:
                        continue
                    if _within(xi, yi, zi, ai, sx[k], sy[k], sz[k], sr[k], L, offset, gap_factor, skin):
                        if size == lo_buf.shape[0]:
                            lo_buf = _grow(lo_buf, size)
                            hi_buf = _grow(hi_buf, size)
                        lo_buf[size] = min(i, j)
                        hi_buf[size] = max(i, j)
                        size += 1
                continue
            ylo = int(math.floor((yi - rc) / s))
            yhi = int(math.floor((yi + rc) / s))
            zlo = int(math.floor((zi - rc) / s))
            zcnt = int(math.floor((zi + rc) / s)) - zlo + 1
            czlo = zlo % nc
            for ry in range(ylo, yhi + 1):
                # rows past the box are the image boxes at +-L, shifted by +-offset in x
                if ry < 0:
                    cy = ry + nc
                    sh = -offset
                elif ry >= nc:
                    cy = ry - nc
                    sh = offset
                else:
                    cy = ry
                    sh = 0.0
                xlo = int(math.floor((xi - rc - sh) / s))
                xhi = int(math.floor((xi + rc - sh) / s))
                for rx in range(xlo, xhi + 1):
                    rowbase = base + ((rx % nc) * nc + cy) * nc
                    # the z cells of a row are contiguous in the sorted arrays:
                    # one run, or two when the range wraps through z = 0
                    for run in range(2):
                        if run == 0:
                            za = czlo
                            zb = min(czlo + zcnt, nc)
                        else:
                            if czlo + zcnt <= nc:
                                break
                            za = 0
                            zb = czlo + zcnt - nc
                        for k in range(cstart[rowbase + za], cstart[rowbase + zb]):
                            j = order[k]
                            if same and j <= i:
                                continue
                            if _within(xi, yi, zi, ai, sx[k], sy[k], sz[k], sr[k], L, offset,
                                       gap_factor, skin):
                                if size == lo_buf.shape[0]:
                                    lo_buf = _grow(lo_buf, size)
                                    hi_buf = _grow(hi_buf, size)
                                lo_buf[size] = min(i, j)
                                hi_buf[size] = max(i, j)
                                size += 1
    return _sort_pairs(lo_buf, hi_buf, size, n)


@njit(cache=True)
def neighbor_pairs_bruteforce(pos, radius, L, offset, gap_factor, skin):
    """Reference for :func:`neighbor_pairs`: O(N^2), explicit minimum over images.

    For every pair the distance is minimised over the Lees-Edwards images
    ``x_j + m (offset, L, 0) + (k L, 0, l L)``, m, l in {-1, 0, 1} and
    k in {-2, ..., 2} (the offset shift can take the x separation past L),
    of the positions wrapped into the box.
    """
    n = pos.shape[0]
    pos = pos.copy()
    wrap_positions(pos, L, offset)
    size = 0
    pi = np.empty(16 * n + 64, dtype=np.int64)
    pj = np.empty(16 * n + 64, dtype=np.int64)
    for i in range(n):
        for j in range(i + 1, n):
            best = np.inf
            for m in range(-1, 2):
                ddy = pos[j, 1] + m * L - pos[i, 1]
                for k in range(-2, 3):
                    ddx = pos[j, 0] + m * offset + k * L - pos[i, 0]
                    for l in range(-1, 2):
                        ddz = pos[j, 2] + l * L - pos[i, 2]
                        r2 = ddx * ddx + ddy * ddy + ddz * ddz
                        if r2 < best:
                            best = r2
            rc = pair_cutoff(radius[i], radius[j], gap_factor, skin)
            if best < rc * rc:
                if size == pi.shape[0]:
                    pi = _grow(pi, size)
                    pj = _grow(pj, size)
                pi[size] = i
                pj[size] = j
                size += 1
    return pi[:size].copy(), pj[:size].copy()


@njit(cache=True)
def needs_rebuild(pos, pos_at_build, L, offset, offset_at_build, skin):
    """True when a list built at ``pos_at_build`` with ``skin`` may miss a pair now.

    Why it is safe: the list holds every pair closer than ``rc + skin`` at
    build time (rc the pair's range without skin).  Since then particle i
    has moved by ``u_i``, measured as the minimum-image separation of its
    old and new positions under the current offset (so wrapping through any
    face, with the Lees-Edwards x shift on crossing y, is not motion), and
    the offset has changed by ``d``, taken modulo L the short way
    (|d| <= L/2: the image lattice only depends on the offset modulo L).
    The vector from i to the image of j m boxes up changes by
    ``u_j - u_i + m d e_x``, with |m| <= 1 for any image within range
    (assuming rc + skin < L/2, the minimum-image regime).  So no distance
    shrank by more than ``u_1 + u_2 + |d|``, u_1 and u_2 the two largest
    displacements, and a pair not listed (at >= rc + skin) is still at
    >= rc while ``u_1 + u_2 + |d| <= skin``.  Rebuild when that sum exceeds
    the skin.  This rebuilds less often than "some particle moved more than
    skin/2", and is as safe.  All lengths in a_S.
    """
    n = pos.shape[0]
    d1 = 0.0
    d2 = 0.0
    for i in range(n):
        dx, dy, dz, m = pair_displacement(pos_at_build[i], pos[i], L, offset)
        d = dx * dx + dy * dy + dz * dz
        if d > d1:
            d2 = d1
            d1 = d
        elif d > d2:
            d2 = d
    doff = offset - offset_at_build
    doff -= L * math.floor(doff / L + 0.5)
    return math.sqrt(d1) + math.sqrt(d2) + abs(doff) > skin


@njit(cache=True)
def needs_rebuild_sheared(na_disp, dstrain, rc_max, skin):
    """Rebuild test that follows the shear: True when the list may miss a pair.

    ``na_disp`` (N, 3) is each particle's NON-AFFINE displacement since the
    build (velocities relative to the imposed flow, integrated), ``dstrain``
    the strain since the build, ``rc_max`` the largest pair range without
    skin [a_S].  Why it is safe: the separation of i and (any image of) j
    changes by ``(na_j - na_i) + dstrain * dy e_x``, dy their gradient-
    direction separation along the way (the Lees-Edwards images move with
    the flow, so this holds across the y boundary).  A pair that ends inside
    rc has |dy| <= rc + 2 u_1 throughout, so no such distance shrank by more
    than ``u_1 + u_2 + |dstrain| (rc_max + 2 u_1)`` (u_1 >= u_2 the two
    largest non-affine displacements); an unlisted pair (>= rc + skin at the
    build) is still outside rc while that is <= skin.  Unlike
    :func:`needs_rebuild`, the affine motion of the whole box (up to
    L x strain) does not count, only that of pairs within range: about
    L/rc_max times fewer rebuilds.
    """
    d1 = 0.0
    d2 = 0.0
    for i in range(na_disp.shape[0]):
        d = na_disp[i, 0] ** 2 + na_disp[i, 1] ** 2 + na_disp[i, 2] ** 2
        if d > d1:
            d2 = d1
            d1 = d
        elif d > d2:
            d2 = d
    u1 = math.sqrt(d1)
    u2 = math.sqrt(d2)
    return u1 + u2 + abs(dstrain) * (rc_max + 2.0 * u1) > skin
