"""Initial packings: species numbers, no overlaps, realised phi and alpha, reproducibility."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from susp_cli.sim.packing import max_overlap, random_packing, species_counts


def test_species_counts_reference_state_point():
    # docs/validation_targets.md section 3: N = 500, delta 4, alpha 0.25 -> 478 small, 22 large, realised 0.2534
    n_small, n_large, alpha_r = species_counts(500, 0.25, 4.0)
    assert (n_small, n_large) == (478, 22)
    assert round(alpha_r, 4) == 0.2534


def test_species_counts_pure_and_extreme():
    assert species_counts(100, 0.0, 4.0) == (0, 100, 0.0)
    assert species_counts(100, 1.0, 4.0) == (100, 0, 1.0)
    # a mixture keeps at least one of each species
    assert species_counts(100, 1e-9, 12.0)[:2] == (1, 99)
    assert species_counts(100, 1.0 - 1e-9, 12.0)[:2] == (99, 1)
    assert species_counts(2, 0.5, 12.0)[:2] == (1, 1)


@given(n=st.integers(2, 100_000), alpha=st.floats(0.0, 1.0), delta=st.floats(1.0, 20.0))
def test_species_counts_properties(n, alpha, delta):
    n_small, n_large, alpha_r = species_counts(n, alpha, delta)
    assert n_small + n_large == n
    # realised alpha is the small spheres' share of the solid volume
    v_small = n_small * 4 / 3 * math.pi
    v_large = n_large * 4 / 3 * math.pi * delta ** 3
    assert alpha_r == pytest.approx(v_small / (v_small + v_large), rel=1e-12, abs=1e-15)
    if 0.0 < alpha < 1.0:
        assert n_small >= 1 and n_large >= 1
        # N_S / N_L = alpha / (1 - alpha) delta^3, rounded: N_S is the nearest integer
        # to N times the target number fraction of small spheres (unless clamped)
        ratio = alpha / (1 - alpha) * delta ** 3
        target = n * ratio / (1 + ratio)
        if 1 <= round(target) <= n - 1:
            assert abs(n_small - target) <= 0.5 + 1e-9


@pytest.mark.parametrize("args", [(0, 0.5, 4.0), (10, 1.5, 4.0), (10, -0.1, 4.0), (10, 0.5, 0.9),
                                  (1, 0.5, 2.0), (10.5, 0.5, 2.0), (10, 0.5, float("nan"))])
def test_species_counts_rejects_bad_input(args):
    with pytest.raises(ValueError):
        species_counts(*args)


def min_gap(pos, radius, L):
    """Smallest surface gap r - a_i - a_j over all pairs, periodic minimum image (numpy, O(N^2))."""
    d = pos[None, :, :] - pos[:, None, :]
    d -= L * np.round(d / L)
    r = np.sqrt((d ** 2).sum(-1))
    gap = r - radius[None, :] - radius[:, None]
    np.fill_diagonal(gap, np.inf)
    return gap.min()


CASES = [
    (500, 0.55, 4.0, 0.25),   # the reference state point of docs/validation_targets.md
    (500, 0.62, 1.4, 0.5),    # dense, for the jamming test
    (500, 0.66, 4.0, 0.25),   # the top of the range
    (600, 0.55, 12.0, 0.5),   # largest size ratio: one large sphere among many small
    (800, 0.5, 12.0, 0.05),   # largest size ratio, several large spheres
    (200, 0.6, 2.0, 0.0),     # only large
    (200, 0.6, 2.0, 1.0),     # only small
    (300, 0.55, 1.0, 0.5),    # equal sizes
]


@pytest.mark.parametrize("n,phi,delta,alpha", CASES)
def test_random_packing_valid(n, phi, delta, alpha):
    pk = random_packing(n, phi, delta, alpha, seed=7)
    pos, radius, L = pk["pos"], pk["radius"], pk["L"]
    n_small, n_large, alpha_r = species_counts(n, alpha, delta)
    assert pos.shape == (n, 3) and radius.shape == (n,)
    # small spheres (radius 1) first, then the large ones (radius delta)
    np.testing.assert_array_equal(radius[:n_small], 1.0)
    np.testing.assert_array_equal(radius[n_small:], delta)
    assert pk["alpha_realized"] == alpha_r
    # realised phi from the box, and the requested one
    assert pk["phi_realized"] == pytest.approx(np.sum(4 / 3 * np.pi * radius ** 3) / L ** 3, rel=1e-12)
    assert pk["phi_realized"] == pytest.approx(phi, rel=1e-12)
    assert np.all(pos >= 0.0) and np.all(pos < L)
    # no overlaps, checked independently of the code that made the packing
    assert min_gap(pos, radius, L) > 0.0
    assert pk["max_overlap"] == 0.0


@pytest.mark.parametrize("alpha", [0.5, 1.0])
def test_random_packing_fills_the_box_uniformly(alpha):
    # the solid volume (by centre) in each half of the box, along each axis, is
    # half the total: a dense packing has small density fluctuations
    pk = random_packing(2000, 0.55, 2.0, alpha, seed=3)
    vol = pk["radius"] ** 3
    for axis in range(3):
        lower = vol[pk["pos"][:, axis] < pk["L"] / 2].sum() / vol.sum()
        assert abs(lower - 0.5) < 0.04


def test_random_packing_reproducible():
    a = random_packing(300, 0.55, 4.0, 0.25, seed=11)
    b = random_packing(300, 0.55, 4.0, 0.25, seed=11)
    c = random_packing(300, 0.55, 4.0, 0.25, seed=12)
    np.testing.assert_array_equal(a["pos"], b["pos"])
    np.testing.assert_array_equal(a["radius"], b["radius"])
    assert a["L"] == b["L"]
    assert a["L"] == c["L"]
    assert np.abs(a["pos"] - c["pos"]).max() > 1.0


def test_random_packing_too_dense_fails_cleanly():
    # monodisperse spheres do not pack randomly at 0.70
    with pytest.raises(ValueError, match="could not relax"):
        random_packing(200, 0.70, 1.0, 1.0, seed=1)
    # a large sphere wider than the box
    with pytest.raises(ValueError, match=r"use n_particles >= \d+"):
        random_packing(2, 0.6, 12.0, 0.5, seed=1)
    with pytest.raises(ValueError, match="phi"):
        random_packing(100, 1.2, 2.0, 0.5, seed=1)


def test_max_overlap_across_the_lees_edwards_boundary():
    L, offset = 10.0, 3.0
    radius = np.array([1.0, 2.0, 1.0])
    # the image of particle 1 one box up sits at (4 + 3, 10.5) = (7, 10.5): 1.5 from particle 0
    pos = np.array([[7.0, 9.0, 5.0], [4.0, 0.5, 5.0], [1.0, 5.0, 1.0]])
    assert max_overlap(pos, radius, L, offset) == pytest.approx(1.5)
    assert max_overlap(pos, radius, L, 0.0) == 0.0



@pytest.mark.parametrize("alpha, delta, phi", [(0.5, 12.0, 0.5), (0.25, 4.0, 0.55), (0.0, 4.0, 0.58),
                                               (1.0, 4.0, 0.5), (0.9, 6.0, 0.45)])
def test_min_particles_for_box_is_the_smallest_that_fits(alpha, delta, phi):
    """The N that a too-small-box error names is the smallest whose box holds
    the largest pair's contact range twice (2 a_max < L/2), as the engine requires."""
    from susp_cli.sim.packing import box_side, min_particles_for_box

    n = min_particles_for_box(alpha, delta, phi)
    a_max = 1.0 if alpha == 1.0 else delta
    assert 2 * a_max < 0.5 * box_side(n, alpha, delta, phi)
    assert not 2 * a_max < 0.5 * box_side(n - 1, alpha, delta, phi)
