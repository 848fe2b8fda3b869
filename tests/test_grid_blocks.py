"""A spec with a list of grids (near jamming each branch and composition has its own phi
values): the union of their combinations runs, each job once; results.nc spans the union,
and its other points are `not_in_grid`, neither missing nor counted by show and fit."""

from __future__ import annotations

import io
import itertools
import json
import math

import numpy as np
import pytest
import xarray as xr
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from rich.console import Console

from sweep_fakes import JAM_PHI, fake_eta_r
from susp_cli.analysis import realization_stats
from susp_cli.errors import InputError
from susp_cli.schema import NOT_IN_GRID
from susp_cli.spec import parse_spec
from susp_cli.sweep.grid import expand, realization_seed
from susp_cli.sweep.runner import run_campaign

FAKE = "sweep_fakes:fake_job"
BASE = {"name": "blocks", "system": {"n_particles": 60}, "run": {"strain": 0.5, "transient_strain": 0.1}}

# the frictionless branch nearer its (higher) jamming point than the frictional one
BLOCKS = [
    {"delta": [2], "alpha": [0.0, 0.5], "phi": [0.45, 0.5, 0.55], "stress": [0], "realizations": 2},
    {"delta": [2], "alpha": [0.5], "phi": [0.3, 0.4, 0.45], "stress": [math.inf]},
]


def spec_of(grid, **extra):
    return parse_spec({**BASE, "grid": grid, **extra})


def product_points(block):
    first = block.get("first_realization", 0)
    return {(d, a, p, s, r) for d, a, p, s, r in itertools.product(
        block["delta"], block["alpha"], block["phi"], block["stress"],
        range(first, first + block.get("realizations", 1)))}


def test_the_union_of_the_grids_runs_each_job_once_with_the_ids_of_a_single_grid():
    spec = spec_of(BLOCKS)
    jobs = expand(spec)
    got = [(j.delta, j.alpha, j.phi, j.stress, j.realization) for j in jobs]
    want = product_points(BLOCKS[0]) | product_points(BLOCKS[1])
    assert len(got) == len(set(got)) == len(want) and set(got) == want
    # the same physics, the same job: a block's job is the job a one-grid spec of that block runs
    for block in BLOCKS:
        single = {(j.delta, j.alpha, j.phi, j.stress, j.realization): j.job_id for j in expand(spec_of(block))}
        for j in jobs:
            key = (j.delta, j.alpha, j.phi, j.stress, j.realization)
            if key in single:
                assert j.job_id == single[key]
    # grid is the union: every value some block gives, sorted
    assert spec.grid.phi == [0.3, 0.4, 0.45, 0.5, 0.55] and spec.grid.stress == [0.0, math.inf]
    assert spec.grid.alpha == [0.0, 0.5] and spec.grid.realizations == 2


@settings(max_examples=40, deadline=None)
@given(st.lists(st.fixed_dictionaries({
    "alpha": st.lists(st.sampled_from([0.0, 0.25, 0.5, 1.0]), min_size=1, max_size=3, unique=True),
    "phi": st.lists(st.sampled_from([0.3, 0.4, 0.5, 0.55]), min_size=1, max_size=3, unique=True),
    "stress": st.lists(st.sampled_from([0.0, 1.0, math.inf]), min_size=1, max_size=2, unique=True),
    "realizations": st.integers(1, 3), "first_realization": st.integers(0, 3)}), min_size=1, max_size=4))
def test_overlapping_grids_give_exactly_the_union_of_their_points(blocks):
    blocks = [{"delta": [2.0], **b} for b in blocks]
    spec = spec_of(blocks)
    jobs = expand(spec)
    got = [(j.delta, j.alpha, j.phi, j.stress, j.realization) for j in jobs]
    want = set().union(*(product_points(b) for b in blocks))
    assert len(got) == len(set(got)) and set(got) == want
    assert len({j.job_id for j in jobs}) == len(jobs)
    # the union's realizations span every block's, from the lowest index to the highest
    real = {p[-1] for p in want}
    assert list(spec.grid.realization_indices) == list(range(min(real), max(real) + 1))
    assert {j.params.seed for j in jobs} == {realization_seed(spec.run.seed, r) for r in real}


