"""The run spec: one source of truth with SimParams, strict keys, and errors that name the YAML path."""

from __future__ import annotations

import copy
import itertools
from pathlib import Path

import pytest
import yaml

from susp_cli.cli import main
from susp_cli.errors import InputError
from susp_cli.sim.params import SimParams
from susp_cli.sweep.grid import expand
from susp_cli.spec import (GRID_FIELDS, HIDDEN_FIELDS, RUN_FIELDS, SYSTEM_FIELDS, ExecutionSpec, GridSpec, RunSpec,
                           SweepSpec, SystemSpec, describe_spec, load_spec, parse_spec)

REPO = Path(__file__).resolve().parent.parent
CONFIGS = REPO / "configs"
BASE = {"name": "t", "grid": {"delta": [4], "alpha": [0.0, 0.5], "phi": [0.5], "stress": [1, 100]}}


def with_(path: str, value):
    """BASE with the value at a dotted path set (a missing intermediate mapping is created)."""
    d = copy.deepcopy(BASE)
    keys = path.split(".")
    node = d
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    node[keys[-1]] = value
    return d


def without(path: str):
    d = copy.deepcopy(BASE)
    keys = path.split(".")
    node = d
    for k in keys[:-1]:
        node = node[k]
    del node[keys[-1]]
    return d


def test_every_simulation_parameter_has_exactly_one_place_in_the_spec():
    # psd (a polydisperse suspension) is not a copy of the field: it comes from the spec's own PSD keys
    places = list(GRID_FIELDS) + list(SYSTEM_FIELDS) + list(RUN_FIELDS) + ["psd"]
    assert sorted(places) == sorted(SimParams.model_fields)
    assert len(places) == len(set(places))


@pytest.mark.parametrize("section,fields", [(SystemSpec, SYSTEM_FIELDS), (RunSpec, RUN_FIELDS)])
def test_defaults_descriptions_and_ranges_come_from_simparams(section, fields):
    spec = parse_spec(BASE)
    for f in fields:
        sim = SimParams.model_fields[f]
        mine = section.model_fields[f]
        assert mine.default == sim.default, f
        assert mine.description == sim.description, f
        assert [m for m in mine.metadata if type(m).__name__ != "Predicate"] == list(sim.metadata), f
    # a spec with no system/run sections resolves to SimParams' defaults for every job
    params = spec.sim_params(4.0, 0.0, 0.5, 1.0, seed=7)
    default = SimParams(delta=4.0, alpha=0.0, phi=0.5, stress=1.0, seed=7)
    assert params == default


def test_every_field_is_documented_with_a_unit():
    for model in (SystemSpec, GridSpec, RunSpec, ExecutionSpec, SweepSpec):
        for name, info in model.model_fields.items():
            assert info.description, f"{model.__name__}.{name} has no description"
    for model in (SystemSpec, GridSpec, RunSpec):
        for name, info in model.model_fields.items():
            assert "[" in info.description and "]" in info.description, f"{name}: no [unit] in its description"
    text = describe_spec()
    for model in (SystemSpec, GridSpec, RunSpec, ExecutionSpec):
        for name in model.model_fields:
            assert f"  {name}: " in text


def test_a_valid_spec_resolves_to_the_parameters_it_says():
    d = with_("system", {"n_particles": 300, "mu": 0.5, "kn": 2e4, "n_particles_by_delta": {12: 7000}})
    d["grid"]["delta"] = [4, 12]
    d["run"] = {"strain": 3, "transient_strain": 1, "seed": 5, "checkpoint_interval": 0.25}
    spec = parse_spec(d)
    p = spec.sim_params(4.0, 0.5, 0.5, 100.0, seed=11)
    assert (p.n_particles, p.mu, p.kn, p.strain, p.transient_strain, p.checkpoint_interval, p.seed) == \
        (300, 0.5, 2e4, 3.0, 1.0, 0.25, 11)
    assert spec.sim_params(12.0, 0.5, 0.5, 100.0, seed=11).n_particles == 7000
    # a scalar grid value is a one-element list
    assert parse_spec(with_("grid.delta", 4)).grid.delta == [4.0]


