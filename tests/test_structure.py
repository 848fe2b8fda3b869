"""Bond-orientational order (susp_cli.sim.structure): the lattice values, disorder,
and the invariances (rotation, translation, relabelling, Lees-Edwards images)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from susp_cli.sim.structure import bond_order

FCC_BASIS = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])


def lattice(k: int, basis=np.zeros((1, 3)), a0: float = 2.0) -> tuple[np.ndarray, float]:
    cells = np.array([[i, j, m] for i in range(k) for j in range(k) for m in range(k)], dtype=float)
    return ((cells[:, None, :] + basis[None]) * a0).reshape(-1, 3), k * a0


def test_simple_cubic_and_fcc_give_their_steinhardt_values():
    """Q6 of simple cubic (6 neighbours) is sqrt(1/8) = 0.35355, of FCC (12) 0.57452
    (Steinhardt, Nelson & Ronchetti 1983); every particle of a perfect FCC crystal is
    crystal-like, and of simple cubic none (6 bonds < 8)."""
    pos, L = lattice(5)
    rad = np.full(len(pos), 1.0 / 1.05)  # nearest neighbours at 1.05 contact distances
    sc = bond_order(pos, rad, L)
    assert sc.q_global == pytest.approx(np.sqrt(1 / 8), abs=1e-12)
    assert sc.bonds_per_particle == 6.0 and sc.crystal_fraction == 0.0
    pos, L = lattice(5, FCC_BASIS)
    rad = np.full(len(pos), 2.0 / np.sqrt(2) / 2 / 1.05)
    fcc = bond_order(pos, rad, L)
    assert fcc.q_global == pytest.approx(0.574524, abs=1e-6)
    assert fcc.bonds_per_particle == 12.0 and fcc.crystal_fraction == 1.0


def test_a_random_packing_is_disordered():
    from susp_cli.sim.packing import random_packing

    pk = random_packing(1000, 0.6, 2.0, 1.0, 3)
    bo = bond_order(pk["pos"], pk["radius"], pk["L"])
    assert bo.q_global < 0.05 and bo.crystal_fraction < 0.02
    assert 10 < bo.bonds_per_particle < 14


def test_lees_edwards_images_are_used():
    """An FCC crystal whose box is sheared by a whole number of lattice constants stays a
    perfect crystal through the y boundary; a quarter or half of one misaligns the layers
    that meet there (so the offset enters the bonds)."""
    pos, L = lattice(4, FCC_BASIS)
    rad = np.full(len(pos), 2.0 / np.sqrt(2) / 2 / 1.05)
    whole = bond_order(pos, rad, L, le_offset=2.0 * 3)
    assert whole.q_global == pytest.approx(0.574524, abs=1e-6) and whole.crystal_fraction == 1.0
    for off in (0.5, 1.0):
        assert bond_order(pos, rad, L, le_offset=off).q_global < 0.55


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_rotation_translation_and_relabelling_change_nothing(seed):
    """A disordered cluster in a large box: Q6 and the crystal share are scalars of the
    bond directions, the same after a rotation, a periodic translation and a relabelling."""
    rng = np.random.default_rng(seed)
    # an FCC cluster with noise, away from every boundary of a box twice its size
    pos, _ = lattice(4, FCC_BASIS)
    pos = pos - pos.mean(axis=0) + rng.normal(0.0, 0.08, pos.shape)
    L = 40.0
    rad = np.full(len(pos), 2.0 / np.sqrt(2) / 2 / 1.05)
    ref = bond_order(pos + L / 2, rad, L)
    rot = Rotation.random(random_state=rng).as_matrix()
    turned = bond_order(pos @ rot.T + L / 2, rad, L)
    shift = (pos + L / 2 + rng.uniform(0, L, 3)) % L
    moved = bond_order(shift, rad, L)
    perm = rng.permutation(len(pos))
    shuffled = bond_order(pos[perm] + L / 2, rad[perm], L)
    for other in (turned, moved, shuffled):
        assert other.q_global == pytest.approx(ref.q_global, abs=1e-10)
        assert other.bonds_per_particle == ref.bonds_per_particle
        assert other.crystal_fraction == ref.crystal_fraction


def test_bad_arguments_are_refused():
    pos = np.zeros((4, 3))
    with pytest.raises(ValueError):
        bond_order(pos, np.ones(3), 10.0)
    with pytest.raises(ValueError):
        bond_order(pos, np.ones(4), 10.0, cutoff=1.0)
    with pytest.raises(ValueError):
        bond_order(pos, np.ones(4), 10.0, l=5)


# ----------------------------------------------------------------- layering


def test_layering_of_planes_is_one_at_their_spacing_and_random_centres_are_near_zero():
    """Centres on planes y = k L/m give layer order 1 at spacing L/m (and not along z, where
    they are spread at random); uniform random centres give about ln(M)/n."""
    from susp_cli.sim.structure import layering

    rng = np.random.default_rng(3)
    L, n, planes = 30.0, 600, 6
    pos = rng.uniform(0, L, (n, 3))
    pos[:, 1] = (rng.integers(0, planes, n) + 0.5) * L / planes
    lay = layering(pos, L, 1, min_spacing=2.0)
    assert lay.order == pytest.approx(1.0, abs=1e-12) and lay.spacing == pytest.approx(L / planes)
    across = layering(pos, L, 2, min_spacing=2.0)
    M = int(L / 2.0)
    assert across.order < 6 * np.log(M) / n
    # blurred planes: the order falls as exp(-(2 pi s / spacing)^2) for a Gaussian spread s
    s = 0.5
    blurred = pos.copy()
    blurred[:, 1] += rng.normal(0, s, n)
    expected = np.exp(-(2 * np.pi * s / (L / planes)) ** 2)
    assert layering(blurred, L, 1, min_spacing=2.0).order == pytest.approx(expected, abs=0.08)


@settings(max_examples=25, deadline=None)
@given(shift=st.floats(-100, 100), axis_shift=st.integers(0, 2), seed=st.integers(0, 10_000))
def test_layering_is_unchanged_by_translations(shift, axis_shift, seed):
    """A shift of every centre along any axis (the x shift of a Lees-Edwards image
    included) changes only the phases: the layer order is the same, to round-off."""
    from susp_cli.sim.structure import layering

    rng = np.random.default_rng(seed)
    L = 20.0
    pos = rng.uniform(0, L, (200, 3))
    pos[:100, 1] = np.round(pos[:100, 1] / 4.0) * 4.0  # half of them in planes 4 apart
    moved = pos.copy()
    moved[:, axis_shift] = np.mod(moved[:, axis_shift] + shift, L)
    a, b = layering(pos, L, 1, min_spacing=1.0), layering(moved, L, 1, min_spacing=1.0)
    assert b.order == pytest.approx(a.order, rel=1e-9, abs=1e-12) and b.spacing == a.spacing


def test_layering_refuses_bad_input():
    from susp_cli.sim.structure import layering

    with pytest.raises(ValueError, match="min_spacing"):
        layering(np.zeros((3, 3)), 10.0, 1, min_spacing=0.0)
    with pytest.raises(ValueError, match="pos"):
        layering(np.zeros((3, 2)), 10.0, 1, min_spacing=1.0)
