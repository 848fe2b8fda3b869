"""Contact law: normal spring, Coulomb bound, critical load switching, spring reset."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from susp_cli.sim.contacts import contact_forces, contact_virial, sliding_velocities


def two_spheres(a0, a1, h, n=(1.0, 0.0, 0.0)):
    n = np.asarray(n, float) / np.linalg.norm(n)
    radius = np.array([a0, a1])
    pi = np.array([0], np.int64)
    pj = np.array([1], np.int64)
    nvec = n.reshape(1, 3).copy()
    dist = np.array([a0 + a1 + h])
    gap = np.array([h])
    return radius, pi, pj, nvec, dist, gap


def forces(radius, pi, pj, nvec, dist, gap, ut, kn=100.0, kt=50.0, mu=1.0, f0=1.0):
    b = np.zeros(12)
    fn = np.zeros(1)
    ft = np.zeros((1, 3))
    fr = np.zeros(1, np.int64)
    ov = contact_forces(radius, pi, pj, nvec, dist, gap, ut, kn, kt, mu, f0, b, fn, ft, fr)
    return b, fn[0], ft[0], fr[0], ov


@given(a1=st.floats(1.0, 12.0), h=st.floats(-0.3, -1e-6), ux=st.floats(-1, 1), uy=st.floats(-1, 1),
       uz=st.floats(-1, 1), kn=st.floats(1.0, 1e5), mu=st.floats(0.0, 2.0))
@settings(max_examples=200, deadline=None)
# tiny stretches and friction coefficients: the bound must hold in the subnormal range too
@example(a1=4.0, h=-0.01, ux=1e-160, uy=-2e-160, uz=1e-161, kn=1e5, mu=1e-160)
@example(a1=1.0, h=-0.3, ux=0.5, uy=0.1, uz=-0.7, kn=1e5, mu=1e-160)
def test_coulomb_bound_and_critical_load(a1, h, ux, uy, uz, kn, mu):
    geo = two_spheres(1.0, a1, h, n=(0.3, 0.9, -0.2))
    ut = np.array([[ux, uy, uz]])
    b, fn, ft, fric, ov = forces(*geo, ut, kn=kn, kt=0.5 * kn, mu=mu)
    abar = 0.5 * (1.0 + a1)
    assert fn == pytest.approx(kn * abar * (-h))
    assert ov == pytest.approx(-h / abar)
    n = geo[3][0]
    # tangential force is tangential and within the bound mu (F_n - F0)
    assert abs(ft @ n) <= 1e-9 * (1 + np.linalg.norm(ft))
    if fn < 1.0:
        assert np.all(ft == 0.0) and np.all(ut == 0.0)
        assert fric == 0
    else:
        assert fric == 1
        # a scaled norm: numpy's squares underflow for forces below ~1e-154
        m = np.abs(ft).max()
        ft_norm = m * np.linalg.norm(ft / m) if m > 0 else 0.0
        assert ft_norm <= mu * (fn - 1.0) * (1 + 1e-12) + 1e-300
        np.testing.assert_allclose(ft, 0.5 * kn * abar * ut[0], rtol=1e-12, atol=1e-300)
    # action = reaction; torques T_i = a_i n x F_t, T_j = a_j n x F_t
    np.testing.assert_allclose(b[0:3], -b[6:9], atol=1e-12 * (1 + fn))
    np.testing.assert_allclose(b[3:6], 1.0 * np.cross(n, ft), atol=1e-12 * (1 + fn))
    np.testing.assert_allclose(b[9:12], a1 * np.cross(n, ft), atol=1e-12 * (1 + fn))
    # repulsive normal force on i (points away from j)
    assert b[0:3] @ n < 0


def test_sliding_scales_spring_back_onto_bound():
    geo = two_spheres(1.0, 4.0, -0.01)
    kn = 1000.0
    ut = np.array([[0.0, 5.0, 0.0]])  # far beyond the bound
    b, fn, ft, fric, _ = forces(*geo, ut, kn=kn, kt=500.0, mu=0.7)
    bound = 0.7 * (fn - 1.0)
    assert np.linalg.norm(ft) == pytest.approx(bound)
    assert np.linalg.norm(ut) == pytest.approx(bound / (500.0 * 2.5))
    assert ft[1] > 0  # same direction as the stretch


def test_springs_reset_when_contact_opens():
    geo = two_spheres(1.0, 1.0, 0.01)
    ut = np.array([[0.0, 0.3, 0.1]])
    b, fn, ft, fric, ov = forces(*geo, ut)
    assert fn == 0.0 and ov == 0.0 and np.all(ut == 0) and np.all(b == 0)


def test_spring_projected_on_tangent_plane():
    geo = two_spheres(1.0, 1.0, -0.05, n=(0, 1, 0))
    ut = np.array([[0.01, 0.02, 0.0]])  # has a normal part
    forces(*geo, ut, kn=1000.0)
    assert ut[0, 1] == 0.0 and ut[0, 0] == pytest.approx(0.01)


def test_contact_virial_sign_and_symmetry():
    geo = two_spheres(1.0, 2.0, -0.02, n=(1, -1, 0))
    ut = np.zeros((1, 3))
    b = np.zeros(12)
    fn = np.zeros(1)
    ft = np.zeros((1, 3))
    fr = np.zeros(1, np.int64)
    radius, pi, pj, nvec, dist, gap = geo
    contact_forces(radius, pi, pj, nvec, dist, gap, ut, 100.0, 50.0, 1.0, 1.0, b, fn, ft, fr)
    out = np.zeros((3, 6))
    contact_virial(pi, pj, nvec, dist, gap, fn, ft, np.array([1], np.int64), out)
    s = out[1]
    # compressed contact: positive pressure (negative trace), positive shear stress on the compressional axis
    assert s[0] + s[3] + s[5] < 0
    assert s[1] > 0
    assert np.all(out[0] == 0) and np.all(out[2] == 0)


def test_sliding_velocity_of_rigid_motion_is_zero():
    """Two touching spheres rotating rigidly with the imposed vorticity and moving
    affinely along the flow direction do not slide."""
    geo = two_spheres(1.0, 3.0, 0.0 - 1e-12, n=(1.0, 0.0, 0.0))
    radius, pi, pj, nvec, dist, gap = geo
    rate = 2.0
    # pair along x: the affine flow moves both with the same x velocity (r_y = 0), vorticity -rate/2 e_z
    # non-affine velocities: the pair rotates rigidly with extra W about z
    W = 0.7
    vel = np.zeros(12)
    vel[5] = W
    vel[11] = W
    r = dist[0]
    vel[6 + 1] = W * r  # u_j - u_i = W e_z x (r n)
    # the imposed rotation -rate/2 e_z is a rigid rotation too: add its translation part
    vel[6 + 1] += -0.5 * rate * r
    vt = np.zeros((1, 3))
    smax = sliding_velocities(radius, pi, pj, nvec, gap, vel, rate, vt)
    np.testing.assert_allclose(vt, 0.0, atol=1e-9)
    assert smax < 1e-9
