"""The cost model's state factor: the predicted eta_r and size ratio of a job's
state point scale the N-only benchmark model (susp_cli/sweep/cost.py)."""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.sweep.cost import (CostModel, MeasuredJob, StateFactor, fit_state_factor, load_cost_model,
                                 state_features)

REPO = Path(__file__).resolve().parents[1]
BASE = CostModel((500.0, 1000.0), (50.0, 90.0), 1.1, "test", 1e-3)
STATE = StateFactor(-3.0, 0.9, 1.2, 6.0, "test")


def test_state_features_are_the_wyart_cates_prediction_and_the_volume_mean_radius():
    from susp_cli.commands.predict import build_model

    wc = build_model("yu-standish", 0.64, 0.58)  # `susp predict`'s defaults
    eta, size = state_features(4.0, 0.25, 0.55, 100.0)
    assert eta == pytest.approx(float(wc.evaluate(4.0, 0.25, 0.55, 100.0).eta_r), rel=1e-12)
    assert size == pytest.approx(0.25 + 0.75 * 4.0)
    assert state_features(4.0, 0.0, 0.5, 1.0)[1] == 1.0 == state_features(4.0, 1.0, 0.5, 1.0)[1]
    assert math.isinf(state_features(4.0, 1.0, 0.60, math.inf)[0])  # past the pure frictional 0.58
    assert state_features(4.0, 1.0, 0.5799, math.inf)[0] == 1e3  # capped near jamming


@settings(max_examples=30, deadline=None)
@given(alpha=st.sampled_from([0.0, 0.25, 0.5, 1.0]), stress=st.sampled_from([0.0, 1.0, 100.0, math.inf]),
       phi=st.floats(0.30, 0.56), dphi=st.floats(0.002, 0.02))
def test_a_denser_point_costs_more_and_a_jammed_one_its_fixed_share(alpha, stress, phi, dphi):
    model = dataclasses.replace(BASE, state=STATE)
    lo = model.job_seconds(1000, 6.0, 2e-3, (4.0, alpha, phi, stress))
    hi = model.job_seconds(1000, 6.0, 2e-3, (4.0, alpha, phi + dphi, stress))
    assert hi >= lo > 0
    jammed = model.job_seconds(1000, 6.0, 2e-3, (4.0, alpha, 0.9, stress))
    assert jammed == pytest.approx(90.0 * 6.0)  # seconds_per_strain(1000) x jammed_strain, any target strain
    # no point, or no state factor: the N-only model
    assert model.job_seconds(1000, 6.0, 2e-3) == BASE.job_seconds(1000, 6.0, 2e-3, (4.0, alpha, phi, stress)) \
        == pytest.approx(90.0 * 6.0 * 0.5)


def test_the_fit_recovers_the_factor_it_was_made_from():
    jobs = []
    for delta, alpha, phi, stress, n in [(4, 0.25, 0.5, 1.0, 500), (4, 0.5, 0.55, 100.0, 1000),
                                         (2, 0.5, 0.5, 0.0, 1000), (4, 1.0, 0.52, math.inf, 500),
                                         (4, 0.0, 0.55, 10.0, 1000), (3, 0.4, 0.58, 100.0, 800)]:
        eta, size = state_features(delta, alpha, phi, stress)
        wall = BASE.seconds_per_strain(n) * 4.0 * 0.5 * STATE.flowing_factor(eta, size)  # strain 4, disp_max 2e-3
        jobs.append(MeasuredJob(delta, alpha, phi, stress, n, 4.0, 2e-3, wall, False))
    for n, share in ((1000, 5.0), (500, 6.0), (1000, 9.0)):
        jobs.append(MeasuredJob(4, 1.0, 0.6, 100.0, n, 0.1, 2e-3, BASE.seconds_per_strain(n) * share, True))
    got = fit_state_factor(jobs, BASE, "synthetic")
    assert got.log_scale == pytest.approx(STATE.log_scale, abs=1e-9)
    assert got.eta_exponent == pytest.approx(STATE.eta_exponent, abs=1e-9)
    assert got.size_exponent == pytest.approx(STATE.size_exponent, abs=1e-9)
    assert got.jammed_strain == pytest.approx(6.0)
    assert "6 flowing and 3 jammed" in got.source and "rms factor 1.00" in got.source
    assert fit_state_factor(jobs[:3] + jobs[-1:], BASE, "x") is None  # too few flowing jobs
    assert fit_state_factor(jobs[:6], BASE, "x") is None              # no jammed one


def test_a_model_file_with_and_without_state_factor_loads(tmp_path):
    with_state = dataclasses.replace(BASE, state=STATE)
    path = tmp_path / "m.json"
    path.write_text(with_state.to_json())
    got = load_cost_model(path)
    assert got.state == STATE and got.n == BASE.n
    d = json.loads(with_state.to_json())
    del d["state"]  # a model written before the state factor
    path.write_text(json.dumps(d))
    assert load_cost_model(path).state is None
    d["state"] = {**dataclasses.asdict(STATE), "jammed_strain": -1.0}
    path.write_text(json.dumps(d))
    assert load_cost_model(path).source.startswith("placeholder")  # refused, not half-read


def test_the_shipped_model_is_the_fit_of_the_shipped_job_files():
    """susp_cli/data/cost_model.json's state factor is what benchmarks/cost_model.py
    fits from the job files it names (all shipped in docs/data/; job files that
    campaigns add later do not change it until the script is rerun)."""
    from susp_cli.sweep.cost import packaged_model_path

    sys.path.insert(0, str(REPO / "benchmarks"))
    try:
        from cost_model import measured_jobs
    finally:
        sys.path.pop(0)
    shipped = load_cost_model()
    files = json.loads(packaged_model_path().read_text())["state"]["job_files"]
    assert len(files) > 50 and all(f.startswith("docs/data/") for f in files)
    used: list[str] = []
    jobs = measured_jobs([str(REPO / f) for f in files], used)
    assert len(used) == len(files)  # every one still there and readable
    fit = fit_state_factor(jobs, dataclasses.replace(shipped, state=None), "x")
    assert shipped.state is not None and fit is not None
    for key in ("log_scale", "eta_exponent", "size_exponent", "jammed_strain"):
        assert getattr(shipped.state, key) == pytest.approx(getattr(fit, key), rel=1e-9), key
