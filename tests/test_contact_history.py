"""A contact keeps its tangential spring however the pair list around it changes.

LF_DEM (00fa7cc0) loses it: removing an interaction copies the last one into
the hole, and the copy re-activates its contact with a zero spring
(benchmarks/README.md, "LF_DEM loses tangential springs"; issue 14).  The
same kind of slip in susp would sit in the rebuild of the neighbour list,
where ``_carry_springs`` moves every stretch to its pair's new index:

* the stretches follow their pairs through any removal and addition of
  pairs (brute force over a dict, hypothesis);
* a dense frictional run gives the same trajectory whether its pair list is
  rebuilt often (a thin skin: pairs come and go every few steps) or rarely:
  pairs past the lubrication range add nothing, so only the bookkeeping
  differs.
"""

import numpy as np
from hypothesis import given, settings, strategies as st

from susp_cli.sim.engine import SAMPLE_FIELDS, Simulation, _carry_springs
from susp_cli.sim.params import SimParams
from susp_cli.sim.solver import double_precision_backend


def _sorted_pairs(pairs):
    pairs = sorted(pairs)
    return (np.array([p[0] for p in pairs], np.int64), np.array([p[1] for p in pairs], np.int64))


# i < j built, not filtered (filtering half the draws trips hypothesis's health check)
pair = st.integers(0, 29).flatmap(lambda i: st.tuples(st.just(i), st.integers(i + 1, 30)))


@settings(max_examples=200, deadline=None)
@given(old=st.sets(pair, max_size=60), removed=st.sets(pair, max_size=60), added=st.sets(pair, max_size=60),
       seed=st.integers(0, 2 ** 31))
def test_springs_follow_their_pairs_through_any_change_of_the_list(old, removed, added, seed):
    new = (old - removed) | added
    oi, oj = _sorted_pairs(old)
    ni, nj = _sorted_pairs(new)
    old_ut = np.random.default_rng(seed).normal(size=(len(oi), 3))
    new_ut = np.full((len(ni), 3), np.nan)
    _carry_springs(oi, oj, old_ut, ni, nj, new_ut)
    kept = {(int(i), int(j)): u for i, j, u in zip(oi, oj, old_ut)}
    for b, (i, j) in enumerate(zip(ni, nj)):
        expected = kept.get((int(i), int(j)), np.zeros(3))
        np.testing.assert_array_equal(new_ut[b], expected)


def _dense_run(skin):
    p = SimParams(delta=1.4, alpha=0.5, phi=0.52, stress=100.0, n_particles=60, seed=5, kn=1e4,
                  strain=0.3, transient_strain=0.1, output_interval=0.01, checkpoint_interval=10.0,
                  neighbor_skin=skin)
    sim = Simulation(p, solver=double_precision_backend(), factor_reuse=False, solver_threads=1)
    st_ = sim.run()
    return sim, st_


def test_a_dense_run_does_not_depend_on_how_often_its_pair_list_is_rebuilt():
    thin, st_thin = _dense_run(0.02)
    thick, st_thick = _dense_run(1.0)
    # the two really differ in bookkeeping: many rebuilds against a few
    assert thin.profile["rebuilds"] >= 5 * max(thick.profile["rebuilds"], 1)
    # and springs matter here: most contacts are frictional and stretched
    col = SAMPLE_FIELDS.index
    assert np.mean(st_thin.samples[:, col("frictional_fraction")]) > 0.5
    assert np.abs(st_thin.ut).max() > 0.0
    eta_thin = st_thin.samples[:, col("eta_r")]
    eta_thick = st_thick.samples[:, col("eta_r")]
    # round-off apart (4e-13 measured): the sparse patterns differ
    np.testing.assert_allclose(eta_thin, eta_thick, rtol=1e-9)
    np.testing.assert_allclose(st_thin.pos, st_thick.pos, rtol=0, atol=1e-9)