BAD = [
    (with_("grid.alpha", [0, 0.1, 0.2, 1.2]), "grid.alpha[3] = 1.2: must be a number in [0, 1]"),
    (with_("grid.phi", [0.5, 0.9]), "grid.phi[1] = 0.9: must be a number in (0, 0.85]"),
    (with_("grid.phi", [0.5, 0.5]), "grid.phi[1] = 0.5: duplicate value"),
    (with_("grid.phi", []), "grid.phi: must not be empty"),
    (with_("grid.phi", "dense"), "grid.phi[0] = 'dense': must be a number in (0, 0.85]"),
    (with_("grid.stress", [1, -3]), "grid.stress[1] = -3: must be 0, inf, or a number in [1e-06, 1e+06] (0 and inf"),
    (with_("grid.stress", [1, float("nan")]), "grid.stress[1] = nan: must be 0, inf, or a number in [1e-06, 1e+06]"),
    # a finite stress whose force and time scales under- or overflow is its limit: 0 or .inf
    (with_("grid.stress", [1e-9]), "grid.stress[0] = 1e-09: must be 0, inf, or a number in [1e-06, 1e+06]"),
    (with_("grid.stress", [0, 5e6]), "grid.stress[1] = 5e+06: must be 0, inf, or a number in [1e-06, 1e+06]"),
    (with_("grid.delta", [0.5]), "grid.delta[0] = 0.5: must be a number in [1, 20]"),
    (with_("grid.realizations", 0), "grid.realizations = 0: must be an integer in [1, 1000]"),
    (without("grid.alpha"), "grid.alpha: missing"),
    (without("grid"), "grid: missing"),
    (without("name"), "name: missing"),
    (with_("name", "my run"), "name = 'my run': must start with a letter or digit"),
    (with_("system.n_particles", 1), "system.n_particles = 1: must be an integer in [2, 200000]"),
    (with_("system.n_particles", "many"), "system.n_particles = 'many': must be an integer in [2, 200000]"),
    (with_("system.mu", -1), "system.mu = -1: must be a number in [0, inf)"),
    (with_("system.kn", 0), "system.kn = 0: must be a number in (0, 1e+10] or null"),
    (with_("system.n_particles_by_delta", {4: 1}), "system.n_particles_by_delta.4 = 1: must be an integer in"),
    (with_("system.n_particles_by_delta", {6: 100}), "system.n_particles_by_delta.6: not in grid.delta (4)"),
    (with_("system.min_large_spheres", -1), "system.min_large_spheres = -1: must be an integer in [0, 100000]"),
    (with_("system.min_large_spheres", 2.5), "system.min_large_spheres = 2.5: must be an integer in [0, 100000]"),
    (with_("system.min_large_spheres", 100000), "system.min_large_spheres = 100000: needs N = "),
    # a box the engine would refuse is refused with the spec, before any job runs (the rule of
    # sim.packing.box_too_small, the engine's: contacts of the largest pair reach less than L/2)
    (with_("system.n_particles", 100), "system.n_particles = 100: L = 12.4 a_S but contacts of the largest "
                                       "particles reach 8 a_S (must be < L/2): n_particles = 100 is too few at "
                                       "delta = 4, alpha = 0.5, phi = 0.5; use n_particles >= 237"),
    (with_("system.n_particles_by_delta", {4: 100}), "system.n_particles_by_delta.4 = 100: L = 12.4 a_S"),
    (with_("system", 5), "system = 5: must be a mapping with keys n_particles"),
    (with_("run", {"strain": 1, "transient_strain": 2}), "run.transient_strain = 2: must be < run.strain = 1"),
    (with_("run", {"strain": 1}), "run.strain = 1: must exceed run.transient_strain, the strain discarded before "
                                  "averaging (2 by default); give run.transient_strain in [0, 1)"),
    (with_("run.seed", -1), "run.seed = -1: must be an integer in [0, inf)"),
    (with_("run.snapshot_interval", 0), "run.snapshot_interval = 0: must be a number in (0, inf) or null"),
    (with_("execution.workers", 0), "execution.workers = 0: must be an integer in [1, 4096] or null"),
    (with_("execution.order", "fast"), "execution.order = 'fast': must be one of 'cost', 'grid', 'realization'"),
    (with_("execution.scheduler", "localhost:8786"),
     "execution.scheduler = 'localhost:8786': must be a dask scheduler address such as tcp://HOST:PORT"),
    # unknown keys, at every level, with the allowed ones and a hint
    (with_("grid.alphas", [0.5]), "grid.alphas: unknown key (did you mean alpha?); allowed keys: delta, alpha"),
    (with_("system.friction", 1.0), "system.friction: unknown key"),
    (with_("run.strains", 1.0), "run.strains: unknown key (did you mean strain?)"),
    (with_("execution.cores", 2), "allowed keys: workers, threads_per_worker, scheduler, order"),
    (with_("output", "x"), "output: unknown key; allowed keys: name, system, grid, run, execution"),
]


