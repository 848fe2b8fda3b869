"""Tests of susp_cli.sim.solver.SPDSolver: every importable backend against
scipy's spsolve on random block-sparse SPD systems, pattern reuse, shapes,
errors and the "auto" fallback."""

from __future__ import annotations

import builtins

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.sim import solver as S
from susp_cli.sim.solver import SPDSolver, SolverError

AVAILABLE = S.available_backends()
DIRECT = [b for b in AVAILABLE if b != "cg"]


def res_tol(backend: str) -> float:
    """Relative residual a backend promises: its refinement target for the
    single-precision PARDISO, round-off level for the double-precision ones."""
    return S.RTOL_SINGLE if backend == "pardiso32" else 1e-10


def block_spd(n_particles: int, n_pairs: int, rng, stiff: float = 1e3):
    """Random 6x6-block-sparse SPD matrix like a resistance matrix: a PSD
    12x12 pair matrix (eigenvalues up to `stiff`, as a lubrication singularity)
    per random pair, plus a positive diagonal drag. Returns the pair list and
    the full symmetric CSR with dense 6x6 blocks on the block pattern."""
    pairs = set()
    while len(pairs) < n_pairs:
        i, j = sorted(rng.choice(n_particles, 2, replace=False))
        pairs.add((int(i), int(j)))
    pairs = sorted(pairs)
    return pairs, block_values(n_particles, pairs, rng, stiff)


def block_values(n_particles, pairs, rng, stiff=1e3):
    n = 6 * n_particles
    A = sp.lil_matrix((n, n))
    drag = rng.uniform(0.5, 4.0, n_particles)
    dense = np.zeros((n, n))
    dense[np.arange(n), np.arange(n)] = np.repeat(drag, 6)
    for i, j in pairs:
        Q, _ = np.linalg.qr(rng.standard_normal((12, 12)))
        lam = np.concatenate([[stiff * rng.uniform(0.1, 1)], rng.uniform(0, 10, 11)])
        M = (Q * lam) @ Q.T
        idx = np.concatenate([6 * i + np.arange(6), 6 * j + np.arange(6)])
        dense[np.ix_(idx, idx)] += M
    # Keep the full block pattern even where a value happens to be zero.
    mask = np.zeros((n_particles, n_particles), bool)
    mask[np.arange(n_particles), np.arange(n_particles)] = True
    for i, j in pairs:
        mask[i, j] = mask[j, i] = True
    mask = np.kron(mask, np.ones((6, 6), bool))
    r, c = np.nonzero(mask)
    A = sp.csr_matrix((dense[r, c], (r, c)), shape=(n, n))
    A.sort_indices()
    return A


def upper(A: sp.csr_matrix) -> sp.csr_matrix:
    U = sp.triu(A, format="csr")
    U.sort_indices()
    return U


def reference(A, b):
    return spla.spsolve(A.tocsc(), b)


def relres(A, x, b):
    r = A @ x - b
    return np.linalg.norm(r) / np.linalg.norm(b)


@pytest.mark.parametrize("backend", AVAILABLE)
def test_backend_solves_block_spd_against_spsolve(backend):
    rng = np.random.default_rng(1)
    pairs, A = block_spd(40, 120, rng)
    U = upper(A)
    s = SPDSolver(backend)
    assert s.name == backend
    s.set_pattern(U.indptr, U.indices, A.shape[0])
    s.factorize(U.data)
    b = rng.standard_normal(A.shape[0])
    x = s.solve(b)
    x_ref = reference(A, b)
    assert relres(A, x, b) < res_tol(backend)
    # The lubrication-like stiffness makes cond(A) ~ 1e4; 1e-10 residual => ~1e-6 error.
    assert np.linalg.norm(x - x_ref) / np.linalg.norm(x_ref) < 1e-6


@pytest.mark.parametrize("backend", AVAILABLE)
def test_pattern_reuse_with_new_values(backend):
    """One set_pattern, several factorize calls with different values."""
    rng = np.random.default_rng(2)
    pairs, A0 = block_spd(30, 80, rng)
    U0 = upper(A0)
    s = SPDSolver(backend)
    s.set_pattern(U0.indptr, U0.indices, A0.shape[0])
    for step in range(4):
        A = block_values(30, pairs, rng, stiff=10.0 ** (step + 1))
        U = upper(A)
        assert np.array_equal(U.indices, U0.indices) and np.array_equal(U.indptr, U0.indptr)
        s.factorize(U.data)
        b = rng.standard_normal((A.shape[0], 2))
        x = s.solve(b)
        for k in range(2):
            assert relres(A, x[:, k], b[:, k]) < res_tol(backend)


