"""Physics checks added after the outside audit: each one against an analytic or
independent value, and each one known to fail on a named mutation of the source
(listed in the test's docstring).

Units as in the code: forces F/(6 pi eta0) for lubrication (drag of a sphere = a),
F0 for contacts, lengths a_S, stress sigma0 = F0/(6 pi a_S^2).  Stresses and
stresslets are stored as (xx, xy, xz, yy, yz, zz).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.sim.assembly import constants_table, pair_geometry
from susp_cli.sim.box import le_offset, wrap_positions
from susp_cli.sim.contacts import contact_forces, contact_virial, sliding_velocities
from susp_cli.sim.engine import SAMPLE_FIELDS, SimState, Simulation, initial_state
from susp_cli.sim.lubrication import (
    lub_coefficients,
    pair_strain_forcing,
    pair_strain_stresslet,
    pair_velocity_stresslet,
)
from susp_cli.sim.neighbors import neighbor_pairs
from susp_cli.sim.params import SimParams
from susp_cli.sim.stress import hydro_stresslets

COL = SAMPLE_FIELDS.index
DELTA_LUB = 1e-3
E_HAT = np.array([[0.0, 0.5, 0.0], [0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])  # simple shear, unit rate
K_T_OVER_K_N = 0.5  # docs/physics.md, "Contacts": k_t = 0.5 k_n


# --- small helpers ------------------------------------------------------------
def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def sym6_to_mat(s):
    xx, xy, xz, yy, yz, zz = s
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def contract(s6, E):
    """S : E = S_ab E_ab for S stored as 6 components (off-diagonals count twice)."""
    return float(np.sum(sym6_to_mat(s6) * E))


def random_unit(rng):
    return unit(rng.normal(size=3))


def random_traceless_symmetric(rng):
    A = rng.normal(size=(3, 3))
    E = 0.5 * (A + A.T)
    return E - np.trace(E) / 3.0 * np.eye(3)


def rotation_from(p, q):
    """Proper rotation Q with Q e_x = p, Q e_y = q (p, q orthonormal)."""
    return np.column_stack([p, q, np.cross(p, q)])


def simple_shear_frames(E):
    """Write a symmetric traceless E as sum_k w_k Q_k E_HAT Q_k^T (Q_k proper rotations).

    With E = V diag(l0, l1, l2) V^T and l2 = -l0 - l1:
    diag = l0 (e0 e0 - e2 e2) + l1 (e1 e1 - e2 e2), and
    e_a e_a - e_2 e_2 = p q^T + q p^T = 2 Q E_HAT Q^T with p, q = (e_a +- e_2)/sqrt 2.
    """
    lam, V = np.linalg.eigh(E)
    if np.linalg.det(V) < 0:
        V[:, 2] *= -1.0
    out = []
    for a in (0, 1):
        p = (V[:, a] + V[:, 2]) / math.sqrt(2.0)
        q = (V[:, a] - V[:, 2]) / math.sqrt(2.0)
        out.append((2.0 * lam[a], rotation_from(p, q)))
    return out


def strain_forcing_general(n, lub, loglub, c, E):
    """R_FE : E (forces, torques on i and j) for a general symmetric traceless E.

    The code's strain forcing is written for simple shear E_HAT; an isotropic
    function of n and E obeys F(n; Q E Q^T) = Q F(Q^T n; E), so a general E is
    obtained from rotated simple shears (simple_shear_frames).
    """
    frames = simple_shear_frames(E)
    recon = sum(w * Q @ E_HAT @ Q.T for w, Q in frames)
    np.testing.assert_allclose(recon, E, atol=1e-12 * np.abs(E).max())  # the decomposition itself
    total = np.zeros(12)
    frc = np.empty(12)
    for w, Q in frames:
        pair_strain_forcing(np.ascontiguousarray(Q.T @ n), lub, loglub, c, frc)
        for blk in range(4):
            total[3 * blk:3 * blk + 3] += w * (Q @ frc[3 * blk:3 * blk + 3])
    return total


def pair_setup(ai, aj, h):
    """Constants of the pair through the engine's species table, and lub values at gap h."""
    a_s, a_l = min(ai, aj), max(ai, aj)
    consts = constants_table(a_s, a_l)
    species = np.array([int(ai > a_s), int(aj > a_s)], np.int64)
    c = consts[species[0], species[1]]
    lub, loglub = lub_coefficients(h, ai, aj, DELTA_LUB)
    return consts, species, c, lub, loglub