@pytest.mark.parametrize("data,expected", BAD, ids=[e.split(":")[0] for _, e in BAD])
def test_a_bad_spec_gets_an_error_naming_its_yaml_path(data, expected):
    with pytest.raises(InputError) as err:
        parse_spec(data, "spec.yaml")
    msg = str(err.value)
    assert msg.startswith("spec.yaml: ")
    assert expected in msg
    assert "\n" not in msg


PSD_BASE = {"name": "t", "system": {"n_particles": 300, "psd": [{"name": "a", "lognormal": [10, 0.2]}]},
            "grid": {"phi": [0.4], "stress": [10]}}


@pytest.mark.parametrize("data,expected", [
    (with_("name", "a" * 101), "name = '" + "a" * 101 + "': has 101 characters; must hold 1 to 100"),
    (with_("name", ""), "name = '': must not be empty and hold at most 100 characters"),
    ({**PSD_BASE, "system": {"psd": [{"name": "b" * 65, "lognormal": [10, 0.2]}]}},
     "system.psd[0].name = '" + "b" * 65 + "': has 65 characters; must hold 1 to 64"),
    ({**PSD_BASE, "system": {"psd": [{"name": "a", "file": ""}]}}, "system.psd[0].file = '': must not be empty"),
    # the rule is ASCII: a letter such as u-umlaut is refused, and the line says why
    (with_("name", "Kalkstein-\u00fc"), "only letters, digits, '.', '_', '-' (ASCII: A-Z, a-z, 0-9)"),
], ids=["name-long", "name-empty", "psd-name-long", "psd-file-empty", "name-non-ascii"])
def test_a_text_of_the_wrong_length_is_told_its_length_and_the_limits(data, expected):
    """A name or path that is too long or empty: the line says so and gives the limits (it used to
    repeat only the field's description, which names the allowed characters, not the length)."""
    msg = str(pytest.raises(InputError, parse_spec, data, "spec.yaml").value)
    assert msg.startswith("spec.yaml: ") and expected in msg and "\n" not in msg, msg


def test_several_errors_are_all_named_on_one_line():
    d = with_("grid.alpha", [2.0])
    d["grid"]["phi"] = [0.9]
    msg = str(pytest.raises(InputError, parse_spec, d).value)
    assert "grid.alpha[0] = 2" in msg and "grid.phi[0] = 0.9" in msg and "\n" not in msg


@pytest.mark.parametrize("data,expected", [BAD[0], BAD[9], BAD[25], BAD[20]], ids=["range", "missing", "unknown",
                                                                                  "cross-field"])
