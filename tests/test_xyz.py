"""Extended-XYZ snapshots: round trips through our reader and through ASE."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.errors import InputError
from susp_cli.io.xyz import SPECIES_LABELS, read_extxyz, write_extxyz

ase_io = pytest.importorskip("ase.io")


def _config(n, L, delta, seed):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, L, (n, 3))
    large = rng.random(n) < 0.4
    radius = np.where(large, delta, 1.0)
    return pos, radius, large.astype(int)


def test_ase_reads_frames_positions_radii_cell_and_lees_edwards_info(tmp_path):
    path = tmp_path / "snap.xyz"
    L = 23.7
    frames_in = []
    for k, strain in enumerate([0.0, 0.35, 1.2]):
        pos, radius, sp = _config(40, L, 4.0, k)
        offset = (strain * L) % L
        write_extxyz(path, pos, radius, L, strain, offset, sp, extra={"time": 0.1 * k, "eta_r": 12.5})
        frames_in.append((pos, radius, sp, strain, offset))

    atoms = ase_io.read(path, index=":")
    assert len(atoms) == 3
    for k, (a, (pos, radius, sp, strain, offset)) in enumerate(zip(atoms, frames_in)):
        np.testing.assert_allclose(a.positions, pos, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(a.arrays["radius"], radius, rtol=1e-12)
        np.testing.assert_allclose(a.cell[:], np.diag([L, L, L]), rtol=1e-12)
        assert tuple(a.pbc) == (True, True, True)
        assert a.info["strain"] == pytest.approx(strain, rel=1e-15)
        assert a.info["le_offset"] == pytest.approx(offset, rel=1e-15)
        assert a.info["time"] == pytest.approx(0.1 * k)
        assert a.get_chemical_symbols() == [SPECIES_LABELS[s] for s in sp]


def test_sheared_lattice_is_the_lees_edwards_cell(tmp_path):
    path = tmp_path / "sheared.xyz"
    pos, radius, sp = _config(10, 15.0, 2.0, 3)
    write_extxyz(path, pos, radius, 15.0, 0.4, 6.0, sp, sheared_lattice=True)
    a = ase_io.read(path)
    # second lattice vector (image at y + L) shifted by the offset in x
    np.testing.assert_allclose(a.cell[:], [[15, 0, 0], [6.0, 15, 0], [0, 0, 15]])
    fr = read_extxyz(path)[0]
    np.testing.assert_allclose(fr["lattice"], a.cell[:])
    assert fr["le_offset"] == 6.0 and fr["L"] == 15.0


@settings(max_examples=25, deadline=None)
@given(n=st.integers(1, 30), L=st.floats(1.0, 1e3), strain=st.floats(-50, 50),
       seed=st.integers(0, 2**31), delta=st.floats(1.0, 12.0))
def test_own_reader_round_trip(tmp_path_factory, n, L, strain, seed, delta):
    path = tmp_path_factory.mktemp("rt") / "f.xyz"
    pos, radius, sp = _config(n, L, delta, seed)
    offset = (strain * L) % L
    write_extxyz(path, pos, radius, L, strain, offset, sp, append=False)
    write_extxyz(path, pos[::-1], radius[::-1], L, strain + 1, offset, sp[::-1])
    fr = read_extxyz(path)
    assert len(fr) == 2
    np.testing.assert_allclose(fr[0]["pos"], pos, rtol=1e-11, atol=1e-11 * L)
    np.testing.assert_allclose(fr[1]["pos"], pos[::-1], rtol=1e-11, atol=1e-11 * L)
    np.testing.assert_allclose(fr[0]["radius"], radius, rtol=1e-11)
    np.testing.assert_array_equal(fr[0]["is_large"], sp.astype(bool))
    assert fr[0]["L"] == L and fr[0]["strain"] == strain and fr[1]["strain"] == strain + 1
    assert fr[0]["le_offset"] == offset


def test_append_false_truncates_and_string_labels_use_radii(tmp_path):
    path = tmp_path / "a.xyz"
    pos, radius, sp = _config(8, 10.0, 3.0, 1)
    for _ in range(3):
        write_extxyz(path, pos, radius, 10.0, 0.0, 0.0, sp)
    assert len(read_extxyz(path)) == 3
    labels = np.where(sp == 1, "B", "A")
    write_extxyz(path, pos, radius, 10.0, 0.0, 0.0, labels, append=False)
    fr = read_extxyz(path)
    assert len(fr) == 1
    assert list(fr[0]["species"]) == list(labels)
    np.testing.assert_array_equal(fr[0]["is_large"], radius > 1)


def test_each_frame_is_one_write(tmp_path, monkeypatch):
    import os

    calls = []
    real_write = os.write
    monkeypatch.setattr(os, "write", lambda fd, data: calls.append(len(data)) or real_write(fd, data))
    pos, radius, sp = _config(200, 30.0, 4.0, 2)
    write_extxyz(tmp_path / "w.xyz", pos, radius, 30.0, 1.0, 0.0, sp)
    assert len(calls) == 1 and calls[0] == (tmp_path / "w.xyz").stat().st_size


@pytest.mark.parametrize("kwargs, match", [
    ({"pos": np.zeros((3, 2))}, "pos"),
    ({"radius": np.ones(2)}, "radius"),
    ({"radius": -np.ones(3)}, "radius"),
    ({"species": np.array([0, 1, 2])}, "species"),
    ({"species": np.array(["a b", "c", "d"])}, "species"),
    ({"L": 0.0}, "L"),
    ({"strain": float("nan")}, "strain"),
    ({"extra": {"strain": 1.0}}, "reserved"),
    ({"extra": {"bad key": 1.0}}, "key"),
    ({"extra": {"obj": object()}}, "unsupported"),
])
def test_bad_input_raises_input_error(tmp_path, kwargs, match):
    args = {"pos": np.zeros((3, 3)), "radius": np.ones(3), "L": 5.0, "strain": 0.0, "le_offset": 0.0,
            "species": np.array([0, 0, 1])}
    args.update(kwargs)
    path = tmp_path / "bad.xyz"
    with pytest.raises(InputError, match=match):
        write_extxyz(path, **args)
    assert not path.exists()


def test_truncated_file_is_reported(tmp_path):
    path = tmp_path / "t.xyz"
    pos, radius, sp = _config(5, 10.0, 2.0, 0)
    write_extxyz(path, pos, radius, 10.0, 0.0, 0.0, sp)
    write_extxyz(path, pos, radius, 10.0, 0.1, 1.0, sp)
    text = path.read_text().splitlines()
    path.write_text("\n".join(text[:-2]) + "\n")
    with pytest.raises(InputError, match="frame 1 .* truncated"):
        read_extxyz(path)
    with pytest.raises(InputError, match="no such file"):
        read_extxyz(tmp_path / "nope.xyz")
