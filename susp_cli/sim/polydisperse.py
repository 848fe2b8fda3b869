"""A polydisperse sample drawn from a particle size distribution (PSD).

Pure numpy, no numba (a spec is validated without compiling).  Lengths are in
the run's unit a_S: for a PSD, the small radius of its equivalent bidisperse
mixture (``model.psd.PSD.equivalent_bidisperse``, matched number moments
M0..M3), so that a PSD run and its bidisperse twin share the stress unit
sigma0 = F0/(6 pi a_S^2) and can be compared at the same ``stress``.

* :func:`draw_radii`: N radii from the PSD's classes, reproducibly from the
  seed (stratified sampling of the number distribution: particle k takes
  the class at number quantile (k + u_k)/N, u_k uniform), so that the
  sample's moments follow the PSD's closely at any N;
* :func:`size_classes`: the three volume-equal size classes F, M, C of the
  stress split (``observables.SIZE_CLASSES``);
* :func:`number_moments`: the realised moments a job file records.
"""

from __future__ import annotations

import numpy as np

# the PSD draw has its own random stream (the packing's is default_rng(seed))
_DRAW_STREAM = 0x505344


def number_fractions(radius: np.ndarray, volume_fraction: np.ndarray) -> np.ndarray:
    """Number fraction of each class, ``(x_i / a_i^3) / sum_j (x_j / a_j^3)`` [1]."""
    w = np.asarray(volume_fraction, float) / np.asarray(radius, float) ** 3
    return w / w.sum()


def draw_radii(radius, volume_fraction, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """N particle radii from PSD classes (radii ``radius`` [a_S], volume fractions
    ``volume_fraction`` [1]), sorted ascending.

    Returns ``(radii, species)``: ``species`` numbers the distinct radii drawn
    0, 1, ... from the finest (every particle of a species has its class's
    radius, as the engine's per-species lubrication table needs).
    """
    radius = np.asarray(radius, float)
    order = np.argsort(radius)
    radius = radius[order]
    nf = number_fractions(radius, np.asarray(volume_fraction, float)[order])
    cdf = np.cumsum(nf)
    cdf[-1] = 1.0
    rng = np.random.default_rng([int(seed), _DRAW_STREAM])
    q = (np.arange(n) + rng.random(n)) / n
    cls = np.minimum(np.searchsorted(cdf, q, side="right"), len(radius) - 1)
    radii = radius[np.sort(cls)]
    _, species = np.unique(radii, return_inverse=True)
    return radii, species.astype(np.int64)


def size_classes(radii: np.ndarray) -> np.ndarray:
    """Size class 0 (F), 1 (M) or 2 (C) of each particle: thirds of the solids volume.

    Particles of one radius share a class: a radius belongs to the third that
    holds the middle of its share of the volume, counted from the finest.
    """
    radii = np.asarray(radii, float)
    sizes, inv = np.unique(radii, return_inverse=True)
    vol = np.array([np.sum(radii[inv == k] ** 3) for k in range(len(sizes))])
    cum = np.cumsum(vol) / vol.sum()
    mid = cum - 0.5 * vol / vol.sum()
    cls = np.minimum((mid * 3.0).astype(np.int64), 2)
    return cls[inv].astype(np.int64)


def number_moments(radii: np.ndarray, kmax: int = 3) -> list[float]:
    """Number moments M_k = mean(a^k), k = 1..kmax [a_S^k], of a sample's radii."""
    radii = np.asarray(radii, float)
    return [float(np.mean(radii ** k)) for k in range(1, kmax + 1)]


def volume_mean_radius(radii: np.ndarray) -> float:
    """Volume-weighted mean radius sum a^4 / sum a^3 [a_S] (half the D[4,3])."""
    radii = np.asarray(radii, float)
    return float(np.sum(radii ** 4) / np.sum(radii ** 3))


def psd_state_point(psd) -> dict:
    """The SimParams fields of a suspension of the size distribution ``psd`` (a
    ``model.psd.PSD``): ``psd`` (radii in a_S, the small radius of its equivalent
    bidisperse mixture), ``delta`` and ``alpha`` of that mixture.  A PSD of two
    classes is a bidisperse suspension: only its ``delta`` and ``alpha``.
    """
    from susp_cli.sim.params import PsdParams

    if psd.n_classes == 2:
        a_s, a_l = (float(r) for r in psd.radius)
        return {"delta": a_l / a_s, "alpha": float(psd.x[0])}
    eb = psd.equivalent_bidisperse()
    pp = PsdParams(name=psd.source, radius=tuple(float(r) for r in psd.radius / eb.a_s),
                   volume_fraction=tuple(float(x) for x in psd.x / psd.x.sum()), a_s=float(eb.a_s),
                   length_unit=psd.length_unit)
    return {"psd": pp, "delta": float(eb.delta), "alpha": float(eb.alpha)}


def psd_summary(psd) -> dict:
    """What a results file records of the size distribution ``psd`` (a ``model.psd.PSD``)
    (``schema.PSD_VARS``): the equivalent bidisperse ``delta``, ``alpha`` [1], the number
    moments ``psd_radius_moment_k`` [a_S^k] of its classes, ``psd_volume_mean_radius``
    [a_S], ``psd_a_s`` [length_unit] and ``length_unit``.  a_S is the unit of lengths of
    the PSD's jobs (:func:`psd_state_point`): for two classes, the small radius."""
    point = psd_state_point(psd)
    a_s = float(point["psd"].a_s) if "psd" in point else float(psd.radius[0])
    out = {"delta": point["delta"], "alpha": point["alpha"], "psd_a_s": a_s, "length_unit": psd.length_unit,
           "psd_volume_mean_radius": psd.volume_mean_radius / a_s}
    out.update({f"psd_radius_moment_{k}": psd.number_moment(k) / a_s ** k for k in (1, 2, 3)})
    return out