def test_susp_run_with_a_bad_spec_exits_2_and_starts_nothing(tmp_path, capsys, monkeypatch, data, expected):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SystemExit) as exc:
        main(["run", str(path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("Error: ") and expected in err and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]  # no runs/, no output of any kind


def test_unreadable_specs_get_clear_errors(tmp_path):
    with pytest.raises(InputError, match=r"SPEC = .*nope.yaml: no such file"):
        load_spec(tmp_path / "nope.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: x\ngrid: {delta: [4\n")
    with pytest.raises(InputError, match=r"broken.yaml: not valid YAML at line \d+, column \d+"):
        load_spec(broken)
    listy = tmp_path / "list.yaml"
    listy.write_text("- 1\n- 2\n")
    with pytest.raises(InputError, match="a run spec must be a YAML mapping with keys name, system, grid"):
        load_spec(listy)


def test_shipped_configs_are_valid_and_example_shows_every_key():
    names = sorted(p.name for p in CONFIGS.glob("*.yaml"))
    assert {"example.yaml", "quick.yaml", "fig1_delta4.yaml", "fig2_deltas.yaml"} <= set(names)
    for p in CONFIGS.glob("*.yaml"):
        spec, text = load_spec(p)
        assert isinstance(spec, SweepSpec) and text == p.read_text()
    raw = yaml.safe_load((CONFIGS / "example.yaml").read_text())
    assert set(raw) == set(SweepSpec.model_fields) - HIDDEN_FIELDS
    for section, model in (("system", SystemSpec), ("grid", GridSpec), ("run", RunSpec),
                           ("execution", ExecutionSpec)):
        missing = set(model.model_fields) - set(raw[section])
        assert not missing, f"configs/example.yaml lacks {section}.{', '.join(sorted(missing))}"
    # the example states the defaults it claims
    for section, model in (("system", SystemSpec), ("run", RunSpec), ("execution", ExecutionSpec)):
        for key, info in model.model_fields.items():
            assert raw[section][key] == info.get_default(call_default_factory=True), f"{section}.{key}"


def test_paper_figure_specs_use_the_papers_scale():
    fig1, _ = load_spec(CONFIGS / "fig1_delta4.yaml")
    assert fig1.grid.delta == [4.0] and fig1.system.n_particles == 6000 and fig1.grid.realizations == 5
    assert min(fig1.grid.alpha) == 0.0 and max(fig1.grid.alpha) == 1.0
    assert min(fig1.grid.phi) == 0.50 and max(fig1.grid.phi) == 0.62 and 0.57 in fig1.grid.phi
    assert 0.01 in fig1.grid.stress and 100 in fig1.grid.stress
    assert fig1.run.strain - fig1.run.transient_strain >= 5  # 5 strain units averaged
    fig2, _ = load_spec(CONFIGS / "fig2_deltas.yaml")
    assert fig2.grid.delta == [2.0, 3.0, 4.0, 6.0, 12.0]
    assert [fig2.n_particles_for(d) for d in fig2.grid.delta] == [6000, 6000, 6000, 6000, 16000]
    assert len(fig2.grid.stress) == 2 and len(fig2.grid.phi) >= 5


def test_issue10_campaign_specs_cover_what_the_issue_asks():
    """configs/fig2_jamming.yaml: every (delta 2, 3, 4; alpha 0.1 ... 0.9) and delta 6 at
    alpha 0.25, 0.5 has at least three phi on each exact limit, two realizations, the pure
    ends run once, and every box holds ten large spheres unless max_particles caps it;
    configs/claim5.yaml and configs/fig2c.yaml are the grids of the issue's parts 2 and 3."""
    import math

    from susp_cli.sim.composition import species_counts

    jam, _ = load_spec(CONFIGS / "fig2_jamming.yaml")
    branches = {}
    for b in jam.blocks:
        assert b.realizations == 2
        for d in b.delta:
            for a in b.alpha:
                for st in b.stress:
                    branches.setdefault((d, a, st), set()).update(b.phi)
    want = [(d, a) for d in (2.0, 3.0, 4.0) for a in (0.1, 0.25, 0.4, 0.5, 0.75, 0.9)]
    want += [(6.0, 0.25), (6.0, 0.5), (2.0, 0.0), (2.0, 1.0)]
    for d, a in want:
        for st in (0.0, math.inf):
            assert len(branches.get((d, a, st), ())) >= 3, (d, a, st)
            n = jam.n_particles_for(d, a)
            n_large = species_counts(n, a, d)[1]
            assert n_large >= 10 or n == jam.system.max_particles or a == 1.0, (d, a, n, n_large)
    assert not any(a in (0.0, 1.0) for d, a, _ in branches if d != 2.0)  # the pure ends once
    # and with packings of their own: a realization's alpha 0 and 1 at an exact limit (same seed,
    # same N) would be one packing scaled, which susp fit counts once
    ends: dict = {}
    for j in expand(jam):
        if j.alpha in (0.0, 1.0):
            ends.setdefault((j.phi, j.stress), []).append((j.params.seed, j.params.n_particles))
    assert len(ends) == 8
    for runs in ends.values():
        assert len(runs) == len(set(runs)) == 4
    c5, _ = load_spec(CONFIGS / "claim5.yaml")
    assert c5.grid.delta == [4.0] and c5.grid.phi == [0.58, 0.60, 0.65] and c5.grid.stress == [100.0, math.inf]
    assert c5.grid.alpha == [0.0, 0.25, 0.4, 0.5, 1.0]
    # every combination of the issue's points runs (the lines only set the order: pure ends first),
    # and the claim's "nothing flows at phi >= 0.65" adds the mixtures at 0.65
    points = {(j.delta, j.alpha, j.phi, j.stress, j.realization) for j in expand(c5)}
    assert points == (set(itertools.product([4.0], [0.0, 0.25, 0.4, 0.5, 1.0], [0.58, 0.60],
                                            [100.0, math.inf], range(2)))
                      | set(itertools.product([4.0], [0.25, 0.4, 0.5], [0.65], [100.0, math.inf], range(2))))
    assert [j.alpha for j in expand(c5)][:16] == [0.0] * 8 + [1.0] * 8
    c2, _ = load_spec(CONFIGS / "fig2c.yaml")
    assert c2.grid.alpha == [0.5] and c2.grid.phi == [0.57] and c2.grid.delta == [2.0, 3.0, 4.0, 6.0]
    assert {0.0, math.inf} <= set(c2.grid.stress) and len(c2.grid.stress) >= 10


def test_fig2_jamming_phi_follow_the_rule_of_its_header():
    """Each mixture line of configs/fig2_jamming.yaml climbs to 0.03 below its branch's
    estimate p of phi_J (frictionless: Yu-Standish from 0.645, at p - 0.14, 0.11, 0.09,
    0.075, 0.05, 0.03; frictional: 0.575 + 0.4 (Yu-Standish - 0.575), the engine's own
    frictional points, at p - 0.11, 0.075, 0.05, 0.03), rounded to 0.005, a value within
    0.01 of claim 5's phi taking claim 5's, and those
    jobs are claim 5's (same ids), so its finished files serve both campaigns."""
    import math

    from susp_cli.model.packing import make_packing

    jam, _ = load_spec(CONFIGS / "fig2_jamming.yaml")
    c5, _ = load_spec(CONFIGS / "claim5.yaml")
    models = {0.0: make_packing("yu-standish", "0", 0.645), math.inf: make_packing("yu-standish", "mu", 0.575)}
    shared_phi = set(c5.grid.phi)
    checked = 0
    for b in jam.blocks:
        (d,), (st,) = b.delta, b.stress
        if set(b.alpha) <= {0.0, 1.0}:
            continue  # the pure ends: 0.645 and 0.575 themselves
        (a,) = b.alpha
        ys = float(models[st].phi_j(d, a))
        p = ys if st == 0.0 else 0.575 + 0.4 * (ys - 0.575)
        offsets = (0.14, 0.11, 0.09, 0.075, 0.05, 0.03) if st == 0.0 else (0.11, 0.075, 0.05, 0.03)
        want = [round(round((p - o) / 0.005) * 0.005, 3) for o in offsets]
        if d == 4.0 and a in c5.grid.alpha and st in c5.grid.stress:
            for c in shared_phi:
                i = min(range(len(want)), key=lambda k: abs(want[k] - c))
                if abs(want[i] - c) <= 0.01 + 1e-9:
                    want[i] = c
        assert b.phi == pytest.approx(want, abs=1e-9), (d, a, st)
        checked += 1
    assert checked == 40
    shared = {j.job_id for j in expand(jam)} & {j.job_id for j in expand(c5)}
    assert len(shared) == 8  # alpha 0.25 at 0.58 and 0.60, alpha 0.4 and 0.5 at 0.58: two realizations each


def test_validating_a_spec_does_not_import_numba():
    import subprocess
    import sys

    code = ("import sys; from susp_cli.spec import load_spec; from susp_cli.sweep.grid import expand; "
            f"s, _ = load_spec({str(CONFIGS / 'fig1_delta4.yaml')!r}); expand(s); "
            "assert 'numba' not in sys.modules, 'numba imported'")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=REPO)


def test_the_two_limits_are_grid_stresses(tmp_path):
    """0 and .inf in grid.stress are the frictionless and frictional limits:
    they parse from YAML, become jobs with those stresses, and keep their
    identity through the job's parameter JSON (inf is not turned into null)."""
    from susp_cli.sim.params import SimParams
    from susp_cli.sweep.grid import expand

    path = tmp_path / "lim.yaml"
    path.write_text("name: lim\ngrid: {delta: [2], alpha: [0.5], phi: [0.5], stress: [0, 1, .inf]}\n")
    spec, _ = load_spec(path)
    assert list(spec.grid.stress) == [0.0, 1.0, float("inf")]
    jobs = expand(spec)
    stresses = sorted(j.stress for j in jobs)
    assert stresses == [0.0, 1.0, float("inf")]
    for j in jobs:
        back = SimParams.model_validate_json(j.params.model_dump_json())
        assert back == j.params and back.limit == {0.0: "frictionless", float("inf"): "frictional"}.get(j.stress)
    assert len({j.job_id for j in jobs}) == 3


def test_a_grid_beyond_the_job_cap_is_one_line_naming_the_grid():
    """A typo that makes 1e7 jobs is refused at once, naming the grid and the cap."""
    from susp_cli.spec import MAX_JOBS

    data = {"name": "t", "grid": {"delta": [2], "alpha": [0.5], "phi": [0.5],
                                  "stress": [float(s) for s in range(1, 201)], "realizations": 1000}}
    with pytest.raises(InputError) as err:
        parse_spec(data, "spec.yaml")
    msg = str(err.value)
    assert msg.startswith("spec.yaml: grid: 2e+05 jobs")
    assert f"at most {MAX_JOBS}" in msg and "200 stress x 1000 realizations" in msg
    data["grid"]["realizations"] = 1000 // 1000
    assert parse_spec(data, "spec.yaml").grid.realizations == 1


# --- system.min_large_spheres: N per (delta, alpha) -----------------------------------------------

def test_min_large_spheres_raises_n_only_where_a_box_holds_too_few():
    from susp_cli.sim.composition import species_counts
    from susp_cli.sweep.grid import expand

    d = with_("grid", {"delta": [2, 4], "alpha": [0.0, 0.25, 0.9, 1.0], "phi": [0.5], "stress": [10]})
    d["system"] = {"n_particles": 500, "min_large_spheres": 10}
    jobs = expand(parse_spec(d))
    assert len(jobs) == 8
    plain = {(j.delta, j.alpha): j.params.n_particles
             for j in expand(parse_spec({**d, "system": {"n_particles": 500}}))}
    for j in jobs:
        n = j.params.n_particles
        n_large = species_counts(n, j.alpha, j.delta)[1]
        if j.alpha == 1.0:  # all small: nothing to raise
            assert n == 500
            continue
        assert n_large >= 10, (j.delta, j.alpha, n)
        if plain[(j.delta, j.alpha)] >= n and species_counts(500, j.alpha, j.delta)[1] >= 10:
            assert n == 500  # 500 already holds ten: unchanged
        else:
            assert species_counts(n - 1, j.alpha, j.delta)[1] < 10  # the smallest N that does
    by = {(j.delta, j.alpha): j.params.n_particles for j in jobs}
    assert by[(4.0, 0.9)] > by[(2.0, 0.9)] > 500 and by[(4.0, 0.25)] == 500
    # at delta 1 there is one size: N stays (alpha 0.99 would otherwise ask for about 1000)
    d1 = with_("grid", {"delta": [1], "alpha": [0.5, 0.99], "phi": [0.5], "stress": [10]})
    d1["system"] = {"n_particles": 100, "min_large_spheres": 10}
    assert {j.params.n_particles for j in expand(parse_spec(d1))} == {100}
    # off by default: the same jobs (ids) as a spec without the key, for every grid point
    assert [j.job_id for j in expand(parse_spec({**d, "system": {"n_particles": 500, "min_large_spheres": 0}}))] \
        == [j.job_id for j in expand(parse_spec({**d, "system": {"n_particles": 500}}))]


def test_max_particles_bounds_the_n_min_large_spheres_asks_for():
    from susp_cli.sim.composition import min_particles_for_large
    from susp_cli.sweep.grid import expand

    d = with_("grid", {"delta": [4], "alpha": [0.25, 0.75, 0.9], "phi": [0.5], "stress": [10]})
    d["system"] = {"n_particles": 1000, "min_large_spheres": 10, "max_particles": 2500}
    by = {j.alpha: j.params.n_particles for j in expand(parse_spec(d))}
    need = {a: min_particles_for_large(10, a, 4) for a in by}
    assert need[0.75] < 2500 < need[0.9]  # the case: one alpha under the bound, one above
    assert by == {0.25: 1000, 0.75: need[0.75], 0.9: 2500}
    # unbounded without it; and without min_large_spheres it means nothing, so it is refused
    d["system"] = {"n_particles": 1000, "min_large_spheres": 10}
    assert {j.alpha: j.params.n_particles for j in expand(parse_spec(d))}[0.9] == need[0.9]
    d["system"] = {"n_particles": 1000, "max_particles": 2500}
    with pytest.raises(InputError, match=r"^system.max_particles = 2500: bounds the N .*set system.min_large_sph"):
        parse_spec(d)


def test_min_large_spheres_applies_on_top_of_n_particles_by_delta():
    from susp_cli.sweep.grid import expand

    d = with_("grid", {"delta": [2, 4], "alpha": [0.5], "phi": [0.5], "stress": [10]})
    d["system"] = {"n_particles": 300, "n_particles_by_delta": {4: 2000}, "min_large_spheres": 40}
    from susp_cli.sim.composition import species_counts

    by = {j.delta: j.params.n_particles for j in expand(parse_spec(d))}
    # 2000 hold 31 large spheres at delta 4, alpha 0.5, and 300 hold 33 at delta 2: both are raised,
    # each to the smallest N that holds 40 (about 40 x (1 + N_S/N_L) = 40 x 65 and 40 x 9)
    for delta, base in ((4.0, 2000), (2.0, 300)):
        assert species_counts(base, 0.5, delta)[1] < 40
        assert species_counts(by[delta], 0.5, delta)[1] >= 40 > species_counts(by[delta] - 1, 0.5, delta)[1]
        assert abs(by[delta] - 40 * (1 + delta ** 3)) < 0.02 * 40 * (1 + delta ** 3)


def test_min_particles_for_large_is_the_smallest_n():
    from hypothesis import given, settings, strategies as st

    from susp_cli.sim.composition import min_particles_for_large, species_counts

    @settings(max_examples=300, deadline=None)
    @given(k=st.integers(1, 300), alpha=st.floats(0.01, 0.99), delta=st.floats(1.0, 20.0))
    def check(k, alpha, delta):
        n = min_particles_for_large(k, alpha, delta)
        assert species_counts(n, alpha, delta)[1] >= k
        assert n == 2 or species_counts(n - 1, alpha, delta)[1] < k

    check()
    assert min_particles_for_large(10, 0.0, 4.0) == 10 and min_particles_for_large(10, 1.0, 4.0) == 1


def test_a_yaml_merge_key_brings_shared_settings_and_a_key_written_beside_it_wins(tmp_path):
    """`<<: *anchor` (YAML's merge key) shares settings between sections or specs; it was
    refused with PyYAML's 'could not determine a constructor'.  A key written beside it
    overrides what it brings; a key written twice is still refused."""
    from susp_cli.spec import load_spec

    p = tmp_path / "m.yaml"
    p.write_text("name: m\ngrid: {delta: [2], alpha: [0.5], phi: [0.4], stress: [10]}\n"
                 "system: {n_particles: 60}\n"
                 "run:\n  <<: {strain: 0.05, transient_strain: 0, seed: 4}\n  seed: 3\n")
    spec, _ = load_spec(p)
    assert (spec.run.strain, spec.run.transient_strain, spec.run.seed) == (0.05, 0, 3)
    p.write_text("name: m\ngrid: {delta: [2], alpha: [0.5], phi: [0.4], stress: [10]}\n"
                 "run:\n  <<: {strain: 0.05, transient_strain: 0}\n  seed: 3\n  seed: 5\n")
    with pytest.raises(InputError, match="key 'seed' appears twice in one mapping"):
        load_spec(p)
