"""Grid expansion and job identity: every combination once, ids that depend on the physics only."""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.sim.params import SimParams
from susp_cli.spec import parse_spec
from susp_cli.sweep.grid import NON_IDENTITY_FIELDS, expand, job_id, realization_seed

REPO = Path(__file__).resolve().parent.parent


def spec_of(**over):
    d = {"name": "g", "system": {"n_particles": 300},
         "grid": {"delta": [2, 4], "alpha": [0.0, 0.25, 0.5], "phi": [0.5, 0.55], "stress": [1, 10, 100],
                  "realizations": 3},
         "run": {"strain": 3, "transient_strain": 1, "seed": 4}}
    for k, v in over.items():
        section, key = k.split("__")
        d.setdefault(section, {})[key] = v
    return parse_spec(d)


def test_every_grid_combination_is_one_job_with_a_unique_id():
    spec = spec_of()
    jobs = expand(spec)
    g = spec.grid
    assert len(jobs) == 2 * 3 * 2 * 3 * 3
    want = set(itertools.product(g.delta, g.alpha, g.phi, g.stress, range(g.realizations)))
    assert {(j.delta, j.alpha, j.phi, j.stress, j.realization) for j in jobs} == want
    assert len({j.job_id for j in jobs}) == len(jobs)
    for j in jobs:
        p = j.params
        assert (p.delta, p.alpha, p.phi, p.stress) == (j.delta, j.alpha, j.phi, j.stress)
        assert p.seed == realization_seed(4, j.realization)
        assert j.job_id == job_id(p)
        assert (p.n_particles, p.strain, p.transient_strain) == (300, 3.0, 1.0)


def test_ids_are_the_same_in_another_process():
    # no dependence on hash randomisation, object ids or import order
    code = ("import json; from susp_cli.spec import load_spec; from susp_cli.sweep.grid import expand; "
            f"s, _ = load_spec({str(REPO / 'configs' / 'quick.yaml')!r}); print(json.dumps([j.job_id for j in expand(s)]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO,
                         env={"PYTHONHASHSEED": "123", "PATH": "/usr/bin:/bin", "PYTHONPATH": str(REPO)})
    from susp_cli.spec import load_spec

    spec, _ = load_spec(REPO / "configs" / "quick.yaml")
    assert json.loads(out.stdout) == [j.job_id for j in expand(spec)]


def _other_value(name: str, value):
    """A different valid value of a SimParams field."""
    base = SimParams().model_dump()
    if name == "psd":  # a polydisperse suspension in place of the bidisperse one
        from susp_cli.sim.params import PsdParams

        return PsdParams(name="three sizes", radius=(1.0, 2.0, 3.0), volume_fraction=(0.2, 0.3, 0.5), a_s=1.0)
    candidates = [1, 2, 0.5, 0.3, 1e-4, 0.01, 0.9]
    if isinstance(value, str):  # a Literal field: its other allowed values
        import typing

        candidates = [c for c in typing.get_args(SimParams.model_fields[name].annotation) if c != value]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        candidates = [value * 1.1, value * 0.9, value + 1, value + 0.01] + candidates
    for c in candidates:
        if isinstance(SimParams.model_fields[name].default, int) and name != "kn":
            c = int(round(c)) if int(round(c)) != value else int(round(c)) + 1
        try:
            SimParams(**{**base, name: c})
        except ValueError:
            continue
        if c != value:
            return c
    raise AssertionError(f"no other valid value for {name}")


@pytest.mark.parametrize("name", sorted(SimParams.model_fields))
def test_the_id_changes_with_every_parameter_that_changes_the_result(name):
    base = SimParams()
    other = SimParams(**{**base.model_dump(), name: _other_value(name, getattr(base, name))})
    if name in NON_IDENTITY_FIELDS:
        assert job_id(other) == job_id(base)  # output-only knobs: changing them reruns nothing
    else:
        assert job_id(other) != job_id(base)


def test_execution_settings_and_grid_order_do_not_change_ids():
    ids = {tuple(j.point.values()): j.job_id for j in expand(spec_of())}
    shuffled = expand(spec_of(grid__alpha=[0.5, 0.0, 0.25], grid__stress=[100, 1, 10],
                              execution__workers=7, execution__scheduler="tcp://127.0.0.1:8786",
                              run__checkpoint_interval=0.1))
    assert {tuple(j.point.values()): j.job_id for j in shuffled} == ids


def test_overlapping_campaigns_share_the_jobs_they_have_in_common():
    a = {(j.alpha, j.realization): j.job_id for j in expand(spec_of(grid__alpha=[0.0, 0.25], grid__delta=[4],
                                                                    grid__phi=[0.5], grid__stress=[1]))}
    b = {(j.alpha, j.realization): j.job_id for j in expand(spec_of(grid__alpha=[0.25, 1.0], grid__delta=[4],
                                                                    grid__phi=[0.5], grid__stress=[1],
                                                                    grid__realizations=5))}
    for r in range(3):
        assert a[(0.25, r)] == b[(0.25, r)]
    assert a[(0.0, 0)] not in b.values()
    # another campaign seed gives other initial configurations, hence other jobs
    c = {j.job_id for j in expand(spec_of(run__seed=5))}
    assert not c & {j.job_id for j in expand(spec_of())}