def test_a_grid_that_starts_at_a_later_realization_runs_packings_of_its_own(tmp_path):
    """first_realization: a grid runs realizations first ... first + n - 1, with their
    own seeds; another grid's jobs keep their ids, and results.nc spans both sets of
    indices, each point's others not_in_grid.  (At an exact limit the pure ends alpha 0
    and 1 of one realization are one packing scaled: configs/fig2_jamming.yaml runs
    alpha 1 from realization 2.  The fake job needs a finite stress.)"""
    ends = [{"delta": [2], "alpha": [0.0], "phi": [0.3, 0.4], "stress": [1], "realizations": 2},
            {"delta": [2], "alpha": [1.0], "phi": [0.3, 0.4], "stress": [1], "realizations": 2,
             "first_realization": 2}]
    spec = spec_of(ends)
    jobs = expand(spec)
    assert sorted({(j.alpha, j.realization) for j in jobs}) == [(0.0, 0), (0.0, 1), (1.0, 2), (1.0, 3)]
    for j in jobs:
        assert j.params.seed == realization_seed(spec.run.seed, j.realization)
    # four seeds in all: no (phi, seed) runs twice
    assert len({(j.phi, j.params.seed) for j in jobs}) == len(jobs) == 8
    # alpha 0's jobs are those of a spec without the key; alpha 1's are not realizations 0, 1
    plain = {j.job_id for j in expand(spec_of(ends[0]))}
    assert plain == {j.job_id for j in jobs if j.alpha == 0.0}
    assert not {j.job_id for j in expand(spec_of({**ends[1], "first_realization": 0}))} & {j.job_id for j in jobs}
    # one grid on its own: results over its indices only; the key survives the spec's JSON
    one = spec_of(ends[1])
    assert list(one.grid.realization_indices) == [2, 3]
    for s in (spec, one):
        assert [j.job_id for j in expand(parse_spec(json.loads(s.model_dump_json())))] == \
            [j.job_id for j in expand(s)]
    out = tmp_path / "out"
    text = yaml.safe_dump({**BASE, "grid": ends})
    assert run_campaign(spec, text, out, workers=1, job_fn=FAKE, console=Console(file=io.StringIO())) == 0
    with xr.open_dataset(out / "results.nc") as f:
        ds = f.load()
    assert ds["realization"].values.tolist() == [0, 1, 2, 3]
    status = ds["status"].astype(str).sel(delta=2.0, stress=1.0)
    assert set(status.sel(alpha=0.0, realization=[2, 3]).values.ravel()) == {NOT_IN_GRID}
    assert set(status.sel(alpha=1.0, realization=[0, 1]).values.ravel()) == {NOT_IN_GRID}
    assert set(status.sel(alpha=1.0, realization=[2, 3]).values.ravel()) == {"ok"}
    for j in jobs:
        assert float(ds["eta_r"].sel(**j.point)) == pytest.approx(fake_eta_r(j.params), rel=1e-12)
    assert int(realization_stats(ds)["n_total"].sel(delta=2.0, alpha=1.0, phi=0.3, stress=1.0)) == 2


@pytest.mark.parametrize("block, message", [
    ({"first_realization": -1}, "grid.first_realization = -1: must be"),
    # the value as YAML spells it
    ({"first_realization": None}, "grid.first_realization = null: must be an integer in [0, 999]"),
    ({"first_realization": True}, "grid.first_realization = true: must be an integer in [0, 999]"),
    ({"first_realization": 999, "realizations": 2},
     "grid.first_realization = 999: with realizations = 2 the last index would be 1000; indices run 0 to 999"),
])
def test_a_bad_first_realization_is_named(block, message):
    with pytest.raises(InputError) as exc:
        spec_of({**BLOCKS[1], **block})
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_a_list_of_grids_round_trips_through_its_json_and_one_grid_serialises_as_before():
    spec = spec_of(BLOCKS)
    data = json.loads(spec.model_dump_json())
    assert isinstance(data["grid"], list) and len(data["grid"]) == 2 and "grid_blocks" not in data
    assert [j.job_id for j in expand(parse_spec(data))] == [j.job_id for j in expand(spec)]
    one = json.loads(spec_of(BLOCKS[0]).model_dump_json())
    assert isinstance(one["grid"], dict) and "grid_blocks" not in one


@pytest.mark.parametrize("grid, message", [
    ([], "grid: must not be an empty list"),
    ([BLOCKS[0], {**BLOCKS[1], "alpha": [1.5]}], "grid[1].alpha[0] = 1.5: must be a number in [0, 1]"),
    ([BLOCKS[0], 3], "grid[1] = 3: must be a mapping with keys delta, alpha, phi, stress, realizations"),
    ([{**BLOCKS[0], "phi": [0.5, 0.5]}], "grid[0].phi[1] = 0.5: duplicate value"),
    ([BLOCKS[0], {k: v for k, v in BLOCKS[1].items() if k != "delta"}], "grid[1].delta: missing"),
    ([{**BLOCKS[0], "stres": [1]}], "grid[0].stres: unknown key (did you mean stress?)"),
])
def test_a_bad_grid_in_the_list_is_named_by_its_index(grid, message):
    with pytest.raises(InputError) as exc:
        spec_of(grid)
    assert message in str(exc.value)
    assert "\n" not in str(exc.value)


def test_a_psd_campaign_checks_each_grid_of_its_list():
    """With system.psd the composition comes from each PSD: a grid of the list that
    names delta is refused by its index, and a list without them runs the union."""
    system = {"n_particles": 500, "psd": [{"name": "ln03", "lognormal": [10, 0.3]}]}
    blocks = [{"phi": [0.5], "stress": [0]}, {"phi": [0.55], "stress": [math.inf]}]
    spec = parse_spec({**BASE, "system": system, "grid": blocks})
    assert len(expand(spec)) == 2 and spec.grid.phi == [0.5, 0.55]
    with pytest.raises(InputError, match=r"grid\[1\]\.delta: not with system.psd"):
        parse_spec({**BASE, "system": system, "grid": [blocks[0], {**blocks[1], "delta": [4]}]})


