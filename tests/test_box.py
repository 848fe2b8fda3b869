"""Lees-Edwards box: offset, minimum image against explicit images, wrapping."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.sim.box import displacement, le_offset, pair_displacement, volume_fraction, wrap_positions


def image_vectors(pi, pj, L, offset, mrange=1, krange=2):
    """All vectors from pi to the LE images of pj: pj + m (offset, L, 0) + (k L, 0, l L).

    |m| <= mrange, |l| <= krange, |k| <= krange + mrange (the offset shift adds up to m boxes in x).
    Returns (vectors (M, 3), m (M,)).
    """
    m, k, l = np.meshgrid(np.arange(-mrange, mrange + 1), np.arange(-krange - mrange, krange + mrange + 1),
                          np.arange(-krange, krange + 1), indexing="ij")
    m, k, l = m.ravel(), k.ravel(), l.ravel()
    v = np.stack([pj[0] + m * offset + k * L - pi[0], pj[1] + m * L - pi[1], pj[2] + l * L - pi[2]], 1)
    return v, m


def min_image_distance(pi, pj, L, offset, mrange=1, krange=2):
    v, _ = image_vectors(pi, pj, L, offset, mrange, krange)
    return float(np.sqrt((v ** 2).sum(1)).min())


offsets = st.one_of(st.just(0.0), st.floats(0.0, 1.0, exclude_max=True),
                    st.sampled_from([1e-12, 1.0 - 1e-12, 0.5]))


def test_le_offset_values():
    assert le_offset(0.0, 10.0) == 0.0
    assert le_offset(3.7, 10.0) == pytest.approx(7.0)
    assert le_offset(0.25, 8.0) == pytest.approx(2.0)
    assert le_offset(2.0, 8.0) == pytest.approx(0.0, abs=1e-12)
    assert le_offset(-0.25, 8.0) == pytest.approx(6.0)  # a negative strain shifts the other way


@given(strain=st.floats(-50.0, 50.0), L=st.floats(1.0, 1000.0))
def test_le_offset_range(strain, L):
    off = le_offset(strain, L)
    assert 0.0 <= off < L
    # same LE lattice: strain * L and offset differ by whole boxes
    k = (strain * L - off) / L
    assert abs(k - round(k)) < 1e-9 * max(1.0, abs(strain))


def test_pair_displacement_hand_case():
    # i near the top, j near the bottom: the nearest image of j is the one
    # in the box above (m = +1), shifted by +offset in x
    L, off = 10.0, 3.0
    dx, dy, dz, m = pair_displacement(np.array([1.0, 9.5, 1.0]), np.array([9.0, 0.5, 1.0]), L, off)
    # image at (9 + 3 - 10, 10.5, 1) = (2, 10.5, 1)
    assert (dx, dy, dz, m) == (pytest.approx(1.0), pytest.approx(1.0), pytest.approx(0.0), 1)
    # and the other way round: j above seen from below, m = -1 and -offset
    dx, dy, dz, m = pair_displacement(np.array([9.0, 0.5, 1.0]), np.array([1.0, 9.5, 1.0]), L, off)
    assert (dx, dy, dz, m) == (pytest.approx(-1.0), pytest.approx(-1.0), pytest.approx(0.0), -1)


@settings(max_examples=300, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), L=st.floats(2.0, 50.0), off=offsets)
def test_pair_displacement_is_nearest_image(seed, L, off):
    rng = np.random.default_rng(seed)
    offset = off * L
    pi, pj = rng.uniform(0.0, L, size=(2, 3))
    dx, dy, dz, m = pair_displacement(pi, pj, L, offset)
    assert m in (-1, 0, 1)
    # the vector is one of the images, with the image index m
    base = np.array([pj[0] + m * offset - pi[0], pj[1] + m * L - pi[1], pj[2] - pi[2]])
    diff = np.array([dx, dy, dz]) - base
    assert abs(diff[1]) < 1e-9 * L
    assert abs(diff[0] / L - round(diff[0] / L)) < 1e-9
    assert abs(diff[2] / L - round(diff[2] / L)) < 1e-9
    # and it is the shortest of them all
    r = math.sqrt(dx * dx + dy * dy + dz * dz)
    assert r == pytest.approx(min_image_distance(pi, pj, L, offset), rel=1e-12, abs=1e-12 * L)
    # scalar form agrees bit for bit
    assert displacement(*pi, *pj, L, offset) == (dx, dy, dz, m)
    if r < 0.499 * L:  # unique nearest image: antisymmetric
        bx, by, bz, bm = pair_displacement(pj, pi, L, offset)
        assert (bx, by, bz) == pytest.approx((-dx, -dy, -dz), abs=1e-12 * L)
        assert bm == -m


def test_pair_displacement_far_pair_tries_other_y_images():
    # |dy| = 0.45 L is the nearest y image, but the image one box further
    # (|dy| = 0.55 L) is closer once the offset brings it to dx = 0
    L, off = 10.0, 5.0
    pi = np.array([0.0, 0.0, 0.0])
    pj = np.array([5.0, 4.5, 0.0])
    dx, dy, dz, m = pair_displacement(pi, pj, L, off)
    assert m == -1
    assert math.hypot(dx, dy) == pytest.approx(5.5)
    assert math.hypot(dx, dy) == pytest.approx(min_image_distance(pi, pj, L, off))


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), L=st.floats(3.0, 30.0), off=offsets, n=st.integers(2, 12),
       spread=st.sampled_from([0.0, 0.4, 2.0]))
def test_wrap_positions_keeps_the_configuration(seed, L, off, n, spread):
    rng = np.random.default_rng(seed)
    offset = off * L
    # particles up to `spread` boxes outside the box in every direction
    pos0 = rng.uniform(-spread * L, (1.0 + spread) * L, size=(n, 3))
    pos = pos0.copy()
    wrap_positions(pos, L, offset)
    assert np.all(pos >= 0.0) and np.all(pos < L)
    for i in range(n):
        # each wrapped particle is an LE image of the original
        ny = round((pos[i, 1] - pos0[i, 1]) / L)
        assert abs(pos[i, 1] - pos0[i, 1] - ny * L) < 1e-9 * L * (1 + spread)
        kx = (pos[i, 0] - pos0[i, 0] - ny * offset) / L
        kz = (pos[i, 2] - pos0[i, 2]) / L
        assert abs(kx - round(kx)) < 1e-9 * (1 + spread) ** 2
        assert abs(kz - round(kz)) < 1e-9 * (1 + spread)
    # so all pair distances are unchanged (originals need images far out in y)
    mr = int(2 * spread) + 1
    for i in range(n):
        for j in range(i + 1, n):
            d0 = min_image_distance(pos0[i], pos0[j], L, offset, mrange=mr + 1, krange=mr + 1)
            dx, dy, dz, _ = pair_displacement(pos[i], pos[j], L, offset)
            assert math.sqrt(dx * dx + dy * dy + dz * dz) == pytest.approx(d0, rel=1e-9, abs=1e-9 * L)
    # particles already inside stay where they are
    again = pos.copy()
    wrap_positions(again, L, offset)
    assert np.array_equal(again, pos)


def test_wrap_positions_crossing_y_shifts_x_by_offset():
    L, off = 10.0, 3.0
    pos = np.array([[1.0, 10.5, 2.0], [8.0, -0.5, 2.0], [4.0, 5.0, -1.0]])
    wrap_positions(pos, L, off)
    np.testing.assert_allclose(pos, [[8.0, 0.5, 2.0], [1.0, 9.5, 2.0], [4.0, 5.0, 9.0]])


def test_wrap_positions_rounding_edges():
    L, off = 7.0, 2.5
    pos = np.array([[-1e-300, -1e-300, -1e-300], [L, L, L], [-0.0, -0.0, -0.0],
                    [np.nextafter(L, 0), np.nextafter(L, 0), np.nextafter(L, 0)]])
    wrap_positions(pos, L, off)
    assert np.all(pos >= 0.0) and np.all(pos < L)


def test_volume_fraction():
    assert volume_fraction([1.0], 2.0) == pytest.approx(math.pi / 6)
    assert volume_fraction(np.array([1.0, 2.0]), 10.0) == pytest.approx(4 / 3 * math.pi * 9 / 1000)
