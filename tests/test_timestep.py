"""The default time step (Euler, disp_max 2e-3) against LF_DEM's Euler at
disp_max 1e-3, from the same sheared state of a dense frictional suspension.

Halving the number of steps per strain must leave the dynamics as they were:
eta_r over a window, the overlaps and the frictional fraction agree far
inside their statistical errors, and the default takes half the steps (a step
past its stability limit would amplify the stiff spring modes, the
velocities, and with them the step count).  The full check at the reference
point (three seeds, strain 7.2) is in docs/validation.md; the measured
window errors of every integrator are in benchmarks/timestep.py.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

from susp_cli.sim.engine import Simulation
from susp_cli.sim.params import SimParams


@pytest.fixture(scope="module")
def sheared_state():
    p = SimParams(delta=2.0, alpha=0.5, phi=0.56, stress=100.0, kn=1e4, n_particles=100, seed=4,
                  strain=10.0, transient_strain=1.0)
    sim = Simulation(p)
    while sim.s.strain < 0.3:
        sim.step()
    assert (sim._gap < 0).sum() > 50  # a contact network has formed
    return p, sim.s


def _window(p, state, window=0.02, **update):
    q = p.model_copy(update=update)
    st = copy.deepcopy(state)
    st.ab_dt = 0.0
    sim = Simulation(q, state=st)
    g0, t0, steps, ov, fric = st.strain, st.time, 0, [], []
    while sim.s.strain < g0 + window:
        sim.step()
        steps += 1
        touching = sim._gap < 0
        ov.append(float(np.max(-sim._gap[touching] / 1.5, initial=0.0)))
        fric.append(float(sim._fric[touching].mean()) if touching.any() else 0.0)
    eta = q.stress * (sim.s.time - t0) / (sim.s.strain - g0)
    return eta, steps / (sim.s.strain - g0), float(np.mean(ov)), float(np.mean(fric))


def test_default_step_keeps_the_dynamics_of_lfdem_euler(sheared_state):
    p, state = sheared_state
    default = SimParams()
    assert default.integrator == "euler"
    eta_ref, spg_ref, ov_ref, fr_ref = _window(p, state, disp_max=1e-3)
    eta, spg, ov, fr = _window(p, state, disp_max=default.disp_max)
    ratio = default.disp_max / 1e-3
    assert spg == pytest.approx(spg_ref / ratio, rel=0.1)
    assert eta == pytest.approx(eta_ref, rel=0.01)
    assert ov == pytest.approx(ov_ref, rel=0.01)
    assert fr == pytest.approx(fr_ref, abs=0.01)


def test_ab2_is_more_accurate_than_euler_at_equal_step(sheared_state):
    """Adams-Bashforth 2 against a fine Euler reference (disp_max 1.25e-4): its
    eta_r error at disp_max 1e-3 is below Euler's at the same step (measured
    3.2e-4 against 4.2e-4; a wrong weight would make it first order with a
    larger constant). The reference is 8 times finer than the step tested:
    with a 4 times finer one (2.5e-4, Euler's own error 6e-5) the margin was
    within the reference's error."""
    p, state = sheared_state
    eta_fine, *_ = _window(p, state, disp_max=1.25e-4)
    eta_e, *_ = _window(p, state, disp_max=1e-3)
    eta_a, *_ = _window(p, state, disp_max=1e-3, integrator="ab2")
    err_e, err_a = abs(eta_e / eta_fine - 1), abs(eta_a / eta_fine - 1)
    assert err_a < max(err_e, 1e-5)
