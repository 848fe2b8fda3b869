"""The lubrication of an overlapping pair is its contact dashpot.

With the resistance held at its xi = 0 value, an overlapping pair (h < 0) is
a dashpot on the pair's motion relative to the imposed strain, taken at the
pair's actual separation r < a_i + a_j. Three exact identities follow. Each is
checked through the engine's own kernels (``assemble``, ``hydro_stresslets``),
for any sizes, overlap and orientation:

1. The strain forcing is minus the pair resistance times the strain's affine
   velocities: ``F_E = -R U_E``. A pair moving with the strain feels no force.
2. Reciprocity holds: ``S(U):E = -U . F_E``.
3. The rate stresslet is the dissipation of that motion: ``E:M:E = U_E R U_E``.

Before the fix the forcing was evaluated at the contact distance
``a_i + a_j``. It then exceeded ``R U_E`` by ``|h|/(a_i + a_j)``, which acts as a
spurious repulsion of order ``rate |h| / delta_lub``. In a sheared two-sphere
collision, susp's overlaps relaxed about 2.5 times faster than LF_DEM's
(benchmarks/lfdem_compare.py --collision).
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.sim.assembly import assemble, build_pattern, constants_table, pair_geometry
from susp_cli.sim.lubrication import XY
from susp_cli.sim.stress import hydro_stresslets

SIZES = st.sampled_from([(1.0, 1.0), (1.0, 4.0), (4.0, 1.0), (2.5, 4.0), (1.0, 12.0)])
E_HAT = np.array([[0.0, 0.5, 0.0], [0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])  # simple shear, unit rate


def _pair(a0, a1, h, n):
    """The engine's arrays for one pair at surface gap h along unit vector n."""
    L = 20.0 * (a0 + a1)
    r = a0 + a1 + h
    pos = np.array([[0.5 * L] * 3, [0.5 * L] * 3]) + np.array([np.zeros(3), r * n])
    radius = np.array([a0, a1])
    sizes, species = np.unique(radius, return_inverse=True)
    pi, pj = np.array([0], np.int64), np.array([1], np.int64)
    nvec, dist, gap, img = np.zeros((1, 3)), np.zeros(1), np.zeros(1), np.zeros(1, np.int64)
    pair_geometry(pos, radius, L, 0.0, pi, pj, nvec, dist, gap, img)
    indptr, indices, diag_ptr, pair_ptr = build_pattern(2, pi, pj)
    data, b = np.zeros(len(indices)), np.zeros(12)
    lub, loglub, active, scale = np.zeros(1), np.zeros(1), np.zeros(1, np.bool_), np.zeros(1)
    consts = constants_table(*sizes)
    species = species.astype(np.int64)
    assemble(radius, species, pi, pj, nvec, gap, consts, 0.5, 1e-3, diag_ptr, pair_ptr, data, b, lub, loglub,
             active, scale)
    import scipy.sparse as sp

    upper = sp.csr_matrix((data, indices, indptr), shape=(12, 12)).toarray()
    R = upper + np.triu(upper, 1).T
    R[np.diag_indices(12)] -= np.repeat([[a0] * 3 + [4.0 / 3.0 * a0 ** 3] * 3,
                                        [a1] * 3 + [4.0 / 3.0 * a1 ** 3] * 3], 1, axis=0).ravel()  # pair part only
    U_E = np.zeros(12)
    U_E[6:9] = E_HAT @ (dist[0] * nvec[0])  # the strain's affine velocities (particle 0 at the origin)
    return dict(R=R, b=b, U_E=U_E, nvec=nvec, lub=lub, loglub=loglub, active=active, species=species,
                consts=consts, scale=scale, gap=gap)


def _stresslets(d, vel_contact):
    out_r, out_c = np.zeros((6, 6)), np.zeros((6, 6))
    hydro_stresslets(np.array([0], np.int64), np.array([1], np.int64), d["nvec"], d["lub"], d["loglub"],
                     d["active"], d["species"], d["consts"], np.array([0], np.int64), np.zeros(12),
                     np.asarray(vel_contact, float), out_r, out_c, d["scale"])
    return out_r[0], out_c[0]


unit = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
    lambda v: 0.1 < math.sqrt(sum(x * x for x in v)))


@given(SIZES, st.floats(0.001, 0.2), unit)
@settings(max_examples=80, deadline=None)
def test_an_overlapping_pair_moving_with_the_strain_feels_no_force(sizes, overlap, v):
    """F_E = -R U_E to round-off for h < 0. Fails if the forcing is taken at the contact distance."""
    a0, a1 = sizes
    n = np.array(v) / np.linalg.norm(v)
    d = _pair(a0, a1, -overlap * 0.5 * (a0 + a1), n)
    assert d["gap"][0] < 0 and d["active"][0]
    resid = d["b"] + d["R"] @ d["U_E"]
    assert np.abs(resid).max() <= 1e-12 * np.abs(d["b"]).max()


@given(SIZES, st.floats(0.001, 0.2), unit, st.integers(0, 2 ** 31 - 1))
@settings(max_examples=80, deadline=None)
def test_contact_stresslets_are_the_transpose_of_the_forcing_and_dissipate(sizes, overlap, v, seed):
    """Reciprocity S(U):E = -U . F_E and power E:M:E = U_E R U_E for an overlapping pair
    (E:S = S_xy for the unit simple shear). Fail if the G/H stresslets or M miss the contact scale."""
    a0, a1 = sizes
    n = np.array(v) / np.linalg.norm(v)
    d = _pair(a0, a1, -overlap * 0.5 * (a0 + a1), n)
    U = np.random.default_rng(seed).normal(size=12)
    s_rate, s_con = _stresslets(d, U)
    fe = d["b"]
    scale_u = float(np.abs(U * fe).sum())
    assert abs(s_con[XY] - (-(U @ fe))) <= 1e-11 * scale_u
    diss = float(d["U_E"] @ d["R"] @ d["U_E"])  # 0 when n lies along the vorticity
    assert abs(s_rate[XY] - diss) <= 1e-11 * (diss + np.abs(d["R"]).max() * (a0 + a1) ** 2)


def test_apart_the_pair_keeps_the_jeffrey_onishi_forcing():
    """At h > 0 nothing changes: the forcing is the JO strain functions' (scale 1)."""
    d = _pair(1.0, 4.0, 0.02, np.array([1.0, -1.0, 0.3]) / math.sqrt(2.09))
    assert d["scale"][0] == 1.0
    resid = d["b"] + d["R"] @ d["U_E"]
    assert np.abs(resid).max() > 1e-6 * np.abs(d["b"]).max()  # the JO functions' O(h) difference remains
