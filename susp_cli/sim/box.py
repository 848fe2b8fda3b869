"""Cubic periodic box with Lees-Edwards images in the gradient direction.

Conventions (docs/physics.md, "System"): x = flow, y = gradient, z = vorticity; the box is
[0, L)^3 with L in units of a_S.  The periodic image of the box at +L in y
is shifted by +offset in x, with ``offset = (strain * L) mod L`` in [0, L):
the image box at +L moves with velocity ``+shear_rate * L * e_x`` relative
to the primary box, so its x shift grows as ``strain * L``.

An image of particle j ``m`` boxes up in y (m in {-1, 0, 1} for the nearest
ones) sits at ``x_j + m * (offset, L, 0) + (k L, 0, l L)`` and moves with
``u_j + m * shear_rate * L * e_x``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def le_offset(strain: float, L: float) -> float:
    """Lees-Edwards x shift of the +y image box, ``(strain * L) mod L``, in [0, L) [a_S]."""
    off = (strain * L) % L
    # % of a tiny negative number can round to L itself; keep the half-open range
    if off >= L or off < 0.0:
        off = 0.0
    return off


@njit(cache=True)
def _wrap1(x: float, L: float) -> float:
    """x mod L in [0, L), robust to the rounding that can give exactly L or -0."""
    x = x - L * math.floor(x / L)
    if x < 0.0:
        x += L
    if x >= L:
        x -= L
    if x < 0.0 or x >= L:
        x = 0.0
    return x


@njit(cache=True)
def _image_x(dx: float, L: float) -> float:
    """Nearest periodic image of a separation, in [-L/2, L/2]."""
    return dx - L * math.floor(dx / L + 0.5)


@njit(cache=True)
def displacement(xi, yi, zi, xj, yj, zj, L, offset):
    """:func:`pair_displacement` on scalar coordinates (for hot loops: no array views).

    Returns ``(dx, dy, dz, m)``, see :func:`pair_displacement`.
    """
    ddy = yj - yi
    m = -int(math.floor(ddy / L + 0.5))
    dy = ddy + m * L
    dx = _image_x(xj - xi + m * offset, L)
    dz = _image_x(zj - zi, L)
    r2 = dx * dx + dy * dy + dz * dz
    if r2 >= 0.25 * L * L:
        # rare: a far pair in a small box; the nearest y image need not be the
        # nearest image, so also try the other ones within one box
        m0 = m
        for mm in range(m0 - 1, m0 + 2):
            if mm == m0 or mm < -1 or mm > 1:
                continue
            dy2 = ddy + mm * L
            dx2 = _image_x(xj - xi + mm * offset, L)
            s2 = dx2 * dx2 + dy2 * dy2 + dz * dz
            if s2 < r2:
                r2 = s2
                dx = dx2
                dy = dy2
                m = mm
    return dx, dy, dz, m


@njit(cache=True)
def pair_displacement(pos_i, pos_j, L, offset):
    """Minimum-image separation ``r_ij = x_j - x_i`` under Lees-Edwards [a_S].

    Returns ``(dx, dy, dz, m)``: the components of the vector from i to the
    nearest image of j, and the integer m in {-1, 0, 1} giving how many boxes
    in +y that image is from the box: the image sits at
    ``x_j + m * (offset, L, 0)`` (plus whole boxes in x and z) and moves with
    ``u_j + m * shear_rate * L * e_x``.

    The y image is chosen first (nearest in y), then x and z nearest image.
    That is the true minimum over all Lees-Edwards images whenever the result
    is shorter than L/2 (any other m has |dy| >= L/2).  Beyond L/2, where the
    y-first choice can miss a closer image, the other y images are also
    tried, so the result is always the exact minimum.  Positions need not be
    wrapped, as long as their y lie within one box of each other.
    """
    return displacement(pos_i[0], pos_i[1], pos_i[2], pos_j[0], pos_j[1], pos_j[2], L, offset)


@njit(cache=True)
def wrap_positions(pos, L, offset):
    """Put every particle back into [0, L)^3, in place, respecting Lees-Edwards.

    A particle that left through +y re-enters at the bottom as the image of
    itself from the box below: ``y -= L`` and ``x -= offset`` (and the
    reverse through -y); then x and z are wrapped periodically.  Positions
    more than one box away in y are brought back one box at a time.
    """
    n = pos.shape[0]
    for i in range(n):
        x = pos[i, 0]
        y = pos[i, 1]
        # ny boxes up, the point is the image of the point ny boxes lower,
        # which sits ny*offset further left in x
        ny = math.floor(y / L)
        y -= ny * L
        x -= ny * offset
        # rounding can leave y at L or just below 0
        if y >= L:
            y -= L
            x -= offset
        elif y < 0.0:
            y += L
            x += offset
            if y >= L:  # it was -0.0 or within rounding of 0: it is at 0
                y = 0.0
                x -= offset
        pos[i, 0] = _wrap1(x, L)
        pos[i, 1] = y
        pos[i, 2] = _wrap1(pos[i, 2], L)


def volume_fraction(radius, L: float) -> float:
    """Solids volume fraction ``sum(4/3 pi a^3) / L^3`` [1] of spheres of radii ``radius`` [a_S]."""
    radius = np.asarray(radius, dtype=np.float64)
    return float(np.sum(4.0 / 3.0 * np.pi * radius ** 3) / L ** 3)