@pytest.mark.parametrize("backend", AVAILABLE)
def test_new_pattern_after_rebuild(backend):
    """set_pattern again with another pair list (neighbour-list rebuild) and size."""
    rng = np.random.default_rng(3)
    s = SPDSolver(backend)
    for n_particles, n_pairs in ((20, 40), (25, 70), (20, 10)):
        _, A = block_spd(n_particles, n_pairs, rng)
        U = upper(A)
        s.set_pattern(U.indptr, U.indices, A.shape[0])
        s.factorize(U.data)
        b = rng.standard_normal(A.shape[0])
        assert relres(A, s.solve(b), b) < res_tol(backend)


@pytest.mark.parametrize("backend", AVAILABLE)
def test_multi_rhs_shapes(backend):
    rng = np.random.default_rng(4)
    _, A = block_spd(15, 30, rng)
    U = upper(A)
    s = SPDSolver(backend)
    s.set_pattern(U.indptr, U.indices, A.shape[0])
    s.factorize(U.data)
    n = A.shape[0]
    b1 = rng.standard_normal(n)
    x1 = s.solve(b1)
    assert x1.shape == (n,)
    for k in (1, 2, 5):
        B = rng.standard_normal((n, k))
        X = s.solve(B)
        assert X.shape == (n, k)
        for c in range(k):
            assert relres(A, X[:, c], B[:, c]) < res_tol(backend)
    # A Fortran-ordered or non-contiguous right-hand side gives the same answer.
    B = np.asfortranarray(rng.standard_normal((n, 2)))
    assert np.allclose(s.solve(B), s.solve(np.ascontiguousarray(B)), rtol=1e-8, atol=1e-12)
    assert np.allclose(s.solve(B[:, 1]), s.solve(np.ascontiguousarray(B[:, 1])), rtol=1e-8, atol=1e-12)
    # The input is not modified.
    B0 = B.copy()
    s.solve(B)
    assert np.array_equal(B, B0)


@settings(max_examples=15, deadline=None)
@given(n_particles=st.integers(2, 12), density=st.floats(0.0, 1.0), seed=st.integers(0, 2**31))
def test_direct_backends_agree_property(n_particles, density, seed):
    """Any block pattern (from no pairs to all pairs): all direct backends agree."""
    rng = np.random.default_rng(seed)
    n_pairs = int(density * n_particles * (n_particles - 1) / 2)
    _, A = block_spd(n_particles, n_pairs, rng)
    U = upper(A)
    b = rng.standard_normal((A.shape[0], 2))
    x_ref = np.column_stack([reference(A, b[:, k]) for k in range(2)])
    for backend in DIRECT:
        s = SPDSolver(backend)
        s.set_pattern(U.indptr, U.indices, A.shape[0])
        s.factorize(U.data)
        x = s.solve(b)
        if backend == "pardiso32":  # agrees to its residual target, not to round-off
            assert all(relres(A, x[:, k], b[:, k]) < S.RTOL_SINGLE for k in range(2))
            continue
        assert np.allclose(x, x_ref, rtol=1e-7, atol=1e-9 * np.abs(x_ref).max()), backend


def test_cg_warm_start_needs_fewer_iterations():
    """Warm start: solving a slightly perturbed system from the previous
    solution takes fewer iterations than from zero."""
    rng = np.random.default_rng(5)
    pairs, A = block_spd(40, 100, rng)
    U = upper(A)
    b = rng.standard_normal(A.shape[0])
    s = SPDSolver("cg")
    s.set_pattern(U.indptr, U.indices, A.shape[0])
    s.factorize(U.data)
    s.solve(b)
    cold = s.backend.iterations[0]
    U2 = U.copy()
    U2.data = U.data * (1 + 1e-6 * rng.standard_normal(U.nnz))
    s.factorize(U2.data)
    x = s.solve(b)
    warm = s.backend.iterations[0]
    assert cold > 0 and warm < cold
    A2 = U2 + sp.triu(U2, 1).T
    assert relres(A2, x, b) < 1e-10