def test_the_hidden_key_is_not_a_spec_key():
    with pytest.raises(InputError, match="grid_blocks: unknown key"):
        parse_spec({**BASE, "grid": BLOCKS[0], "grid_blocks": [BLOCKS[1]]})


def test_the_box_check_uses_the_densest_phi_each_composition_runs_at():
    # delta 12, N 8000: the box of alpha 0.9 is too small for its large pairs at phi 0.6, not at 0.3;
    # alpha 0.5 fits at 0.6.  The union holds (alpha 0.9, phi 0.6), but no grid runs it
    dilute = {"delta": [12], "alpha": [0.9], "phi": [0.3], "stress": [1]}
    dense = {"delta": [12], "alpha": [0.5], "phi": [0.6], "stress": [1]}
    system = {"n_particles": 8000}
    ok = parse_spec({**BASE, "system": system, "grid": [dilute, dense]})
    assert len(expand(ok)) == 2
    with pytest.raises(InputError, match=r"system.n_particles = 8000: .*grid point delta 12, alpha 0\.9"):
        parse_spec({**BASE, "system": system, "grid": [{**dilute, "phi": [0.3, 0.6]}, dense]})


def test_a_campaign_of_grids_fills_only_its_points_and_show_and_fit_leave_the_rest_out(tmp_path, capsys):
    grid = [{"delta": [2], "alpha": [0.5], "phi": [0.3, 0.4, 0.5, JAM_PHI + 0.01], "stress": [1.0],
             "realizations": 2},
            {"delta": [2], "alpha": [0.0, 0.5], "phi": [0.2, 0.3], "stress": [10.0]}]
    spec = spec_of(grid)
    text = yaml.safe_dump({**BASE, "grid": grid})
    out = tmp_path / "out"
    assert run_campaign(spec, text, out, workers=1, job_fn=FAKE, console=Console(file=io.StringIO())) == 0
    with xr.open_dataset(out / "results.nc") as f:
        ds = f.load()
    jobs = expand(spec)
    status = ds["status"].astype(str)
    assert int((status != NOT_IN_GRID).sum()) == len(jobs) == ds.attrs["n_jobs"]
    assert ds.attrs["n_missing"] == 0
    for j in jobs:
        pt = ds.sel(**j.point)
        assert str(pt["status"].values) == ("jammed" if j.phi >= JAM_PHI else "ok")
        if j.phi < JAM_PHI:
            assert float(pt["eta_r"]) == pytest.approx(fake_eta_r(j.params), rel=1e-12)
    # a point of the union no grid names: no job, no number
    outside = ds.sel(delta=2.0, alpha=0.0, phi=0.5, stress=1.0)
    assert set(outside["status"].values.astype(str)) == {NOT_IN_GRID}
    assert np.isnan(outside["eta_r"].values).all()
    # realization 1 exists only in the first grid
    assert str(ds.sel(delta=2.0, alpha=0.5, phi=0.2, stress=10.0, realization=1)["status"].values) == NOT_IN_GRID
    st_ = realization_stats(ds)
    assert int(st_["n_total"].sel(delta=2.0, alpha=0.5, phi=0.3, stress=1.0)) == 2
    assert int(st_["n_total"].sel(delta=2.0, alpha=0.5, phi=0.3, stress=10.0)) == 1
    assert int(st_["n_total"].sel(delta=2.0, alpha=0.0, phi=0.5, stress=1.0)) == 0
    assert int(st_["n_missing"].sum()) == 0

    from typer.testing import CliRunner

    from susp_cli.cli import app

    res = CliRunner().invoke(app, ["show", str(out / "results.nc")], terminal_width=200)
    assert res.exit_code == 0, res.output
    # the jobs table counts the jobs, not the union's points: ok, jammed, failed, missing, total
    counts = next(line for line in res.output.split("jobs", 1)[1].splitlines() if line.count("│") == 6)
    assert [int(c) for c in counts.split("│")[1:-1]] == [10, 2, 0, 0, len(jobs)]
    # alpha 0 runs only phi 0.2 and 0.3: its rows at 0.4, 0.5 are not printed, and no cell says "-" for a non-job
    rows = [line.split("│")[1:-1] for line in res.output.splitlines() if line.count("│") >= 4]
    alpha0 = [[c.strip() for c in r] for r in rows if r[1].strip() == "0"]
    assert sorted(float(r[2]) for r in alpha0) == [0.2, 0.3]
    assert all(r[3] == "" for r in alpha0)  # stress 1 is not run at alpha 0
    res = CliRunner().invoke(app, ["fit", str(out / "results.nc"), "-o", str(tmp_path / "j.nc")])
    assert res.exit_code == 0, res.output
