"""FactorReuseSolver: solves with a stale factor by PCG, to the same residual.

- against dense solves, for a sequence of slowly changing SPD matrices, with
  a change of pattern in between (hypothesis over seeds and drift);
- the factor is reused (fewer factorizations than steps) and renewed as it
  ages, and a backend that reports no cost factorizes every step;
- a matrix that is not positive definite is refused even with a stale factor;
- in the engine: the trajectory of the direct solves to solver tolerance, and
  a run resumed from a checkpoint continues bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.sim import solver as S
from susp_cli.sim.solver import FactorReuseSolver, SolverError

pytestmark = pytest.mark.skipif("pardiso32" not in S.available_backends(), reason="needs MKL PARDISO")

N = 600  # dense enough that a factorization costs many solves (F >= REUSE_MIN_FACTOR_COST)


def spd(rng, n=N, density=0.25):
    """A random sparse SPD matrix: B B^T over a random pattern plus a diagonal
    spread over three decades, as drag and lubrication give."""
    B = sp.random(n, n, density=density / 8, random_state=rng, format="csr")
    A = (B @ B.T + sp.diags(10.0 ** rng.uniform(0, 3, n))).tocsr()
    A.sort_indices()
    return A


def drifted(A, rng, drift):
    """The same pattern with every value moved by a relative ``drift``,
    symmetric and still SPD (as the next time step's matrix)."""
    D = A.copy()
    noise = sp.triu(A, k=1).tocsr()
    noise.data = noise.data * rng.uniform(-drift, drift, noise.nnz)
    D = D + noise + noise.T
    D = D + sp.diags(np.abs(noise).sum(axis=1).A1 + np.abs(noise).sum(axis=0).A1)  # keep it SPD
    D = D.tocsr()
    D.sort_indices()
    return D


def upper_parts(A):
    U = sp.triu(A, format="csr")
    U.sort_indices()
    return U.indptr.astype(np.int64), U.indices.astype(np.int64), U.data.copy()


def started(seed, n=N, backend="pardiso32"):
    """A random SPD matrix and a solver with its pattern set."""
    rng = np.random.default_rng(seed)
    A = spd(rng, n=n)
    solver = FactorReuseSolver(backend, threads=1)
    ip, ix, _ = upper_parts(A)
    solver.set_pattern(ip, ix, n)
    return rng, A, solver


def drift_and_solve(solver, A, rng, drift):
    """The next step: A drifted, factorized (or not) and solved for one
    right-hand side.  Returns (A, relative residual)."""
    A = drifted(A, rng, drift)
    solver.factorize(upper_parts(A)[2])
    b = rng.standard_normal(A.shape[0])
    x = solver.solve(b)
    return A, relres(A, x[:, None], b[:, None])[0]


def relres(A, x, b):
    return np.linalg.norm(A @ x - b, axis=0) / np.linalg.norm(b, axis=0)


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), drift=st.sampled_from([1e-4, 1e-3, 1e-2]))
def test_stale_factor_solves_every_step_to_rtol(seed, drift):
    rng, A, solver = started(seed)
    for step in range(12):
        if step == 6:  # a neighbour-list rebuild: a new pattern, the factor kept
            A = A + sp.diags(np.full(N - 1, 1e-3), 1) + sp.diags(np.full(N - 1, 1e-3), -1)
            A = A.tocsr()
            A.sort_indices()
            ip, ix, data = upper_parts(A)
            solver.set_pattern(ip, ix, N)
        else:
            A = drifted(A, rng, drift)
            ip, ix, data = upper_parts(A)
        solver.factorize(data)
        b = rng.standard_normal((N, 2))
        x = solver.solve(b)
        assert np.all(relres(A, x, b) <= S.RTOL_SINGLE), (step, relres(A, x, b))
        exact = np.linalg.solve(A.toarray(), b)
        # error bound: cond(A) x residual; the diagonal spans 1e3
        np.testing.assert_allclose(x, exact, rtol=0, atol=1e3 * S.RTOL_SINGLE * np.abs(exact).max())
    # the point of it: most steps used the stale factor
    assert solver.factorizations < 12 / 2