def engine_stresslets(n, lub, loglub, consts, species, vel_rate, vel_contact):
    """The engine's fused loop (hydro_stresslets) for a single pair (0, 1)."""
    out_r, out_c = np.zeros((3, 6)), np.zeros((3, 6))
    cls = np.array([species[0] + species[1]], np.int64)
    hydro_stresslets(np.array([0], np.int64), np.array([1], np.int64), n.reshape(1, 3).copy(),
                     np.array([lub]), np.array([loglub]), np.array([True]), species, consts, cls,
                     np.asarray(vel_rate, float), np.asarray(vel_contact, float), out_r, out_c, np.ones(1))
    return out_r[cls[0]], out_c[cls[0]]


def velocity_stresslet(n, lub, loglub, c, U):
    s = np.zeros(6)
    pair_velocity_stresslet(n, lub, loglub, c, U[0:3].copy(), U[3:6].copy(), U[6:9].copy(), U[9:12].copy(), s)
    return s


# a_i = 1 or 4, size ratio a_j/a_i = 1/4, 1, 4, 12
RADII = [(4.0, 1.0), (1.0, 1.0), (1.0, 4.0), (1.0, 12.0)]
GAPS = [-0.01, 0.0, 1e-3, 0.02, 0.2]


# --- 1. lubrication stresslets ---------------------------------------------------
@given(radii=st.sampled_from(RADII), h=st.sampled_from(GAPS), seed=st.integers(0, 2 ** 31 - 1))
@settings(max_examples=80, deadline=None)
def test_stresslet_reciprocity_with_strain_forcing(radii, h, seed):
    """Lorentz reciprocity: the grand resistance matrix is symmetric.

    Code conventions (lubrication.py): F = -A U - Bt W + Gt:E,
    T = -B U - C W + Ht:E, S = -G U - H W + M:E, with Gt = G^T, Ht = H^T.
    The stresslet of velocities alone (E = 0) is S(U, W) = -G U - H W, and the
    force/torque of the strain alone (U = W = 0) is (F_E, T_E) = (Gt:E, Ht:E),
    so for every (U, W) of both spheres and every symmetric traceless E:

        S(U, W) : E = -(U . F_E + W . T_E)        (S summed over both spheres)

    Checked for the pair functions (pair_velocity_stresslet vs
    pair_strain_forcing) and for the engine's fused loop (hydro_stresslets,
    contact channel).  Fails on: Y^H doubled in the stresslet, Y^M constants
    used in place of Y^H in the stresslet, X^G doubled in the stresslet.
    """
    ai, aj = radii
    rng = np.random.default_rng(seed)
    n = random_unit(rng)
    U = rng.normal(size=12)
    E = random_traceless_symmetric(rng)
    consts, species, c, lub, loglub = pair_setup(ai, aj, h)
    fe = strain_forcing_general(n, lub, loglub, c, E)
    rhs = -float(U @ fe)
    scale = float(np.abs(U * fe).sum()) + 1e-300
    lhs_pair = contract(velocity_stresslet(n, lub, loglub, c, U), E)
    _, s_eng = engine_stresslets(n, lub, loglub, consts, species, np.zeros(12), U)
    lhs_eng = contract(s_eng, E)
    assert abs(lhs_pair - rhs) <= 1e-11 * scale, (lhs_pair, rhs)
    assert abs(lhs_eng - rhs) <= 1e-11 * scale, (lhs_eng, rhs)
    # the same, mode by mode: translations only, rotations only (each must hold alone)
    for sel in (np.r_[0:3, 6:9], np.r_[3:6, 9:12]):
        Um = np.zeros(12)
        Um[sel] = U[sel]
        r = -float(Um @ fe)
        sc = float(np.abs(Um * fe).sum()) + 1e-300
        _, s_eng = engine_stresslets(n, lub, loglub, consts, species, np.zeros(12), Um)
        assert abs(contract(s_eng, E) - r) <= 1e-11 * sc
        assert abs(contract(velocity_stresslet(n, lub, loglub, c, Um), E) - r) <= 1e-11 * sc


