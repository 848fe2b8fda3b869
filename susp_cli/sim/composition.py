"""Composition and box size of a bidisperse sample: how many small and large
spheres N particles make at (delta, alpha), the cubic box side at phi, and
whether that box is wide enough for the engine.

Pure Python and math only, so that a run spec can be validated (every grid
point's box checked) without importing numba.  Lengths in a_S.
"""

from __future__ import annotations

import math


def box_side(n_particles: int, alpha: float, delta: float, phi: float) -> float:
    """Side L [a_S] of the cubic box holding N particles of the mixture at phi."""
    n_small, n_large, _ = species_counts(n_particles, alpha, delta)
    vol = 4.0 / 3.0 * math.pi * (n_small + n_large * float(delta) ** 3)
    return (vol / phi) ** (1.0 / 3.0)


def min_particles_for_box(alpha: float, delta: float, phi: float, radii_per_half_box: float = 2.0) -> int:
    """Smallest N whose box is large enough for the largest spheres present:
    ``radii_per_half_box * a_max < L / 2`` (2: contacts of the largest pair,
    reach 2 a_max, never see two images of a particle, the engine's rule)."""
    a_max = 1.0 if alpha == 1.0 else float(delta)

    def ok(n: int) -> bool:
        return radii_per_half_box * a_max < 0.5 * box_side(n, alpha, delta, phi)

    hi = 2
    while not ok(hi):
        hi *= 2
    lo = max(1, hi // 2)
    while lo < hi:  # L grows with N (up to the rounding of the species counts)
        mid = (lo + hi) // 2
        if ok(mid):
            hi = mid
        else:
            lo = mid + 1
    return lo


def min_particles_for_large(n_large: int, alpha: float, delta: float) -> int:
    """Smallest N whose mixture at (delta, alpha) holds at least ``n_large``
    large spheres (with the rounding of :func:`species_counts`).  At alpha = 1
    there are none whatever N: returns 1."""
    k = int(n_large)
    if k <= 0 or alpha == 1.0:
        return 1
    if alpha == 0.0:
        return k
    ratio = alpha / (1.0 - alpha) * float(delta) ** 3  # N_S / N_L
    n = max(2, int(math.ceil(k * (1.0 + ratio))) - 2)
    while species_counts(n, alpha, delta)[1] < k:  # the rounding may ask for a particle or two more
        n += 1
    while n > 2 and species_counts(n - 1, alpha, delta)[1] >= k:
        n -= 1
    return n


def box_too_small(n_particles: int, alpha: float, delta: float, phi: float) -> str | None:
    """Why N particles of this mixture make a box too small for the engine, or None.

    The rule (the engine refuses such a box): contacts of the largest pair,
    which reach 2 a_max, must stay below L/2, so that no particle ever sees
    two images of another.  Checked from the parameters alone, so that a spec
    is refused before any job runs.
    """
    n_small, n_large, _ = species_counts(n_particles, alpha, delta)
    a_max = float(delta) if n_large > 0 else 1.0
    L = box_side(n_particles, alpha, delta, phi)
    if 2.0 * a_max < 0.5 * L:
        return None
    return (f"box too small: L = {L:.3g} a_S but contacts of the largest particles reach {2 * a_max:.3g} a_S "
            f"(must be < L/2): n_particles = {n_particles} is too few at delta = {delta:g}, alpha = {alpha:g}, "
            f"phi = {phi:g}; use n_particles >= {min_particles_for_box(alpha, delta, phi)}")


def species_counts(n_particles: int, alpha: float, delta: float) -> tuple[int, int, float]:
    """Numbers of small and large particles for N, alpha, delta.

    ``N_S / N_L = alpha / (1 - alpha) * delta^3`` rounded with N kept; alpha = 0
    gives only large particles and alpha = 1 only small ones; for
    0 < alpha < 1 both species get at least one particle.  Returns
    ``(n_small, n_large, alpha_realized)`` with the realised small-particle
    volume fraction of the solids ``N_S / (N_S + N_L delta^3)`` [1].
    """
    n = int(n_particles)
    if n != n_particles or n < 1:
        raise ValueError(f"n_particles = {n_particles}: must be an integer >= 1")
    if not (0.0 <= alpha <= 1.0):
        raise ValueError(f"alpha = {alpha}: must be in [0, 1]")
    if not (delta >= 1.0) or not math.isfinite(delta):
        raise ValueError(f"delta = {delta}: must be >= 1 and finite")
    if alpha == 0.0:
        n_small = 0
    elif alpha == 1.0:
        n_small = n
    else:
        if n < 2:
            raise ValueError(f"n_particles = {n}: a mixture (0 < alpha < 1) needs at least 2 particles")
        # number fraction of small particles
        ratio = alpha / (1.0 - alpha) * delta ** 3
        n_small = int(round(n * ratio / (1.0 + ratio)))
        n_small = min(max(n_small, 1), n - 1)
    n_large = n - n_small
    alpha_realized = n_small / (n_small + n_large * delta ** 3)
    return n_small, n_large, float(alpha_realized)


# ----------------------------------------------------------------------------- a PSD (polydisperse)

def psd_box_too_small(n_particles: int, radius, volume_fraction, phi: float, seed: int) -> str | None:
    """Why the N particles drawn from this PSD with this seed make a box too small
    for the engine, or None (the rule of :func:`box_too_small`, for the largest
    radius the draw holds: a class too rare to be drawn at this N does not count)."""
    import numpy as np

    from susp_cli.sim.polydisperse import draw_radii

    def side_and_max(n):
        radii, _ = draw_radii(radius, volume_fraction, n, seed)
        return (float(np.sum(4.0 / 3.0 * np.pi * radii ** 3)) / phi) ** (1.0 / 3.0), float(radii.max())

    L, a_max = side_and_max(n_particles)
    if 2.0 * a_max < 0.5 * L:
        return None
    why = (f"box too small: L = {L:.3g} a_S but contacts of the largest particles drawn (radius {a_max:.3g} a_S) "
           f"reach {2 * a_max:.3g} a_S (must be < L/2): n_particles = {n_particles} is too few for this PSD at "
           f"phi = {phi:g}")
    # the smallest N that fits, searched no further than the engine's largest N: for a PSD
    # wide enough the draw's largest radius grows with N as fast as L does, and none fits
    from susp_cli.sim.params import N_PARTICLES_MAX as n_cap
    n_min = n_particles
    while n_min < n_cap:  # L grows like N^(1/3); the draw's largest radius slowly with N
        n_min = min(int(n_min * 1.05) + 1, n_cap)
        Ln, an = side_and_max(n_min)
        if 2.0 * an < 0.5 * Ln:
            return f"{why}; use n_particles >= {n_min}, or a PSD without its coarsest classes"
    return (f"{why}, and so is every N up to the engine's {n_cap} (the PSD spans radii "
            f"{float(np.min(radius)):.3g} to {float(np.max(radius)):.3g} a_S): use a PSD without its coarsest classes")