@pytest.mark.parametrize("backend", DIRECT)
def test_not_positive_definite_raises(backend):
    """Indefinite or negative definite matrices are reported (SolverError at
    factorize, or at the latest at solve), never returned as a solution."""
    rng = np.random.default_rng(7)
    _, A = block_spd(8, 12, rng)
    shift = np.linalg.eigvalsh(A.toarray())[2] + 1e-3  # two negative eigenvalues after the shift
    cases = [sp.csr_matrix(-np.eye(12)), (A - shift * sp.eye(A.shape[0])).tocsr()]
    for M in cases:
        M.sort_indices()
        U = upper(M)
        s = SPDSolver(backend)
        s.set_pattern(U.indptr, U.indices, M.shape[0])
        with pytest.raises(SolverError):
            s.factorize(U.data)
            s.solve(np.ones(M.shape[0]))
        # A failed factorization is not kept for later solves.
        if not s._factored:
            with pytest.raises(SolverError):
                s.solve(np.ones(M.shape[0]))


def test_misuse_errors():
    s = SPDSolver("superlu")
    with pytest.raises(SolverError):
        s.factorize(np.ones(3))
    with pytest.raises(ValueError, match="backend"):
        SPDSolver("nosuch")
    U = upper(sp.csr_matrix(np.eye(6) * 2.0))
    with pytest.raises(ValueError, match="indptr"):
        s.set_pattern(U.indptr[:-1], U.indices, 6)
    with pytest.raises(ValueError, match="upper triangle"):
        s.set_pattern(np.array([0, 1, 2]), np.array([0, 0]), 2)
    with pytest.raises(ValueError, match="sorted"):
        s.set_pattern(np.array([0, 2, 3]), np.array([1, 0, 1]), 2)
    with pytest.raises(ValueError, match="diagonal"):
        s.set_pattern(np.array([0, 1, 2]), np.array([1, 1]), 2)
    s.set_pattern(U.indptr, U.indices, 6)
    with pytest.raises(ValueError, match="data"):
        s.factorize(np.ones(5))
    s.factorize(U.data)
    with pytest.raises(ValueError, match="b must"):
        s.solve(np.ones(5))
    assert np.allclose(s.solve(np.ones(6)), 0.5)


@pytest.mark.filterwarnings("ignore:solver auto:RuntimeWarning")  # the fallback's notice (tests/test_install.py)
def test_auto_picks_first_importable(monkeypatch):
    """With the faster backends' packages missing, "auto" falls back in AUTO_ORDER,
    down to scipy's SuperLU, and still solves correctly."""
    real_import = builtins.__import__
    blocked = set()

    def fake_import(name, *args, **kwargs):
        if name.split(".")[0] in blocked:
            raise ImportError(f"No module named {name!r} (blocked by test)")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake_import)
    rng = np.random.default_rng(6)
    _, A = block_spd(10, 20, rng)
    U = upper(A)
    b = rng.standard_normal(A.shape[0])
    modules = {"pardiso32": "pypardiso", "pardiso": "pypardiso", "cholmod": "cvxopt", "cholespy": "cholespy",
               "qdldl": "qdldl"}
    for name in S.AUTO_ORDER:
        s = SPDSolver("auto")
        # The first backend whose package is not blocked and that is installed here wins.
        first = next(c for c in S.AUTO_ORDER if c in AVAILABLE and modules.get(c) not in blocked)
        assert s.name == first
        s.set_pattern(U.indptr, U.indices, A.shape[0])
        s.factorize(U.data)
        assert relres(A, s.solve(b), b) < res_tol(s.name)
        if name in modules:
            blocked.add(modules[name])
    assert s.name == "superlu"
    with pytest.raises(ImportError):
        SPDSolver("cholespy")