@given(radii=st.sampled_from(RADII), h=st.sampled_from(GAPS), seed=st.integers(0, 2 ** 31 - 1))
@settings(max_examples=60, deadline=None)
def test_rigid_motion_of_a_pair_at_contact_has_no_stresslet(radii, h, seed):
    """The singular lubrication stresses come from the relative motion of the
    surfaces in the gap.  A rigid translation (U_i = U_j) and a rigid rotation
    at contact distance (W_i = W_j = W, U_j - U_i = W x (a_i + a_j) n) move the
    surfaces together, so their stresslet S = -G U - H W vanishes (the leading
    JO coefficients are evaluated at any gap with the contact lever arm).
    Fails on Y^H doubled (or Y^M used for Y^H) in the stresslet."""
    ai, aj = radii
    rng = np.random.default_rng(seed)
    n = random_unit(rng)
    consts, species, c, lub, loglub = pair_setup(ai, aj, h)
    V, W = rng.normal(size=3), rng.normal(size=3)
    trans = np.r_[V, 0, 0, 0, V, 0, 0, 0]
    rot = np.r_[np.zeros(3), W, np.cross(W, (ai + aj) * n), W]
    for U in (trans, rot):
        # scale: the stresslet of sphere j moving alone with the same speed
        ref = np.zeros(12)
        ref[6:9] = np.linalg.norm(U[6:9]) * n
        scale = np.abs(velocity_stresslet(n, lub, loglub, c, ref)).max() + np.abs(
            velocity_stresslet(n, lub, loglub, c, np.r_[np.zeros(9), W])).max()
        np.testing.assert_allclose(velocity_stresslet(n, lub, loglub, c, U), 0.0, atol=1e-12 * scale)
        _, s_eng = engine_stresslets(n, lub, loglub, consts, species, np.zeros(12), U)
        np.testing.assert_allclose(s_eng, 0.0, atol=1e-12 * scale)


@given(radii=st.sampled_from(RADII), h=st.sampled_from(GAPS), seed=st.integers(0, 2 ** 31 - 1))
@settings(max_examples=60, deadline=None)
def test_strain_stresslet_equals_that_of_the_relative_affine_motion(radii, h, seed):
    """M : E_hat (spheres moving with the imposed flow) against the stresslet of
    the same relative surface motion in a fluid at rest: sphere j moving with
    (a_i + a_j) E_hat . n relative to i (the imposed rotation is rigid and adds
    nothing, see the test above), i.e. M:E = -G . U_aff.  Independent of the
    M constants: it ties X^M, Y^M to X^G, Y^G (at contact distance).
    Fails on Y^M doubled (in hydro_stresslets or pair_strain_stresslet)."""
    ai, aj = radii
    rng = np.random.default_rng(seed)
    n = random_unit(rng)
    consts, species, c, lub, loglub = pair_setup(ai, aj, h)
    U_aff = np.zeros(12)
    U_aff[6:9] = (ai + aj) * (E_HAT @ n)
    expect = velocity_stresslet(n, lub, loglub, c, U_aff)
    scale = np.abs(expect).max()
    s_pair = np.zeros(6)
    pair_strain_stresslet(n, lub, loglub, c, s_pair)
    np.testing.assert_allclose(s_pair, expect, atol=1e-11 * scale, rtol=1e-11)
    s_rate, _ = engine_stresslets(n, lub, loglub, consts, species, np.zeros(12), np.zeros(12))
    np.testing.assert_allclose(s_rate, expect, atol=1e-11 * scale, rtol=1e-11)
    # the log (Y) part alone: remove the 1/xi part by setting lub -> 0
    s_y = np.zeros(6)
    pair_strain_stresslet(n, 0.0, loglub, c, s_y)
    np.testing.assert_allclose(s_y, velocity_stresslet(n, 0.0, loglub, c, U_aff),
                               atol=1e-11 * (np.abs(s_y).max() + 1e-300))
    s_rate_y, _ = engine_stresslets(n, 0.0, loglub, consts, species, np.zeros(12), np.zeros(12))
    np.testing.assert_allclose(s_rate_y, s_y, atol=1e-11 * (np.abs(s_y).max() + 1e-300))


# --- 2. Lees-Edwards translation invariance ------------------------------------
def _le_params(strain):
    return SimParams(delta=2.0, alpha=0.5, phi=0.5, stress=10.0, n_particles=60, seed=2, kn=1000.0,
                     strain=strain, transient_strain=0.0, output_interval=10.0, checkpoint_interval=10.0,
                     max_steps=2)  # one step is the test; a wrong geometry must not run on


def _le_state():
    """Compressed random packing (so some pairs touch, some across the y boundary)
    at strain 0.37 (LE offset 0.37 L), with stretched tangential springs."""
    p = _le_params(1.0)
    st0 = initial_state(p)
    shrink = 0.97
    pos = st0.pos * shrink
    L = st0.L * shrink
    strain = 0.37
    offset = le_offset(strain, L)
    wrap_positions(pos, L, offset)
    pi, pj = neighbor_pairs(pos, st0.radius, L, offset, p.lub_max_gap, p.neighbor_skin)
    rng = np.random.default_rng(7)
    ut = 2e-3 * rng.normal(size=(len(pi), 3))
    return SimState(pos=pos, radius=st0.radius.copy(), species=st0.species.copy(), L=L, strain=strain,
                    kn=1000.0, pi=pi, pj=pj, ut=ut, na_disp=np.zeros((len(pos), 3)), strain_at_build=strain)


