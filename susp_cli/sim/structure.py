"""Order in a configuration: Steinhardt bond-orientational order (Q_6) and the
share of crystal-like particles.

Why: monodisperse spheres (the pure ends alpha = 0 and 1) can order under
shear above phi ~ 0.55, into sliding layers or crystallites, and an ordered
suspension flows more easily than a disordered one at the same phi.  A jamming
point fitted through ordered states is then not the disordered suspension's
(the reason simulations of "monodisperse" suspensions usually take a slight
bidispersity).  These measures tell whether a run's configuration stayed
disordered; docs/validation_numbers.py applies them to the final
configurations stored in the job files.

* Bonds: pairs closer than ``cutoff * (a_i + a_j)`` (default 1.4 contact
  distances, the first minimum of g(r) of dense sphere packings), minimum
  image under Lees-Edwards (:func:`susp_cli.sim.box.displacement`).
* ``q_global``: Q_l = sqrt(4 pi/(2l+1) sum_m |<Y_lm(r_ij)>|^2), the average
  over all bonds (Steinhardt, Nelson & Ronchetti 1983).  Perfect FCC 0.575,
  HCP 0.485, BCC 0.511 (l = 6; with 12 nearest neighbours for the close
  packings); a disordered configuration ~ 1/sqrt(bonds), ~0.02-0.05 here.
* ``crystal_fraction``: particles with at least ``min_connections``
  bonds whose normalised q_6m vectors agree, Re(q_i . q_j*) > ``dot_threshold``
  (ten Wolde, Ruiz-Montero & Frenkel 1996; 0.7 and 8, as used for hard
  spheres by Auer & Frenkel 2004).  A few percent in a disordered packing,
  about 1 in a crystal.

* ``layering``: shear also stacks spheres in layers normal to the gradient
  direction y (sliding layers), which need not show in Q_6 or the crystal
  share.  The layer order of a set of centres is
  max_m |<exp(2 pi i m y_j / L)>|^2 over the harmonics m of the box with a
  spacing L/m above ``min_spacing``: 1 for planes spaced L/m, about ln(M)/n
  for n random centres and M harmonics.  Taken along the vorticity z as
  well, it tells shear-induced layers (y only) from chance (both alike).

Lengths in a_S (any unit, the same for positions, radii and box).  Spherical
harmonics from SciPy (``scipy.special.sph_harm_y``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from susp_cli.sim.box import displacement
from susp_cli.sim.neighbors import neighbor_pairs


class BondOrder(NamedTuple):
    """Bond-orientational order of one configuration."""

    q_global: float          # Q_l averaged over all bonds [1]
    crystal_fraction: float  # share of crystal-like particles [1]
    bonds_per_particle: float  # mean number of bonds of a particle [1]


@njit(cache=True)
def _pair_vectors(pos, pi, pj, L, offset):
    """Minimum-image vectors r_j - r_i of the pairs (pi, pj) [a_S], shape (n_pairs, 3)."""
    out = np.empty((pi.shape[0], 3))
    for k in range(pi.shape[0]):
        i, j = pi[k], pj[k]
        dx, dy, dz, _ = displacement(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], L, offset)
        out[k, 0] = dx
        out[k, 1] = dy
        out[k, 2] = dz
    return out


def bond_order(pos, radius, box_length: float, le_offset: float = 0.0, *, l: int = 6,
               cutoff: float = 1.4, dot_threshold: float = 0.7, min_connections: int = 8) -> BondOrder:
    """Steinhardt Q_l and the crystal-like share of a configuration (module docstring).

    ``pos`` (N, 3) and ``radius`` (N,) [a_S], ``box_length`` [a_S] (cubic,
    periodic), ``le_offset`` the Lees-Edwards x shift of the +y image [a_S];
    ``cutoff`` [1] > 1 in contact distances a_i + a_j; ``l`` an even order
    >= 2 (bonds are then the same read from either end).
    """
    from scipy.special import sph_harm_y

    pos = np.ascontiguousarray(pos, dtype=float)
    radius = np.ascontiguousarray(radius, dtype=float)
    n = pos.shape[0]
    if pos.ndim != 2 or pos.shape[1] != 3 or radius.shape != (n,) or n < 2:
        raise ValueError("bond_order: pos must be (N, 3) and radius (N,), N >= 2")
    if not cutoff > 1.0 or l < 2 or l % 2:
        raise ValueError("bond_order: cutoff must be > 1 and l an even integer >= 2")
    # candidates from the neighbour list: its range a_i + a_j + gap * lub_length reaches
    # cutoff (a_i + a_j) for every pair when gap >= (cutoff - 1)(a_i + a_j)/min(a_i, a_j)
    gap = (cutoff - 1.0) * (1.0 + radius.max() / radius.min())
    pi, pj = neighbor_pairs(pos, radius, float(box_length), float(le_offset), gap, 0.0)
    vec = _pair_vectors(pos, pi, pj, float(box_length), float(le_offset))
    r = np.sqrt((vec * vec).sum(axis=1))
    keep = r < cutoff * (radius[pi] + radius[pj])
    pi, pj, vec, r = pi[keep], pj[keep], vec[keep], r[keep]
    if pi.size == 0:
        return BondOrder(float("nan"), 0.0, 0.0)
    polar = np.arccos(np.clip(vec[:, 2] / r, -1.0, 1.0))
    azimuth = np.arctan2(vec[:, 1], vec[:, 0])
    m = np.arange(-l, l + 1)
    ylm = sph_harm_y(l, m[None, :], polar[:, None], azimuth[:, None])  # (bonds, 2l+1)
    norm = 4.0 * np.pi / (2 * l + 1)
    q_global = float(np.sqrt(norm * np.sum(np.abs(ylm.mean(axis=0)) ** 2)))
    # per particle: the mean over its bonds (even l: a bond reads the same from both ends)
    q_i = np.zeros((n, 2 * l + 1), dtype=complex)
    nb = np.zeros(n)
    np.add.at(q_i, pi, ylm)
    np.add.at(q_i, pj, ylm)
    np.add.at(nb, pi, 1.0)
    np.add.at(nb, pj, 1.0)
    size = np.sqrt((np.abs(q_i) ** 2).sum(axis=1))
    unit = np.where(size[:, None] > 0, q_i / np.where(size > 0, size, 1.0)[:, None], 0.0)
    agree = np.real((unit[pi] * np.conj(unit[pj])).sum(axis=1)) > dot_threshold
    links = np.zeros(n)
    np.add.at(links, pi[agree], 1.0)
    np.add.at(links, pj[agree], 1.0)
    return BondOrder(q_global, float(np.mean(links >= min_connections)), float(nb.mean()))


class Layering(NamedTuple):
    """Layer order of a set of centres along one axis."""

    order: float    # max_m |<exp(2 pi i m x_j / L)>|^2 [1]: 1 for planes, ~ln(M)/n at random
    spacing: float  # L/m of the harmonic that gives it [a_S]


def layering(pos, box_length: float, axis: int = 1, *, min_spacing: float) -> Layering:
    """Layer order of the centres ``pos`` (n, 3) [a_S] along ``axis`` (1: the
    gradient direction y, 2: the vorticity z) in a periodic box of side
    ``box_length`` [a_S], over the harmonics m = 1 .. L/``min_spacing``
    [a_S] (module docstring).  Shifts along any axis and the Lees-Edwards
    offset (an x shift) leave it unchanged.
    """
    pos = np.asarray(pos, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 3 or pos.shape[0] < 1:
        raise ValueError("layering: pos must be (n, 3) with n >= 1")
    if not (0 < min_spacing <= box_length):
        raise ValueError("layering: min_spacing must be in (0, box_length]")
    m = np.arange(1, int(box_length / min_spacing) + 1)
    phase = np.exp(2j * np.pi * np.outer(m, pos[:, axis]) / box_length)  # (M, n)
    power = np.abs(phase.mean(axis=1)) ** 2
    best = int(np.argmax(power))
    return Layering(float(power[best]), float(box_length / m[best]))


def species_layering(pos, radius, select, box_length: float, axis: int = 1) -> Layering:
    """:func:`layering` of the centres ``pos[select]`` (one species), over spacings
    down to that species' radius [a_S]: the measure every susp output uses (the
    job files' ``layer_order_*``, docs/validation_numbers.py)."""
    pos = np.asarray(pos, dtype=float)
    select = np.asarray(select, dtype=bool)
    return layering(pos[select], box_length, axis, min_spacing=float(np.asarray(radius, dtype=float)[select].min()))