def test_n_particles_by_delta_applies_to_its_delta_only():
    spec = spec_of(system__n_particles_by_delta={4: 1200})
    assert {(j.delta, j.params.n_particles) for j in expand(spec)} == {(2.0, 300), (4.0, 1200)}


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**40), n=st.integers(2, 50))
def test_realization_seeds_are_distinct_deterministic_and_valid(seed, n):
    seeds = [realization_seed(seed, r) for r in range(n)]
    assert len(set(seeds)) == n
    assert seeds == [realization_seed(seed, r) for r in range(n)]
    assert all(0 <= s < 2**32 for s in seeds)
    assert seeds != [realization_seed(seed + 1, r) for r in range(n)]


def test_shipped_job_files_keep_their_ids_and_their_physics():
    """Job files written before a parameter existed are read with the value the
    engine then used, not today's default (contact_lever: radius; integrator:
    euler), and hash to the id they were filed under."""
    import xarray as xr

    from susp_cli.sim.params import LATER_FIELDS_NEUTRAL, params_from_json
    from susp_cli.sweep.grid import job_id

    files = sorted((REPO / "docs" / "data" / "validation" / "jobs").glob("*.nc"))[:5]
    assert files
    for path in files:
        with xr.open_dataset(path) as ds:
            text = ds.attrs["params_json"]
        assert "contact_lever" not in text
        p = params_from_json(text)
        for name, value in LATER_FIELDS_NEUTRAL.items():
            assert getattr(p, name) == value
        assert job_id(p) == path.stem
    # and every shipped job file of every campaign is filed under the id of its parameters
    every = sorted((REPO / "docs" / "data").glob("*/jobs/*.nc"))
    assert len(every) > 50
    for path in every:
        with xr.open_dataset(path) as ds:
            assert job_id(params_from_json(ds.attrs["params_json"])) == path.stem, path


def _psd_params():
    """The parameters of a job of a log-normal PSD campaign (computed radii and fractions)."""
    spec = parse_spec({"name": "p", "system": {"n_particles": 200, "psd": [{"name": "ln", "lognormal": [10, 0.3],
                                                                              "n_classes": 40}]},
                       "grid": {"phi": [0.55], "stress": [100]}, "run": {"strain": 2, "transient_strain": 1}})
    return expand(spec)[0].params


def _nudged(params, field_path, factor):
    """params with the floats at field_path (a top-level name, or 'psd.radius') moved by
    ``factor`` relative, or by one unit in the last place when factor is None."""
    data = params.model_dump(mode="json")
    def move(x):
        return float(np.nextafter(x, np.inf)) if factor is None else x * (1 + factor)
    if field_path.startswith("psd."):
        key = field_path.split(".", 1)[1]
        data["psd"][key] = [move(x) for x in data["psd"][key]]
    else:
        data[field_path] = move(data[field_path])
    return SimParams.model_validate(data)


@pytest.mark.parametrize("field_path", ["psd.radius", "psd.volume_fraction", "delta", "alpha"])
def test_a_computed_parameter_off_in_its_last_bit_keeps_the_job_id(field_path):
    """A log-normal PSD's radii and its equivalent mixture's delta and alpha are
    computed with exp/log, whose last bits differ between CPUs: the job must keep
    its id there (or a campaign does not resume on another machine), while a real
    change of 1e-8 relative is another job."""
    p = _psd_params()
    assert job_id(_nudged(p, field_path, None)) == job_id(p)
    assert job_id(_nudged(p, field_path, 1e-8)) != job_id(p)


@settings(max_examples=200, deadline=None)
@given(x=st.floats(1e-6, 1e6, allow_nan=False), digits=st.integers(1, 10))
def test_a_typed_value_enters_the_id_as_typed(x, digits):
    """Rounding to 10 significant digits leaves every value typed with 10 or fewer,
    so the ids of the job files written before the rounding stand."""
    from susp_cli.sim.params import identity_json

    typed = float(f"{x:.{digits}g}")
    p = SimParams(stress=typed)
    assert json.loads(identity_json(p))["stress"] == typed


def test_a_checkpoint_off_in_its_last_bit_resumes(tmp_path):
    """The checkpoint of a PSD job written on one machine is that job's on another,
    whose computed radii differ in the last bit; a checkpoint of other physics is refused."""
    from susp_cli import jobrun
    from susp_cli.sim import engine

    p = _psd_params()
    st0 = engine.initial_state(p)
    ck = tmp_path / "a.ckpt"
    jobrun.save_checkpoint(ck, p, st0)
    assert jobrun.inspect_checkpoint(ck, _nudged(p, "psd.radius", None))[0] is not None
    state, why = jobrun.inspect_checkpoint(ck, _nudged(p, "psd.radius", 1e-6))
    assert state is None and "another run's checkpoint" in why