def _one_step(state):
    """One engine step from ``state``: (shear rate, particle stress (6), non-affine
    displacement, springs after the step, contacts per class) from the public sample."""
    sim = Simulation(_le_params(state.strain + 1e-9), state=state)
    s = sim.run()
    assert s.step == 1 and len(s.samples) == 1
    row = s.samples[0]
    sig = np.array([row[COL(k)] for k in ("sigma_xx", "sigma_xy", "sigma_xz", "sigma_yy", "sigma_yz",
                                          "sigma_zz")])
    cont = np.array([row[COL(k)] for k in ("contacts_SS", "contacts_LS", "contacts_LL")])
    return row[COL("shear_rate")], sig, s.na_disp.copy(), s.ut.copy(), cont


def _images(state):
    m = len(state.pi)
    nvec, dist, gap, img = np.zeros((m, 3)), np.zeros(m), np.zeros(m), np.zeros(m, np.int64)
    pair_geometry(state.pos, state.radius, state.L, le_offset(state.strain, state.L), state.pi, state.pj,
                  nvec, dist, gap, img)
    return gap, img


def _copy_state(st0, pos):
    return SimState(pos=pos, radius=st0.radius.copy(), species=st0.species.copy(), L=st0.L, strain=st0.strain,
                    kn=st0.kn, pi=st0.pi.copy(), pj=st0.pj.copy(), ut=st0.ut.copy(),
                    na_disp=np.zeros_like(st0.na_disp), strain_at_build=st0.strain_at_build)


@pytest.fixture(scope="module")
def le_reference():
    st0 = _le_state()
    gap, img = _images(st0)
    # the test needs contacts, some of them across the Lees-Edwards boundary
    assert (gap < 0).sum() >= 5 and ((gap < 0) & (img != 0)).sum() >= 1
    assert le_offset(st0.strain, st0.L) > 0.3 * st0.L
    return st0, _one_step(_copy_state(st0, st0.pos.copy()))


@pytest.mark.parametrize("shift", ["image", "y_fraction", "xyz_fraction", "x", "z"])
def test_lees_edwards_translation_leaves_one_step_unchanged(le_reference, shift):
    """Uniform translations are symmetries of sheared Lees-Edwards suspensions:
    every pair separation (nearest LE image) is unchanged, and a shift in y
    only adds a uniform velocity shear_rate * dy e_x to the imposed flow.  So
    the shear rate that meets the imposed stress, the whole particle stress,
    the non-affine velocities and the spring increments of one step must not
    change.  Shifts: by the image vector (offset, L, 0) of the +y box; by a
    fraction of the box in y (0.41 L, many particles cross the y boundary and
    re-enter shifted by the offset), in x, y, z together; and in x or z alone;
    positions re-wrapped (wrap_positions).  Fails on: the sign of the offset in
    the minimum image (box.displacement), or in wrap_positions."""
    st0, (rate0, sig0, na0, ut0, cont0) = le_reference
    L = st0.L
    off = le_offset(st0.strain, L)
    d = {"image": (off, L, 0.0), "y_fraction": (0.0, 0.41 * L, 0.0), "xyz_fraction": (0.29 * L, 0.41 * L, 0.17 * L),
         "x": (0.53 * L, 0.0, 0.0), "z": (0.0, 0.0, 0.61 * L)}[shift]
    pos = st0.pos + np.array(d)
    wrap_positions(pos, L, off)
    st1 = _copy_state(st0, pos)
    if shift in ("y_fraction", "xyz_fraction"):
        _, img0 = _images(st0)
        _, img1 = _images(st1)
        assert np.any(img0 != img1)  # other pairs now straddle the boundary: not a vacuous check
    rate1, sig1, na1, ut1, cont1 = _one_step(st1)
    assert rate1 == pytest.approx(rate0, rel=1e-9)
    np.testing.assert_allclose(sig1, sig0, rtol=0, atol=1e-9 * np.abs(sig0).max())
    np.testing.assert_allclose(na1, na0, rtol=0, atol=1e-9 * np.abs(na0).max())
    np.testing.assert_allclose(ut1, ut0, rtol=0, atol=1e-9 * np.abs(ut0).max())
    np.testing.assert_allclose(cont1, cont0, rtol=1e-12)  # time-averaged counts