def test_the_factor_is_renewed_as_it_ages_and_a_large_change_forces_it():
    rng, A, solver = started(7)
    for _ in range(40):
        A, res = drift_and_solve(solver, A, rng, 2e-2)
        assert res <= S.RTOL_SINGLE
    # renewed several times, but not every step, and always in time: no
    # solve had to be given up for a fresh factor
    assert 2 < solver.factorizations < 30
    assert solver.abandoned == 0
    # a matrix far from the factor's: solved with a fresh factor in that step
    before = solver.factorizations
    A2 = spd(np.random.default_rng(99))
    A2 = (A2 + sp.csr_matrix((np.zeros(A.nnz), A.nonzero()), shape=A.shape)).tocsr()  # A's pattern and more
    A2 = A2 + sp.csr_matrix(A.shape)
    ip2, ix2, data2 = upper_parts(A2)
    solver.set_pattern(ip2, ix2, N)
    solver.factorize(data2)
    b = rng.standard_normal((N, 2))
    x = solver.solve(b)
    assert np.all(relres(A2, x, b) <= S.RTOL_SINGLE)
    assert solver.factorizations == before + 1 and solver.abandoned == 1


def test_without_a_reported_cost_every_step_is_factorized():
    if "superlu" not in S.available_backends():
        pytest.skip("needs scipy's superlu")
    rng, A, solver = started(3, n=120, backend="superlu")
    for _ in range(5):
        A, res = drift_and_solve(solver, A, rng, 1e-3)
        assert res < 1e-10
    assert solver.factorizations == 5 and solver.iterations == 0


def test_a_matrix_that_is_not_positive_definite_is_refused_with_a_stale_factor():
    rng, A, solver = started(11)
    for _ in range(3):
        A, res = drift_and_solve(solver, A, rng, 1e-3)
        assert res <= S.RTOL_SINGLE
    assert solver.factorizations == 1  # the factor is stale from here on
    bad = A - sp.diags(np.where(np.arange(N) == 5, 2.0 * A.diagonal().max() * N, 0.0))
    ip, ix, data = upper_parts(bad.tocsr())
    with pytest.raises(SolverError):
        solver.factorize(data)
        solver.solve(rng.standard_normal((N, 2)))


def _engine_params(**kw):
    from susp_cli.sim.params import SimParams

    base = dict(delta=1.4, alpha=0.5, phi=0.55, stress=10.0, n_particles=300, seed=3, strain=0.06,
                transient_strain=0.02, kn=2000.0, output_interval=0.01, checkpoint_interval=0.03)
    base.update(kw)
    return SimParams(**base)


def test_engine_with_reuse_follows_the_direct_trajectory():
    from susp_cli.sim.engine import Simulation

    p = _engine_params()
    direct = Simulation(p, solver="pardiso32", solver_threads=1, factor_reuse=False)
    reuse = Simulation(p, solver="pardiso32", solver_threads=1, factor_reuse=True)
    for _ in range(80):
        direct.step()
        reuse.step()
        assert reuse.last_shear_rate == pytest.approx(direct.last_shear_rate, rel=1e-3)
    assert reuse.solver.factorizations < 40  # it did reuse, and says so
    assert "factor reused" in reuse.solver.provenance and reuse.solver.provenance.startswith("pardiso32")
    # both are the same trajectory to the solver's tolerance
    assert np.abs(reuse.s.pos - direct.s.pos).max() < 1e-4


def test_engine_with_reuse_resumes_bit_for_bit(tmp_path):
    from susp_cli import jobrun
    from susp_cli.sim.engine import Simulation

    p = _engine_params()
    whole = Simulation(p, solver="pardiso32", solver_threads=1, factor_reuse=True)
    saved = {}

    def keep_first(state):
        if not saved:
            jobrun.save_checkpoint(tmp_path / "ck", p, state)
            saved["strain"] = state.strain

    final = whole.run(checkpoint=keep_first)
    assert saved and whole.solver.factorizations < final.step / 2
    state = jobrun.load_checkpoint(tmp_path / "ck", p)
    resumed = Simulation(p, state=state, solver="pardiso32", solver_threads=1, factor_reuse=True).run()
    np.testing.assert_array_equal(resumed.pos, final.pos)
    np.testing.assert_array_equal(resumed.samples, final.samples)
