"""Neighbour search: cell lists equal brute force over images; the rebuild test is safe."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.sim.box import le_offset, pair_displacement, wrap_positions
from susp_cli.sim.neighbors import (lub_length, needs_rebuild, neighbor_pairs, neighbor_pairs_bruteforce,
                                    pair_cutoff)
from susp_cli.sim.packing import species_counts


def config(seed, n, delta, alpha, phi, strain):
    """Random (overlapping) bidisperse positions at volume fraction phi, LE offset of the strain."""
    rng = np.random.default_rng(seed)
    n_small, n_large, _ = species_counts(n, alpha, delta)
    radius = np.concatenate([np.ones(n_small), np.full(n_large, delta)])
    rng.shuffle(radius)  # species interleaved in index order
    L = float((np.sum(4 / 3 * np.pi * radius ** 3) / phi) ** (1 / 3))
    pos = rng.uniform(0.0, L, size=(n, 3))
    return pos, radius, L, le_offset(strain, L)


def pair_set(pi, pj):
    return set(zip(pi.tolist(), pj.tolist()))


def test_lub_length_rule():
    assert lub_length(1.0, 1.0) == 1.0
    assert lub_length(1.0, 1.9) == pytest.approx(1.45)
    assert lub_length(1.9, 1.0) == pytest.approx(1.45)
    assert lub_length(1.0, 2.0) == 1.0  # ratio 2 is outside the open range (0.5, 2)
    assert lub_length(4.0, 1.0) == 1.0
    assert lub_length(12.0, 1.0) == 1.0
    assert lub_length(1.0, 12.0) == 1.0
    assert pair_cutoff(4.0, 1.0, 0.5, 0.3) == pytest.approx(5.0 + 0.5 + 0.3)


strains = st.one_of(st.floats(0.0, 10.0), st.sampled_from([0.0, 3.7, 1.0, 2.0 - 1e-13, 5.0 + 1e-13, 0.999999]))
deltas = st.one_of(st.sampled_from([1.0, 1.4, 2.0, 4.0, 12.0]), st.floats(1.0, 12.0))


@settings(max_examples=250, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n=st.integers(2, 200), delta=deltas, alpha=st.floats(0.0, 1.0),
       phi=st.floats(0.02, 0.6), strain=strains, gap_factor=st.floats(0.0, 1.0), skin=st.floats(0.0, 1.5))
def test_cell_list_equals_bruteforce(seed, n, delta, alpha, phi, strain, gap_factor, skin):
    pos, radius, L, offset = config(seed, n, delta, alpha, phi, strain)
    pi, pj = neighbor_pairs(pos, radius, L, offset, gap_factor, skin)
    bi, bj = neighbor_pairs_bruteforce(pos, radius, L, offset, gap_factor, skin)
    assert pi.dtype == np.int64 and pj.dtype == np.int64
    np.testing.assert_array_equal(pi, bi)
    np.testing.assert_array_equal(pj, bj)
    # sorted by (i, j), i < j, each pair once
    assert np.all(pi < pj)
    keys = pi * n + pj
    assert np.all(np.diff(keys) > 0)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n=st.integers(2, 120), delta=deltas, strain=strains)
def test_positions_outside_the_box_give_the_same_pairs(seed, n, delta, strain):
    pos, radius, L, offset = config(seed, n, delta, 0.3, 0.3, strain)
    rng = np.random.default_rng(seed + 1)
    # move every particle to a random LE image of itself, up to two boxes away
    m = rng.integers(-2, 3, size=n)
    k = rng.integers(-2, 3, size=(n, 2))
    far = pos + np.stack([m * offset + k[:, 0] * L, m * L, k[:, 1] * L], 1)
    a = neighbor_pairs(pos, radius, L, offset, 0.5, 0.5)
    b = neighbor_pairs(far, radius, L, offset, 0.5, 0.5)
    assert pair_set(*a) == pair_set(*b)
    np.testing.assert_array_equal(far, pos + np.stack([m * offset + k[:, 0] * L, m * L, k[:, 1] * L], 1))


def test_pair_found_only_through_the_lees_edwards_shift():
    # independent hand-built case: particle 1 sits just above the bottom
    # face; its image one box up, shifted by the offset, touches particle 0
    # near the top face
    L, offset = 20.0, 7.0
    radius = np.array([1.0, 1.0, 4.0])
    pos = np.array([[3.0, 19.5, 5.0],
                    [16.3, 0.4, 5.0],   # image one box up at (16.3 + 7 - 20, 20.4) = (3.3, 20.4)
                    [15.0, 10.0, 15.0]])  # far from both
    for search in (neighbor_pairs, neighbor_pairs_bruteforce):
        pi, pj = search(pos, radius, L, offset, 0.0, 0.0)
        assert pair_set(pi, pj) == {(0, 1)}
        # without the shift the two are 6.7 apart in x: not neighbours
        pi, pj = search(pos, radius, L, 0.0, 0.0, 0.0)
        assert pair_set(pi, pj) == set()
    dx, dy, dz, m = pair_displacement(pos[0], pos[1], L, offset)
    assert m == 1
    assert (dx, dy, dz) == pytest.approx((0.3, 0.9, 0.0))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), strain=strains)
def test_delta12_mixture_large_box(seed, strain):
    # several large spheres among many small ones, box much larger than the ranges
    pos, radius, L, offset = config(seed, 1500, 12.0, 0.05, 0.4, strain)
    assert (radius == 12.0).sum() >= 5
    a = neighbor_pairs(pos, radius, L, offset, 0.5, 0.6)
    b = neighbor_pairs_bruteforce(pos, radius, L, offset, 0.5, 0.6)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_rejects_bad_ranges():
    pos, radius, L, offset = config(0, 10, 2.0, 0.5, 0.3, 0.0)
    with pytest.raises(ValueError):
        neighbor_pairs(pos, radius, L, offset, -0.1, 0.0)
    with pytest.raises(ValueError):
        neighbor_pairs(pos, radius, L, offset, 0.5, -1.0)


def test_trivial_sizes():
    for n in (0, 1):
        pi, pj = neighbor_pairs(np.zeros((n, 3)), np.ones(n), 10.0, 0.0, 0.5, 0.5)
        assert pi.size == 0 and pj.size == 0


# --- rebuild criterion -----------------------------------------------------

def moved(pos0, L, offset_new, step, rng, n_moved=None):
    """Move particles by random vectors of length < step, wrap with the new offset."""
    n = pos0.shape[0]
    u = rng.normal(size=(n, 3))
    u *= (rng.uniform(0.0, step, size=n) / np.linalg.norm(u, axis=1))[:, None]
    if n_moved is not None:
        u[n_moved:] = 0.0
    pos = pos0 + u
    wrap_positions(pos, L, offset_new)
    return pos


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n=st.integers(20, 200), delta=deltas, alpha=st.floats(0.0, 1.0),
       strain=strains, skin=st.floats(0.05, 1.0), gap_factor=st.floats(0.0, 0.5),
       move=st.floats(0.0, 0.5), dstrain=st.floats(-0.1, 0.1))
def test_no_missed_pair_without_rebuild(seed, n, delta, alpha, strain, skin, gap_factor, move, dstrain):
    rng = np.random.default_rng(seed)
    pos0, radius, L, off0 = config(seed, n, delta, alpha, 0.45, strain)
    pi, pj = neighbor_pairs(pos0, radius, L, off0, gap_factor, skin)
    listed = pair_set(pi, pj)
    off1 = le_offset(strain + dstrain * skin / L, L)  # shear by up to 0.1 skin
    pos1 = moved(pos0, L, off1, move * skin, rng)  # everyone moves by < skin/2
    now = pair_set(*neighbor_pairs(pos1, radius, L, off1, gap_factor, 0.0))
    if not needs_rebuild(pos1, pos0, L, off1, off0, skin):
        assert now <= listed
    # small motion and shear: the list is still good and must be kept
    pos2 = moved(pos0, L, off1, 0.4 * skin, rng)
    assert not needs_rebuild(pos2, pos0, L, off1, off0, skin)


def test_rebuild_triggers():
    rng = np.random.default_rng(3)
    pos0, radius, L, off0 = config(3, 100, 4.0, 0.3, 0.4, 0.3)
    skin = 0.5
    assert not needs_rebuild(pos0, pos0, L, off0, off0, skin)
    # one particle far: rebuild
    pos = pos0.copy()
    pos[7] += [0.0, 0.0, 0.6]
    wrap_positions(pos, L, off0)
    assert needs_rebuild(pos, pos0, L, off0, off0, skin)
    # two particles each by 0.3 (sum 0.6 > skin): rebuild
    pos = pos0.copy()
    pos[3] += [0.3, 0.0, 0.0]
    pos[5] += [0.0, -0.3, 0.0]
    assert needs_rebuild(pos, pos0, L, off0, off0, skin)
    # one particle by 0.4 only: no pair can have closed by more than 0.4 < skin
    pos = pos0.copy()
    pos[3] += [0.4, 0.0, 0.0]
    assert not needs_rebuild(pos, pos0, L, off0, off0, skin)
    # an offset change of a whole box is no change at all
    assert not needs_rebuild(pos0, pos0, L, off0, le_offset(0.3 + 1.0, L), skin)
    # a shear of more than the skin: rebuild, both ways round the box
    assert needs_rebuild(pos0, pos0, L, le_offset(0.3 + 0.6 / L, L), off0, skin)
    assert needs_rebuild(pos0, pos0, L, le_offset(0.3 - 0.6 / L, L), off0, skin)
    # wrapping through the y faces, with the LE shift, is not motion
    pos = pos0.copy()
    pos[:, 1] += L * 0.999
    wrap_positions(pos, L, off0)
    pos_back = pos.copy()
    pos_back[:, 1] -= L * 0.999
    wrap_positions(pos_back, L, off0)
    assert not needs_rebuild(pos_back, pos0, L, off0, off0, skin)
    del rng


def test_offset_change_alone_can_bring_a_pair_in():
    # a pair across the y boundary, just outside the listed range, is
    # brought within range by shear alone; the criterion must catch it
    L, skin = 20.0, 0.5
    radius = np.array([1.0, 1.0])
    off0 = 5.0
    rc = pair_cutoff(1.0, 1.0, 0.0, 0.0)
    # image of 1 one box up is at x_1 + off0; put it rc + 1.05 skin ahead in x of 0
    # particle 1 at the bottom face: its image one box up is at (x_1 + off0, L), 0.1 above
    # particle 0 and rc + 1.05 skin ahead of it in x
    pos0 = np.array([[3.0, 19.9, 7.0], [3.0 + rc + 1.05 * skin - off0, 0.0, 7.0]])
    dx, dy, dz, m = pair_displacement(pos0[0], pos0[1], L, off0)
    assert m == 1
    r0 = math.sqrt(dx * dx + dy * dy + dz * dz)
    assert rc + skin < r0 < rc + 1.2 * skin
    pi, pj = neighbor_pairs(pos0, radius, L, off0, 0.0, skin)
    assert pi.size == 0
    off1 = off0 - 1.1 * skin  # the image above slides back towards particle 0
    dx, dy, dz, m = pair_displacement(pos0[0], pos0[1], L, off1)
    assert math.sqrt(dx * dx + dy * dy + dz * dz) < rc
    assert needs_rebuild(pos0, pos0, L, off1, off0, skin)