# --- 3. tangential springs: rigid rotation and sliding velocity --------------------
def _rotation(axis, angle):
    k = unit(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _turn_pair(ai, aj, h, n0, ut0, W, spin, total_angle, nsteps, kn=1000.0, mu=1.0, lever_gap=0.0):
    """Two overlapping spheres turned rigidly about W (|W| = 1) by total_angle in
    nsteps explicit steps, the spring updated as the engine does
    (ut += vt dt with vt from sliding_velocities, contact_forces projects it).
    Positions are exact (x(t) = R(W t) x(0)), velocities u = W x x, spin w of both.
    Returns the tangential force on i at the end, and n at the end."""
    radius = np.array([ai, aj])
    pi, pj = np.array([0], np.int64), np.array([1], np.int64)
    r = ai + aj + h
    xi0 = np.array([0.3, -0.2, 0.5])
    xj0 = xi0 + r * n0
    ut = ut0.reshape(1, 3).copy()
    dt = total_angle / max(nsteps, 1)
    b, fn, ft, fr = np.zeros(12), np.zeros(1), np.zeros((1, 3)), np.zeros(1, np.int64)
    vt = np.zeros((1, 3))
    for k in range(nsteps + 1):
        R = _rotation(W, k * dt)
        xi, xj = R @ xi0, R @ xj0
        d = xj - xi
        dist = np.array([np.linalg.norm(d)])
        nvec = (d / dist[0]).reshape(1, 3)
        gap = dist - ai - aj
        b[:] = 0.0
        contact_forces(radius, pi, pj, nvec, dist, gap, ut, kn, K_T_OVER_K_N * kn, mu, 1.0, b, fn, ft, fr,
                       lever_gap)
        if k == nsteps:
            break
        vel = np.r_[np.cross(W, xi), spin, np.cross(W, xj), spin]
        sliding_velocities(radius, pi, pj, nvec, gap, vel, 0.0, vt, lever_gap)
        ut += vt * dt
    return ft[0].copy(), nvec[0].copy()


@pytest.mark.parametrize("axis_kind", ["perpendicular", "oblique"])
def test_turning_contact_carries_its_spring(axis_kind):
    """A frictional contact (below the Coulomb bound) that turns as a rigid pair
    about an axis W keeps |F_t| as dt -> 0, and for W normal to n (n turns on a
    great circle) F_t turns with the pair: F_t(theta) = R(W, theta) F_t(0).
    The spins are set so that the contact points at the spec's lever arms
    (a_i, a_j from the centres) do not slide, w = W (a_i + a_j + h)/(a_i + a_j)
    (W up to the overlap fraction; for spin = W exactly see the xfail test).
    The spring is then moved only by the projection onto the turning tangent
    plane, whose error is O(dt): checked by halving dt.
    Fails if contact_forces does not project u_t onto the new tangent plane."""
    ai, aj, h = 1.0, 4.0, -0.01
    n0 = unit([0.3, 0.8, -0.4])
    if axis_kind == "perpendicular":
        W = unit(np.cross(n0, [1.0, 0.0, 0.0]))
    else:
        W = unit(np.cross(n0, [1.0, 0.0, 0.0]) + 0.6 * n0)
    # stretch with components along W x n (turns with n) and along the rest of the plane
    t1 = unit(np.cross(W, n0))
    t2 = np.cross(n0, t1)
    ut0 = 0.008 * unit(0.8 * t1 + 0.6 * t2)
    spin = W * (ai + aj + h) / (ai + aj)
    theta = 1.2
    ft0, _ = _turn_pair(ai, aj, h, n0, ut0, W, spin, theta, 0)
    abar = 0.5 * (ai + aj)
    kn = 1000.0
    # the initial force is the spring law with k_t = k_n / 2, well below the bound
    np.testing.assert_allclose(ft0, K_T_OVER_K_N * kn * abar * ut0, rtol=1e-12)
    assert np.linalg.norm(ft0) < 0.5 * (kn * abar * abs(h) - 1.0)
    errs_mag, errs_dir = [], []
    for nsteps in (100, 200, 400):
        ft, n_end = _turn_pair(ai, aj, h, n0, ut0, W, spin, theta, nsteps)
        assert abs(ft @ n_end) <= 1e-12 * np.linalg.norm(ft)  # tangential
        errs_mag.append(abs(np.linalg.norm(ft) / np.linalg.norm(ft0) - 1.0))
        errs_dir.append(np.linalg.norm(ft - _rotation(W, theta) @ ft0) / np.linalg.norm(ft0))
    # first order in dt: small, and halving dt halves the error
    assert errs_mag[-1] < theta ** 2 / 400
    for e_big, e_small in zip(errs_mag, errs_mag[1:]):
        assert 1.7 < e_big / e_small < 2.3
    if axis_kind == "perpendicular":
        assert errs_dir[-1] < theta ** 2 / 400
        for e_big, e_small in zip(errs_dir, errs_dir[1:]):
            assert 1.7 < e_big / e_small < 2.3


@pytest.mark.parametrize("lever", ["contact_point", "radius"])
def test_rigidly_rotating_contact_keeps_its_tangential_force(lever):
    """Exact rigid rotation (spin = W) of an overlapping pair: frame
    indifference asks |F_t| to be kept as dt -> 0.  With the lever arms at the
    contact point (a + h/2, the default: they sum to the centre distance) it
    is.  With the radii as arms (LF_DEM's convention) the relative surface
    velocity is h W x n instead of 0 and the stretch grows to
    |u_t0 + h theta W x n| (theta = 1.2 here: 0.2 of |u_t0| left), which this
    test also pins, so that the option does what it says."""
    ai, aj, h = 1.0, 4.0, -0.01
    n0 = unit([0.3, 0.8, -0.4])
    W = unit(np.cross(n0, [1.0, 0.0, 0.0]))
    ut0 = 0.01 * unit(np.cross(W, n0))
    theta = 1.2
    lever_gap = 0.5 if lever == "contact_point" else 0.0
    ft0, _ = _turn_pair(ai, aj, h, n0, ut0, W, W, theta, 0, lever_gap=lever_gap)
    ft, _ = _turn_pair(ai, aj, h, n0, ut0, W, W, theta, 800, lever_gap=lever_gap)
    ratio = np.linalg.norm(ft) / np.linalg.norm(ft0)
    if lever == "contact_point":
        assert ratio == pytest.approx(1.0, abs=theta ** 2 / 400)
    else:
        expect = np.linalg.norm(ut0 + h * theta * unit(np.cross(W, n0))) / np.linalg.norm(ut0)
        assert ratio == pytest.approx(expect, abs=0.01)


@given(ai=st.sampled_from([1.0, 4.0, 12.0]), aj=st.sampled_from([1.0, 2.0, 12.0]), h=st.floats(-0.05, -1e-4),
       seed=st.integers(0, 2 ** 31 - 1), lever_gap=st.sampled_from([0.0, 0.5]))
@settings(max_examples=60, deadline=None)
def test_contact_forces_conserve_angular_momentum_with_contact_point_arms(ai, aj, h, seed, lever_gap):
    """The torques of a contact pair about any point add up to zero,
    T_i + T_j + x_i x F_i + x_j x F_j = 0, exactly when the lever arms sum to
    the centre distance (contact point arms); with the radii as arms the
    residual is -h n x F_t (LF_DEM's convention), which the test pins too."""
    rng = np.random.default_rng(seed)
    n = random_unit(rng)
    r = ai + aj + h
    xi = rng.uniform(-3, 3, 3)
    xj = xi + r * n
    radius = np.array([ai, aj])
    ut = (rng.normal(size=3) * abs(h)).reshape(1, 3)
    b, fn, ft, fr = np.zeros(12), np.zeros(1), np.zeros((1, 3)), np.zeros(1, np.int64)
    contact_forces(radius, np.array([0], np.int64), np.array([1], np.int64), n.reshape(1, 3).copy(),
                   np.array([r]), np.array([h]), ut, 1e4, 5e3, 1.0, 1.0, b, fn, ft, fr, lever_gap)
    total = b[3:6] + b[9:12] + np.cross(xi, b[0:3]) + np.cross(xj, b[6:9])
    scale = np.abs(b).max() * (np.abs(xi).max() + r)
    expect = np.zeros(3) if lever_gap == 0.5 else -h * np.cross(n, ft[0])
    np.testing.assert_allclose(total, expect, atol=1e-10 * scale)


@given(ai=st.sampled_from([1.0, 4.0]), aj=st.sampled_from([1.0, 2.0, 12.0]), h=st.floats(-0.05, -1e-4),
       rate=st.floats(0.1, 10.0), seed=st.integers(0, 2 ** 31 - 1), cross=st.booleans(),
       lever_gap=st.sampled_from([0.0, 0.5]))
@settings(max_examples=100, deadline=None)
def test_sliding_velocity_against_surface_velocities(ai, aj, h, rate, seed, cross, lever_gap):
    """Relative surface velocity at the contact (j w.r.t. i), computed here from
    the full motion of the two spheres in simple shear: sphere k moves with
    U_k = u'_k + rate y_k e_x and turns with Omega_k = w'_k - rate/2 e_z; the
    surface point of i at x_i + a_i n moves with U_i + Omega_i x a_i n, that of
    j at x_j - a_j n with U_j - Omega_j x a_j n; the sliding velocity is the
    tangential part of their difference.  n has a y component (the affine flow
    then moves j relative to i), and with ``cross`` j is the +y Lees-Edwards
    image of a particle near the bottom of the box (its velocity + rate L e_x).
    Fails on: the affine rate * r_y term dropped, r_y without the gap
    (a_i + a_j instead of the centre distance), the vorticity lever arm
    wrong, the tangent-plane projection removed."""
    rng = np.random.default_rng(seed)
    n = random_unit(rng)
    if abs(n[1]) < 0.2:
        n[1] = 0.5 * np.sign(n[1] + 1e-300) + n[1]
        n = unit(n)
    r = ai + aj + h
    L = 60.0
    xi = np.array([rng.uniform(0, L), rng.uniform(0, L), rng.uniform(0, L)])
    if cross:
        n[1] = abs(n[1])
        xi[1] = L - 0.5 * r * n[1]  # j sits beyond the top: its image in the box above
    xj = xi + r * n
    vel = rng.normal(size=12)
    # the particle j as stored: wrapped into the box (y < L), an image m = +1 of it is the partner
    m = int(math.floor(xj[1] / L))
    yj_box = xj[1] - m * L

    def surface_kinematics(upr, wpr, y, m_img):
        U = upr + np.array([rate * (y + m_img * L), 0.0, 0.0])
        Om = wpr + np.array([0.0, 0.0, -0.5 * rate])
        return U, Om

    Ui, Oi = surface_kinematics(vel[0:3], vel[3:6], xi[1], 0)
    Uj, Oj = surface_kinematics(vel[6:9], vel[9:12], yj_box, m)
    # the material points at the lever arms: the radii (lever_gap 0) or the contact point (0.5)
    li, lj = ai + lever_gap * h, aj + lever_gap * h
    v = (Uj + np.cross(Oj, -lj * n)) - (Ui + np.cross(Oi, li * n))
    expect = v - (v @ n) * n
    radius = np.array([ai, aj])
    vt = np.zeros((1, 3))
    smax = sliding_velocities(radius, np.array([0], np.int64), np.array([1], np.int64), n.reshape(1, 3).copy(),
                              np.array([h]), vel, rate, vt, lever_gap)
    scale = np.abs(vel).max() * (ai + aj) + rate * (ai + aj)
    np.testing.assert_allclose(vt[0], expect, rtol=0, atol=1e-12 * scale)
    assert smax == pytest.approx(np.linalg.norm(expect), rel=1e-12, abs=1e-12 * scale)
    if cross:
        assert m == 1


# --- 4, 5. contact stress and tangential stiffness ----------------------------------
def analytic_contact_stress(ai, aj, h, n, ut, kn, kt):
    """sym(r_ij (x) F_i) of one contact, r_ij = x_j - x_i = (a_i + a_j + h) n, F_i the
    contact force on i: repulsive normal spring -k_n abar |h| n plus the tangential
    spring +k_t abar u_t (i is pulled along the stretch of j relative to i).
    docs/physics.md ("Stress and observables"): sigma_C = -(1/V) sum r_ij (x) F_ij (F_ij on j = -F_i), so
    sigma_C [sigma0] = (6 pi / V) sym(r_ij (x) F_i) in the code's units."""
    abar = 0.5 * (ai + aj)
    F_i = -kn * abar * abs(h) * n + kt * abar * ut
    M = (ai + aj + h) * np.outer(n, F_i)
    M = 0.5 * (M + M.T)
    return np.array([M[0, 0], M[0, 1], M[0, 2], M[1, 1], M[1, 2], M[2, 2]])


@given(ai=st.sampled_from([1.0, 2.0, 4.0]), aj=st.sampled_from([1.0, 3.0, 12.0]), h=st.floats(-0.05, -1e-3),
       seed=st.integers(0, 2 ** 31 - 1))
@settings(max_examples=60, deadline=None)
def test_contact_virial_is_r_outer_f(ai, aj, h, seed):
    """contact_virial of a two-sphere contact with normal and tangential force at a
    random orientation and unequal radii: per component sym(r_ij (x) F_i), with
    the forces of the contact law stated independently.
    Fails on a 10 % error in the virial (r -> 1.1 r in contact_virial)."""
    rng = np.random.default_rng(seed)
    n = random_unit(rng)
    t = rng.normal(size=3)
    t -= (t @ n) * n
    kn, mu = 1000.0, 1.0
    kt = K_T_OVER_K_N * kn
    abar = 0.5 * (ai + aj)
    # a stretch at 40 % of the Coulomb bound
    ut = 0.4 * mu * (kn * abar * abs(h) - 1.0) / (kt * abar) * unit(t)
    radius = np.array([ai, aj])
    pi, pj = np.array([0], np.int64), np.array([1], np.int64)
    nvec, dist, gap = n.reshape(1, 3).copy(), np.array([ai + aj + h]), np.array([h])
    b, fn, ft, fr = np.zeros(12), np.zeros(1), np.zeros((1, 3)), np.zeros(1, np.int64)
    uts = ut.reshape(1, 3).copy()
    contact_forces(radius, pi, pj, nvec, dist, gap, uts, kn, kt, mu, 1.0, b, fn, ft, fr)
    out = np.zeros((3, 6))
    contact_virial(pi, pj, nvec, dist, gap, fn, ft, np.array([1], np.int64), out)
    expect = analytic_contact_stress(ai, aj, h, n, ut, kn, kt)
    np.testing.assert_allclose(out[1], expect, rtol=0, atol=1e-12 * np.abs(expect).max())
    assert np.all(out[0] == 0) and np.all(out[2] == 0)
    # compressed contact: positive pressure
    assert out[1][0] + out[1][3] + out[1][5] < 0


def _two_sphere_run(n, ut, h=-0.02, delta=2.0, kn=1000.0, L=20.0, **kw):
    """One engine step of a small (a_S) and a large (delta a_S) sphere in contact in a
    box of side L, with tangential stretch ``ut``; kt_ratio from the SimParams
    defaults.  Returns the sample row and the params."""
    n = unit(n)
    x0 = np.array([0.4, 0.45, 0.5]) * L
    pos = np.array([x0, x0 + (1.0 + delta + h) * n])
    state = SimState(pos=pos, radius=np.array([1.0, delta]), species=np.array([0, 1], np.int64), L=L,
                     kn=kn, pi=np.array([0], np.int64), pj=np.array([1], np.int64),
                     ut=np.asarray(ut, float).reshape(1, 3).copy(), na_disp=np.zeros((2, 3)))
    p = SimParams(delta=delta, alpha=0.5, phi=0.3, stress=10.0, n_particles=2, kn=kn, strain=1e-9,
                  transient_strain=0.0, max_steps=2, **kw)
    s = Simulation(p, state=state).run()
    assert s.step == 1 and len(s.samples) == 1
    return s.samples[0], p


def test_engine_books_the_contact_stress_with_6pi_over_V():
    """The contact shear stress the engine books in one step (sample:
    eta_r_contact_LS * shear_rate) equals (6 pi / L^3) sym(r (x) F_i)_xy of the
    analytic contact forces (normal k_n abar |h|, tangential k_t abar u_t with
    k_t = k_n/2), for an LS contact at an oblique orientation; the contact
    count is booked in the LS class.
    Fails on: 6 pi -> 6.6 pi in Simulation.stress_factor, r -> 1.1 r in contact_virial."""
    rng = np.random.default_rng(4)
    n = random_unit(rng)
    t = unit(np.cross(n, rng.normal(size=3)))
    ut = 0.01 * t
    h, kn, L, delta = -0.02, 1000.0, 20.0, 2.0
    row, p = _two_sphere_run(n, ut, h=h, delta=delta, kn=kn, L=L)
    expect = 6.0 * math.pi / L ** 3 * analytic_contact_stress(1.0, delta, h, n, ut, kn, K_T_OVER_K_N * kn)
    booked = row[COL("eta_r_contact_LS")] * row[COL("shear_rate")]
    assert booked == pytest.approx(expect[1], rel=1e-9)
    assert row[COL("eta_r_contact_SS")] == 0.0 and row[COL("eta_r_contact_LL")] == 0.0
    assert row[COL("contacts_LS")] == 1.0


def test_engine_tangential_stiffness_is_half_the_normal():
    """k_t = k_n / 2 (docs/physics.md, "Contacts") on the engine's path (Simulation passes
    p.kt_ratio * kn, kt_ratio from the SimParams defaults).  The contact lies
    along y and its spring is stretched by u_t along x, so the normal force
    has no xy stress and the contact shear stress is the tangential spring's
    alone: sigma_xy = (6 pi / V) r F_t / 2 with F_t = k_t abar u_t.
    Fails on: kt_ratio default 1.0, k_t = k_n in the engine call."""
    h, kn, L, delta = -0.02, 1000.0, 20.0, 2.0
    u = 0.01
    row, p = _two_sphere_run([0.0, 1.0, 0.0], [u, 0.0, 0.0], h=h, delta=delta, kn=kn, L=L)
    abar = 0.5 * (1.0 + delta)
    r = 1.0 + delta + h
    F_t = K_T_OVER_K_N * kn * abar * u
    assert F_t < 1.0 * (kn * abar * abs(h) - 1.0)  # below the Coulomb bound (mu = 1)
    booked = row[COL("eta_r_contact_LS")] * row[COL("shear_rate")]
    assert booked == pytest.approx(6.0 * math.pi / L ** 3 * 0.5 * r * F_t, rel=1e-9)
