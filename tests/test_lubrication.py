"""Two-sphere lubrication against the Jeffrey-Onishi leading terms and exact identities.

Units: forces / (6 pi eta0), so the Stokes drag of a sphere of radius a is a.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.sim.lubrication import (
    lub_coefficients,
    pair_blocks,
    pair_constants,
    pair_strain_forcing,
    pair_strain_stresslet,
    pair_velocity_stresslet,
)
from susp_cli.sim.assembly import resistance_matrix_csr

BETAS = [1.0, 2.0, 4.0, 12.0]
DELTA_LUB = 1e-3
E_HAT = np.array([[0.0, 0.5, 0.0], [0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def block(a0, a1, n, h):
    lub, loglub = lub_coefficients(h, a0, a1, DELTA_LUB)
    out = np.empty((12, 12))
    pair_blocks(np.asarray(n, float), lub, loglub, pair_constants(a0, a1), out)
    return out, lub, loglub


def sym6_to_mat(s):
    xx, xy, xz, yy, yz, zz = s
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


# --- independent statements of the leading terms (JO 1984, Kim & Karrila table 11.x) ---
def jo_squeeze_force(a0, a1, h):
    """Reynolds: F = 6 pi mu (a0 a1/(a0+a1))^2 V / h, with xi -> xi + delta_lub."""
    xi = 2 * h / (a0 + a1)
    return 2 * (a0 * a1) ** 2 / (a0 + a1) ** 3 / (xi + DELTA_LUB)


def jo_YA11(a0, a1, h):
    b = a1 / a0
    xi = 2 * h / (a0 + a1)
    return a0 * 4 * b * (2 + b + 2 * b * b) / (15 * (1 + b) ** 3) * math.log(1 / (xi + DELTA_LUB))


def jo_YC11(a0, a1, h):
    b = a1 / a0
    xi = 2 * h / (a0 + a1)
    return (4.0 / 3.0) * a0 ** 3 * 2 * b / (5 * (1 + b)) * math.log(1 / (xi + DELTA_LUB))


@pytest.mark.parametrize("beta", BETAS)
@pytest.mark.parametrize("h", [0.0, 1e-3, 0.02, 0.3])
def test_squeeze_force_equals_reynolds(beta, h):
    a0, a1 = 1.0, beta
    n = unit([0.3, -0.5, 0.8])
    R, _, _ = block(a0, a1, n, h)
    V = 0.7
    U = np.zeros(12)
    U[6:9] = -V * n  # j approaches i
    F = -R @ U
    expected = jo_squeeze_force(a0, a1, h) * V
    assert F[0:3] @ n == pytest.approx(-expected, rel=1e-12)  # i pushed away from j
    np.testing.assert_allclose(F[0:3] + F[6:9], 0.0, atol=1e-12 * expected)
    # squeeze exerts no torque and no tangential force
    np.testing.assert_allclose(F[0:3] - (F[0:3] @ n) * n, 0.0, atol=1e-12 * expected)
    np.testing.assert_allclose(F[3:6], 0.0, atol=1e-12 * expected)


@pytest.mark.parametrize("beta", BETAS)
def test_shear_and_rotation_terms(beta):
    a0, a1, h = 1.0, beta, 0.01
    n = unit([1.0, 0.2, -0.4])
    t = unit(np.cross(n, [0.0, 0.0, 1.0]))
    R, _, _ = block(a0, a1, n, h)
    # tangential translation of i alone: force -Y^A_11 t
    U = np.zeros(12)
    U[0:3] = t
    F = -R @ U
    assert F[0:3] @ t == pytest.approx(-jo_YA11(a0, a1, h), rel=1e-12)
    # rotation of i alone about an axis normal to n: torque -Y^C_11 w
    U = np.zeros(12)
    w = unit(np.cross(n, t))
    U[3:6] = w
    F = -R @ U
    assert F[3:6] @ w == pytest.approx(-jo_YC11(a0, a1, h), rel=1e-12)
    # rotation about the line of centres carries no singular term (X^C omitted)
    U = np.zeros(12)
    U[3:6] = n
    np.testing.assert_allclose(R @ U, 0.0, atol=1e-14)


@pytest.mark.parametrize("beta", BETAS)
def test_swap_symmetry(beta):
    """Relabelling the spheres (a0 <-> a1, n -> -n) permutes the matrix."""
    n = unit([0.2, 0.9, -0.3])
    R, _, _ = block(1.0, beta, n, 0.05)
    Rs, _, _ = block(beta, 1.0, -n, 0.05)
    perm = np.r_[6:12, 0:6]
    np.testing.assert_allclose(Rs, R[np.ix_(perm, perm)], rtol=1e-12, atol=1e-12)


@given(beta=st.floats(1.0, 12.0), h=st.floats(-0.05, 0.5),
       nx=st.floats(-1, 1), ny=st.floats(-1, 1), nz=st.floats(-1, 1),
       flip=st.booleans())
@settings(max_examples=60, deadline=None)
def test_pair_matrix_symmetric_psd_and_conserving(beta, h, nx, ny, nz, flip):
    v = np.array([nx, ny, nz])
    if np.linalg.norm(v) < 1e-3:
        v = np.array([1.0, 0.0, 0.0])
    n = unit(v)
    a0, a1 = (beta, 1.0) if flip else (1.0, beta)
    R, _, _ = block(a0, a1, n, h)
    scale = np.abs(R).max()
    np.testing.assert_allclose(R, R.T, atol=1e-13 * scale)
    assert np.linalg.eigvalsh(R).min() > -1e-10 * scale
    # any velocities: forces equal and opposite
    rng = np.random.default_rng(0)
    U = rng.normal(size=12)
    F = -R @ U
    np.testing.assert_allclose(F[0:3] + F[6:9], 0.0, atol=1e-11 * scale)
    # rigid translation of the pair: no force, no torque
    U = np.zeros(12)
    U[0:3] = U[6:9] = rng.normal(size=3)
    np.testing.assert_allclose(R @ U, 0.0, atol=1e-11 * scale)


@pytest.mark.parametrize("beta", BETAS)
def test_rigid_rotation_at_contact_is_force_free(beta):
    """At contact the surfaces of a rigidly rotating pair do not slide: the
    leading terms must then give no force and no torque (this pins the signs
    and the 12/21 couplings of Y^B and Y^C)."""
    a0, a1 = 1.0, beta
    n = unit([0.4, -0.7, 0.2])
    R, _, _ = block(a0, a1, n, 0.0)
    rng = np.random.default_rng(3)
    for _ in range(5):
        W = rng.normal(size=3)
        xi = np.zeros(3)
        xj = (a0 + a1) * n
        U = np.r_[np.cross(W, xi), W, np.cross(W, xj), W]
        np.testing.assert_allclose(R @ U, 0.0, atol=1e-12 * np.abs(R).max())
    # torques balance with r x F for any motion at contact
    U = rng.normal(size=12)
    F = -R @ U
    total = F[3:6] + F[9:12] + np.cross((a0 + a1) * n, F[6:9])
    np.testing.assert_allclose(total, 0.0, atol=1e-11 * np.abs(F).max())


@pytest.mark.parametrize("beta", BETAS)
@pytest.mark.parametrize("h", [0.0, 0.01, 0.2])
def test_strain_forcing_equals_resistance_of_affine_motion(beta, h):
    """R_FE : E (from G and H) equals -R_FU . U_inf for the relative affine motion
    of the pair at contact distance, as it must for a lubrication force that
    depends only on relative sphere motion."""
    a0, a1 = 1.0, beta
    n = unit([0.6, 0.5, -0.3])
    R, lub, loglub = block(a0, a1, n, h)
    frc = np.empty(12)
    pair_strain_forcing(n, lub, loglub, pair_constants(a0, a1), frc)
    U_inf = np.zeros(12)
    U_inf[6:9] = (a0 + a1) * (E_HAT @ n)  # strain part only; rigid rotation is force-free
    np.testing.assert_allclose(frc, -R @ U_inf, atol=1e-12 * np.abs(frc).max())


@pytest.mark.parametrize("beta", BETAS)
def test_stresslets_are_force_dipoles_for_normal_modes(beta):
    """Squeeze stresslet = r n (x) F_i at contact distance; M:E normal part =
    the dipole of the strain forcing (1/xi terms, exact relations of JO)."""
    a0, a1, h = 1.0, beta, 0.0
    n = unit([0.7, 0.7, 0.1])
    c = pair_constants(a0, a1)
    R, lub, loglub = block(a0, a1, n, h)
    ro = a0 + a1
    ui, uj = np.zeros(3), -0.3 * n
    s = np.zeros(6)
    pair_velocity_stresslet(n, lub, loglub, c, ui, np.zeros(3), uj, np.zeros(3), s)
    Fi = -(R[0:3, 6:9] @ uj)
    dip = ro * np.outer(n, Fi)
    np.testing.assert_allclose(sym6_to_mat(s), 0.5 * (dip + dip.T), rtol=1e-12, atol=1e-14)
    # normal (X^M) part of M:E against the dipole of the normal (X^G) forcing
    c_noy = c.copy()
    loglub0 = 0.0
    sm = np.zeros(6)
    pair_strain_stresslet(n, lub, loglub0, c_noy, sm)
    frc = np.empty(12)
    pair_strain_forcing(n, lub, loglub0, c_noy, frc)
    dip = ro * np.outer(n, frc[0:3])
    np.testing.assert_allclose(sym6_to_mat(sm), 0.5 * (dip + dip.T), rtol=1e-12, atol=1e-14)


def test_regularisation_and_contact_value():
    lub0, log0 = lub_coefficients(0.0, 1.0, 4.0, DELTA_LUB)
    assert lub0 == pytest.approx(1 / DELTA_LUB)
    assert log0 == pytest.approx(math.log(1 / DELTA_LUB))
    # past contact the value at xi = 0 is kept
    assert lub_coefficients(-0.1, 1.0, 4.0, DELTA_LUB) == (lub0, log0)
    lub, _ = lub_coefficients(0.25, 1.0, 4.0, DELTA_LUB)
    assert lub == pytest.approx(1 / (2 * 0.25 / 5 + DELTA_LUB))


def test_full_matrix_is_spd():
    rng = np.random.default_rng(5)
    L = 12.0
    # a loose cluster of small and large spheres in a sheared box
    pos, rad = [], []
    while len(pos) < 30:
        a = 1.0 if rng.random() < 0.8 else 3.0
        x = rng.uniform(0, L, 3)
        ok = True
        for y, b in zip(pos, rad):
            d = x - y
            d -= L * np.round(d / L)
            if np.linalg.norm(d) < a + b + 0.01:
                ok = False
                break
        if ok:
            pos.append(x)
            rad.append(a)
    A = resistance_matrix_csr(np.array(pos), np.array(rad), L, 3.3).toarray()
    np.testing.assert_allclose(A, A.T, atol=1e-12 * np.abs(A).max())
    np.linalg.cholesky(A)  # raises if not positive definite
    assert np.count_nonzero(A - np.diag(np.diag(A))) > 0  # some pairs are lubricated


def test_fast_stresslet_loop_equals_pair_functions():
    """The engine's fused stresslet loop against the pair functions, pair by pair."""
    from susp_cli.sim.assembly import constants_table
    from susp_cli.sim.stress import hydro_stresslets

    rng = np.random.default_rng(11)
    m, n = 25, 20
    pi = rng.integers(0, n - 1, m)
    pj = np.minimum(pi + 1 + rng.integers(0, 3, m), n - 1)
    species = rng.integers(0, 2, n)
    nvec = rng.normal(size=(m, 3))
    nvec /= np.linalg.norm(nvec, axis=1)[:, None]
    lub = rng.uniform(1, 1000, m)
    loglub = np.log(lub)
    active = rng.random(m) < 0.8
    consts = constants_table(1.0, 4.0)
    cls = species[pi] + species[pj]
    v1, vc = rng.normal(size=6 * n), rng.normal(size=6 * n)
    out_r, out_c = np.zeros((3, 6)), np.zeros((3, 6))
    hydro_stresslets(pi, pj, nvec, lub, loglub, active, species, consts, cls, v1, vc, out_r, out_c, np.ones(m))
    ref_r, ref_c = np.zeros((3, 6)), np.zeros((3, 6))
    for p in range(m):
        if not active[p]:
            continue
        c = consts[species[pi[p]], species[pj[p]]]
        i, j = pi[p], pj[p]
        s = np.zeros(6)
        pair_velocity_stresslet(nvec[p], lub[p], loglub[p], c, v1[6 * i:6 * i + 3], v1[6 * i + 3:6 * i + 6],
                                v1[6 * j:6 * j + 3], v1[6 * j + 3:6 * j + 6], s)
        pair_strain_stresslet(nvec[p], lub[p], loglub[p], c, s)
        ref_r[cls[p]] += s
        s = np.zeros(6)
        pair_velocity_stresslet(nvec[p], lub[p], loglub[p], c, vc[6 * i:6 * i + 3], vc[6 * i + 3:6 * i + 6],
                                vc[6 * j:6 * j + 3], vc[6 * j + 3:6 * j + 6], s)
        ref_c[cls[p]] += s
    np.testing.assert_allclose(out_r, ref_r, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(out_c, ref_c, rtol=1e-12, atol=1e-9)


def test_engine_assembly_equals_dense_pair_blocks():
    """The values the engine scatters into its reused CSR pattern equal the
    brute-force sum of 12x12 pair blocks plus drag (resistance_matrix_csr)."""
    import scipy.sparse as sp

    from susp_cli.sim.assembly import assemble, build_pattern, constants_table, pair_geometry
    from susp_cli.sim.neighbors import neighbor_pairs
    from susp_cli.sim.packing import random_packing

    pk = random_packing(120, 0.5, 2.0, 0.4, 5)
    pos, radius, L = pk["pos"], pk["radius"], pk["L"]
    offset = 0.37 * L
    species = (radius > 1.5).astype(np.int64)
    pi, pj = neighbor_pairs(pos, radius, L, offset, 0.5, 0.4)  # skin: some pairs carry zeros
    indptr, indices, dptr, pptr = build_pattern(len(radius), pi, pj)
    m = len(pi)
    nvec, dist, gap, img = np.zeros((m, 3)), np.zeros(m), np.zeros(m), np.zeros(m, np.int64)
    pair_geometry(pos, radius, L, offset, pi, pj, nvec, dist, gap, img)
    data = np.zeros(len(indices))
    b = np.zeros(6 * len(radius))
    lub, loglub, active = np.zeros(m), np.zeros(m), np.zeros(m, np.bool_)
    assemble(radius, species, pi, pj, nvec, gap, constants_table(1.0, 2.0), 0.5, DELTA_LUB,
             dptr, pptr, data, b, lub, loglub, active, np.ones(m))
    upper = sp.csr_matrix((data, indices, indptr), shape=(6 * len(radius),) * 2).toarray()
    full = upper + np.triu(upper, 1).T
    ref = resistance_matrix_csr(pos, radius, L, offset, 0.5, DELTA_LUB).toarray()
    np.testing.assert_allclose(full, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    assert active.sum() < m  # the skin pairs were really there and skipped
