"""Initial configurations: random non-overlapping bidisperse packings.

Small spheres have radius 1, large ones radius delta [a_S]; the box side L
follows from ``phi = sum(4/3 pi a^3) / L^3``.  Method: random placement at
the target density (large spheres first, relaxed among themselves, then
the small ones at random outside them), then removal of the overlaps by
minimising the harmonic overlap energy ``E = 1/2 sum_pairs overlap^2`` with
FIRE (Bitzek et al., PRL 97, 170201, 2006, in the update order of "FIRE
2.0", Guenole et al., Comput. Mater. Sci. 175, 109584, 2020).  The
minimisation uses radii inflated by a factor ``1 + _INFLATE``, so once it
has converged the real spheres are strictly apart.  Near the jamming
density of the mixture a quench can get stuck in a jammed state; then the
packing is grown again by slow compression from a lower density, and if
that also jams a ValueError says so (no endless loop: every relaxation is
capped and stops when it stalls).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .box import pair_displacement, volume_fraction, wrap_positions
# the mixture's composition and box size, kept free of numba (a spec is validated without compiling)
from .composition import box_side, box_too_small, min_particles_for_box, species_counts  # noqa: F401
from .neighbors import needs_rebuild, neighbor_pairs

# relative inflation of the radii during relaxation: the real gaps end >= _INFLATE * (a_i + a_j) / 2
_INFLATE = 1e-6
# FIRE parameters (Bitzek et al. 2006), time in units where stiffness = mass = 1
_DT0 = 0.05
_DT_MAX = 0.5
_N_MIN = 5
_F_INC = 1.1
_F_DEC = 0.5
_ALPHA0 = 0.1
_F_ALPHA = 0.99


@njit(cache=True)
def _overlap_forces(pos, rad, L, pi, pj, force):
    """Harmonic overlap forces (stiffness 1) over the listed pairs.

    Returns ``(energy, max relative overlap)``, the overlap of a pair relative
    to ``a_i + a_j``.
    """
    force[:] = 0.0
    energy = 0.0
    worst = 0.0
    for k in range(pi.shape[0]):
        i = pi[k]
        j = pj[k]
        dx, dy, dz, m = pair_displacement(pos[i], pos[j], L, 0.0)
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        s = rad[i] + rad[j]
        h = s - r
        if h > 0.0:
            energy += 0.5 * h * h
            if h / s > worst:
                worst = h / s
            if r > 0.0:
                f = h / r
            else:  # coincident centres: push apart along x
                f = h
                dx = 1.0
            force[i, 0] -= f * dx
            force[i, 1] -= f * dy
            force[i, 2] -= f * dz
            force[j, 0] += f * dx
            force[j, 1] += f * dy
            force[j, 2] += f * dz
    return energy, worst


@njit(cache=True)
def _fire_relax(pos, rad, mass, L, tol, max_steps, skin, max_move, stall_steps):
    """Minimise the overlap energy of spheres ``rad`` in a periodic box, in place.

    FIRE with per-particle masses ``mass`` (large spheres touch many small
    ones; a mass growing like a^2 keeps their vibration no faster than the
    small ones', so the time step is not set by them).  Stops when the
    largest overlap relative to ``a_i + a_j`` is below ``tol`` (status 0),
    when the forces balance while overlaps remain, i.e. the configuration
    is jammed (status 1), or when the largest overlap has not dropped by a
    fifth over ``stall_steps`` steps or ``max_steps`` is reached (status 2).
    Returns ``(status, steps, max relative overlap)``.
    """
    n = pos.shape[0]
    vel = np.zeros((n, 3))
    force = np.zeros((n, 3))
    wrap_positions(pos, L, 0.0)
    pi, pj = neighbor_pairs(pos, rad, L, 0.0, 0.0, skin)
    pos_build = pos.copy()
    energy, worst = _overlap_forces(pos, rad, L, pi, pj, force)
    dt = _DT0
    alpha = _ALPHA0
    n_pos = 0
    step = 0
    window_best = worst
    status = 2
    while step < max_steps:
        if worst < tol:
            status = 0
            break
        fmax2 = 0.0
        for i in range(n):
            f2 = (force[i, 0] ** 2 + force[i, 1] ** 2 + force[i, 2] ** 2) / (mass[i] * mass[i])
            if f2 > fmax2:
                fmax2 = f2
        # forces balanced while overlaps remain: a jammed (self-stressed) state
        if step > 100 and math.sqrt(fmax2) < 1e-4 * worst:
            status = 1
            break
        if step > 0 and step % stall_steps == 0:
            if worst > 0.8 * window_best:
                break
            window_best = worst
        power = 0.0
        for i in range(n):
            for d in range(3):
                power += force[i, d] * vel[i, d]
        if power > 0.0:
            n_pos += 1
            if n_pos > _N_MIN:
                dt = min(dt * _F_INC, _DT_MAX)
                alpha *= _F_ALPHA
        else:
            n_pos = 0
            dt *= _F_DEC
            alpha = _ALPHA0
            for i in range(n):
                for d in range(3):
                    pos[i, d] -= 0.5 * dt * vel[i, d]
                    vel[i, d] = 0.0
        vnorm = 0.0
        fnorm = 0.0
        for i in range(n):
            for d in range(3):
                vel[i, d] += dt * force[i, d] / mass[i]
                vnorm += mass[i] * vel[i, d] ** 2
                fnorm += force[i, d] ** 2 / mass[i]
        vnorm = math.sqrt(vnorm)
        fnorm = math.sqrt(fnorm)
        vmax2 = 0.0
        for i in range(n):
            for d in range(3):
                if fnorm > 0.0:
                    vel[i, d] = (1.0 - alpha) * vel[i, d] + alpha * vnorm * force[i, d] / (fnorm * mass[i])
            v2 = vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2
            if v2 > vmax2:
                vmax2 = v2
        # cap the largest displacement: keeps the quench stable from a random start
        scale = 1.0
        if math.sqrt(vmax2) * dt > max_move:
            scale = max_move / (math.sqrt(vmax2) * dt)
        for i in range(n):
            for d in range(3):
                pos[i, d] += scale * dt * vel[i, d]
        if needs_rebuild(pos, pos_build, L, 0.0, 0.0, skin):
            wrap_positions(pos, L, 0.0)
            pi, pj = neighbor_pairs(pos, rad, L, 0.0, 0.0, skin)
            pos_build[:] = pos
        energy, worst = _overlap_forces(pos, rad, L, pi, pj, force)
        step += 1
    if worst < tol:
        status = 0
    wrap_positions(pos, L, 0.0)
    return status, step, worst


@njit(cache=True)
def _outside(pos_big, rad_big, cand, rad_small, L):
    """Mask of the candidate centres that overlap none of the spheres ``pos_big``."""
    nb = pos_big.shape[0]
    nc = cand.shape[0]
    allpos = np.empty((nb + nc, 3))
    allpos[:nb] = pos_big
    allpos[nb:] = cand
    allrad = np.empty(nb + nc)
    allrad[:nb] = rad_big
    allrad[nb:] = rad_small
    pi, pj = neighbor_pairs(allpos, allrad, L, 0.0, 0.0, 0.0)
    ok = np.ones(nc, dtype=np.bool_)
    for k in range(pi.shape[0]):
        if pi[k] < nb and pj[k] >= nb:
            ok[pj[k] - nb] = False
    return ok


@njit(cache=True)
def max_overlap(pos, radius, L, offset):
    """Largest overlap ``a_i + a_j - r`` over all pairs, 0 if none touch [a_S]."""
    pi, pj = neighbor_pairs(pos, radius, L, offset, 0.0, 0.0)
    worst = 0.0
    for k in range(pi.shape[0]):
        i = pi[k]
        j = pj[k]
        dx, dy, dz, m = pair_displacement(pos[i], pos[j], L, offset)
        worst = max(worst, radius[i] + radius[j] - math.sqrt(dx * dx + dy * dy + dz * dz))
    return worst


def _relax(pos, radius, L):
    """FIRE relaxation with inflated radii; returns (status, steps, worst)."""
    rad_in = radius * (1.0 + _INFLATE)
    mass = (radius / radius.min()) ** 2
    # converged once every inflated overlap is below half the inflation: real gaps > 0
    tol = 0.5 * _INFLATE
    max_steps = 200_000
    return _fire_relax(pos, rad_in, mass, L, tol, max_steps, 0.5 * radius.min(), 0.1 * radius.min(), 20_000)


def random_packing(n_particles: int, phi: float, delta: float, alpha: float, seed: int) -> dict:
    """Random non-overlapping bidisperse configuration.

    ``n_particles`` spheres, small radius 1 then large radius ``delta`` [a_S]
    (small ones first in the arrays), numbers from :func:`species_counts`,
    in a periodic cube of side L set by the solids volume fraction ``phi``.
    Reproducible from ``seed`` (numpy ``default_rng``).

    Protocol: the large spheres are placed at random and relaxed on their
    own; the small ones are then placed at random in the space the large
    ones leave free (so none starts buried inside a large sphere, which at
    large delta would take a quench very long to expel) and everything is
    relaxed together.  If that quench jams, the packing is grown again by
    compression in steps of 0.005 from 0.05 below phi.

    Returns a dict with ``pos`` (N, 3) in [0, L)^3, ``radius`` (N,), ``L``
    [a_S], ``alpha_realized``, ``phi_realized`` [1] and ``max_overlap``
    (largest overlap [a_S]: 0 on success, every gap is >= 1e-6 of a_i + a_j).
    Raises ValueError when the packing cannot be relaxed at this phi (it is
    above the jamming density the protocol reaches for this mixture, or the
    box is too small for the large spheres).
    """
    if not (0.0 < phi < 1.0):
        raise ValueError(f"phi = {phi}: must be in (0, 1)")
    n_small, n_large, alpha_realized = species_counts(n_particles, alpha, delta)
    radius = np.concatenate([np.ones(n_small), np.full(n_large, float(delta))])
    vol = float(np.sum(4.0 / 3.0 * np.pi * radius ** 3))
    L = (vol / phi) ** (1.0 / 3.0)
    if L <= 2.0 * radius.max():
        raise ValueError(
            f"could not relax a random packing at phi = {phi} (delta = {delta}, alpha = {alpha}, "
            f"N = {radius.size}): box side L = {L:.3g} is not larger than a large sphere's diameter; use "
            f"n_particles >= {min_particles_for_box(alpha, delta, phi)}")
    rng = np.random.default_rng(seed)
    # if the quench jams or stalls, the packing is grown by slow compression instead
    pos, status, worst = _relax_or_grow(lambda side: _place(rng, radius, n_small, n_large, side),
                                        radius, L, vol, phi)
    if status != 0:
        reason = "the quench jammed" if status == 1 else "the relaxation stalled"
        raise ValueError(
            f"could not relax a random packing at phi = {phi} (delta = {delta}, alpha = {alpha}, "
            f"N = {radius.size}): {reason} with overlaps up to {worst:.1e} of a_i + a_j; "
            f"phi is probably above the jamming density of this mixture")
    return dict(pos=pos, radius=radius, L=float(L), alpha_realized=alpha_realized,
                phi_realized=volume_fraction(radius, L), max_overlap=float(max_overlap(pos, radius, L, 0.0)))


def random_packing_radii(radius: np.ndarray, phi: float, seed: int) -> dict:
    """Random non-overlapping configuration of spheres of the given radii [a_S]
    (a polydisperse sample, e.g. ``polydisperse.draw_radii``) in a periodic cube at phi.

    Placement uniform at random, then the relaxation of :func:`random_packing`
    (and its slow compression if the quench jams).  Returns the dict of
    :func:`random_packing` without ``alpha_realized``.
    """
    if not (0.0 < phi < 1.0):
        raise ValueError(f"phi = {phi}: must be in (0, 1)")
    radius = np.ascontiguousarray(radius, dtype=np.float64)
    vol = float(np.sum(4.0 / 3.0 * np.pi * radius ** 3))
    L = (vol / phi) ** (1.0 / 3.0)
    if L <= 4.0 * radius.max():
        raise ValueError(f"could not relax a random packing at phi = {phi} (N = {radius.size}): box side "
                         f"L = {L:.3g} is not larger than twice the largest sphere's diameter")
    rng = np.random.default_rng(seed)
    place = lambda side: rng.uniform(0.0, side, size=(radius.size, 3))  # noqa: E731
    pos, status, worst = _relax_or_grow(place, radius, L, vol, phi)
    if status != 0:
        reason = "the quench jammed" if status == 1 else "the relaxation stalled"
        raise ValueError(f"could not relax a random packing at phi = {phi} (N = {radius.size}, radii "
                         f"{radius.min():.3g} to {radius.max():.3g} a_S): {reason} with overlaps up to {worst:.1e} "
                         f"of a_i + a_j; phi is probably above the jamming density of this mixture")
    return dict(pos=pos, radius=radius, L=float(L), phi_realized=volume_fraction(radius, L),
                max_overlap=float(max_overlap(pos, radius, L, 0.0)))


def _relax_or_grow(place, radius, L, vol, phi):
    """Relax a random start at phi; if that quench jams or stalls, grow the packing
    by slow compression from below phi.  Returns ``(pos, status, worst)``."""
    pos = place(L)
    status, steps, worst = _relax(pos, radius, L)
    if status != 0:
        phi_now = max(0.5 * phi, phi - 0.05)
        Lc = (vol / phi_now) ** (1.0 / 3.0)
        pos = place(Lc)
        status, steps, worst = _relax(pos, radius, Lc)
        while status == 0 and phi_now < phi:
            phi_now = min(phi, phi_now + 0.005)
            Ln = (vol / phi_now) ** (1.0 / 3.0) if phi_now < phi else L
            pos *= Ln / Lc
            Lc = Ln
            status, steps, worst = _relax(pos, radius, Lc)
        if status == 0 and phi_now < phi:
            status = 2
    return pos, status, worst


def _place(rng, radius, n_small, n_large, L):
    """Random start: large spheres relaxed alone, small ones placed outside them."""
    n = n_small + n_large
    pos = np.empty((n, 3))
    big = radius[n_small:]
    if radius[0] == radius[-1]:
        return rng.uniform(0.0, L, size=(n, 3))
    pos_big = rng.uniform(0.0, L, size=(n_large, 3))
    if n_large > 1 and n_small > 0:
        _relax(pos_big, big, L)  # a jam here is left to the joint quench to sort out
    pos[n_small:] = pos_big
    if n_small == 0:
        return pos
    if n_large == 0 or radius[0] == radius[-1]:
        # one size (delta = 1: the species are labels only): the start must not
        # depend on how many are labelled small, so that alpha changes nothing
        pos[:] = rng.uniform(0.0, L, size=(n, 3))
        return pos
    # rejection sampling in batches, in the order drawn: reproducible from the seed
    got = 0
    free = max(1.0 - float(np.sum(4.0 / 3.0 * np.pi * (big + 1.0) ** 3)) / L ** 3, 0.05)
    tries = 0
    while got < n_small:
        m = int(1.2 * (n_small - got) / free) + 16
        cand = rng.uniform(0.0, L, size=(m, 3))
        ok = _outside(pos_big, big, cand, 1.0, L)
        take = cand[ok][: n_small - got]
        pos[got:got + take.shape[0]] = take
        got += take.shape[0]
        tries += 1
        if tries > 1000:  # no room outside the large spheres: start anywhere
            pos[got:n_small] = rng.uniform(0.0, L, size=(n_small - got, 3))
            break
    return pos