@pytest.mark.skipif("pardiso32" not in AVAILABLE, reason="MKL PARDISO not installed")
def test_single_precision_pardiso_refines_and_falls_back():
    """pardiso32: the single-precision solve alone is good to ~1e-6; asked for
    a tighter residual it refines in double precision (iterations counted)
    and reaches it; on a matrix too ill-conditioned for single precision
    (cond 1e9) the step is solved in double precision instead."""
    rng = np.random.default_rng(11)
    _, A = block_spd(30, 80, rng)
    U = upper(A)
    b = rng.standard_normal((A.shape[0], 2))
    s = SPDSolver("pardiso32")
    be = s.backend
    be.rtol = 1e-13
    s.set_pattern(U.indptr, U.indices, A.shape[0])
    s.factorize(U.data)
    x = s.solve(b)
    assert be.refinements >= 1 and be.fallbacks == 0
    assert all(relres(A, x[:, k], b[:, k]) < 1e-13 for k in range(2))
    # ill-conditioned (cond 1e9, beyond single precision, not double): Q diag(d) Q^T, dense
    n = 12
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    M = (q * np.logspace(0, 9, n)) @ q.T
    M = 0.5 * (M + M.T)
    Uf = sp.csr_matrix(np.triu(M))
    Uf.sort_indices()
    s2 = SPDSolver("pardiso32")
    s2.backend.rtol = 1e-6
    s2.set_pattern(Uf.indptr, Uf.indices, n)
    s2.factorize(Uf.data)
    bb = rng.standard_normal(n)
    xx = s2.solve(bb)
    assert s2.backend.fallbacks == 1
    assert np.linalg.norm(M @ xx - bb) < 1e-6 * np.linalg.norm(bb)


@pytest.mark.skipif("pardiso32" not in AVAILABLE, reason="MKL PARDISO not installed")
def test_single_precision_pardiso_checks_its_residual_by_sampling():
    """The residual is checked on the first solve of a pattern and every
    VERIFY_EVERY-th one; a check that needs refinement makes the next
    VERIFY_EVERY solves checked too, and every checked solve meets rtol."""
    rng = np.random.default_rng(3)
    _, A = block_spd(20, 50, rng)
    U = upper(A)
    s = SPDSolver("pardiso32")
    be = s.backend
    checked = []
    real = S.upper_residual

    def spy(*args):
        checked.append(be._solves)
        return real(*args)

    import unittest.mock as um
    with um.patch.object(S, "upper_residual", spy):
        s.set_pattern(U.indptr, U.indices, A.shape[0])
        s.factorize(U.data)
        for _ in range(2 * be.VERIFY_EVERY + 1):
            s.solve(rng.standard_normal(A.shape[0]))
        assert sorted(set(checked)) == [1, 1 + be.VERIFY_EVERY, 1 + 2 * be.VERIFY_EVERY]
        checked.clear()
        be.rtol = 1e-14  # the next checked solve refines, then every solve is checked
        for _ in range(2 * be.VERIFY_EVERY):
            b = rng.standard_normal(A.shape[0])
            x = s.solve(b)
        assert len(set(checked)) >= be.VERIFY_EVERY


def test_pypardiso_is_pointed_at_the_wheels_mkl_rt_and_a_users_choice_is_kept(monkeypatch):
    """The mkl wheel's mkl_rt is handed to pypardiso directly (its own search globs all of
    sys.prefix, ~1.5 s per job process); a PYPARDISO_MKL_RT the user set is left alone."""
    import os
    import sys
    from pathlib import Path

    pytest.importorskip("pypardiso")
    monkeypatch.delenv("PYPARDISO_MKL_RT", raising=False)
    S._point_pypardiso_at_mkl_rt()
    found = os.environ.get("PYPARDISO_MKL_RT")
    wheel = sorted(Path(sys.prefix).glob("lib/libmkl_rt.so*")) + sorted(Path(sys.prefix).glob("lib/libmkl_rt*.dylib"))
    if not wheel:
        pytest.skip("mkl_rt is not where the mkl wheel puts it (pypardiso's own search finds it)")
    assert found and Path(found).is_file() and Path(found).resolve().is_relative_to(Path(sys.prefix).resolve())
    monkeypatch.setenv("PYPARDISO_MKL_RT", "/the/users/libmkl_rt.so")
    S._point_pypardiso_at_mkl_rt()
    assert os.environ["PYPARDISO_MKL_RT"] == "/the/users/libmkl_rt.so"
