"""The shear-following rebuild test never lets a pair go missing."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.sim.box import le_offset, wrap_positions
from susp_cli.sim.neighbors import needs_rebuild_sheared, neighbor_pairs, pair_cutoff


@given(seed=st.integers(0, 10_000), delta=st.floats(1.0, 4.0), strain0=st.floats(0.0, 5.0),
       dstrain=st.floats(0.0, 0.1), move=st.floats(0.0, 0.1), skin=st.floats(0.05, 0.8))
@settings(max_examples=150, deadline=None)
def test_no_missed_pair_while_criterion_is_false(seed, delta, strain0, dstrain, move, skin):
    rng = np.random.default_rng(seed)
    n = 200
    radius = np.where(rng.random(n) < 0.7, 1.0, delta)
    L = 4.0 * delta + 9.0
    pos = rng.uniform(0, L, (n, 3))
    gap_factor = 0.5
    off0 = le_offset(strain0, L)
    pi, pj = neighbor_pairs(pos, radius, L, off0, gap_factor, skin)
    listed = set(zip(pi.tolist(), pj.tolist()))
    # affine shear by dstrain (x += dstrain * y, images follow through the offset) plus non-affine moves
    na = rng.normal(size=(n, 3))
    na *= move / max(np.linalg.norm(na, axis=1).max(), 1e-12) * rng.random(n)[:, None]
    new = pos.copy()
    new[:, 0] += dstrain * pos[:, 1]
    new += na
    off1 = le_offset(strain0 + dstrain, L)
    wrap_positions(new, L, off1)
    rc_max = pair_cutoff(delta, delta, gap_factor, 0.0)
    if needs_rebuild_sheared(na, dstrain, rc_max, skin):
        return
    qi, qj = neighbor_pairs(new, radius, L, off1, gap_factor, 0.0)
    missing = set(zip(qi.tolist(), qj.tolist())) - listed
    assert not missing


def test_large_moves_or_strains_trigger_a_rebuild():
    na = np.zeros((5, 3))
    assert not needs_rebuild_sheared(na, 0.0, 10.0, 0.1)
    assert needs_rebuild_sheared(na, 0.011, 10.0, 0.1)  # 0.011 * 10 > 0.1
    na[0, 0] = 0.06
    na[1, 1] = 0.05
    assert needs_rebuild_sheared(na, 0.0, 10.0, 0.1)
