"""The shipped LF_DEM comparison (benchmarks/results/lfdem_compare/) still shows
what docs/validation.md and the README say of it (issue 14).

The numbers are recomputed from the per-run files with the harness's own
functions (benchmarks/lfdem_compare.py: ``paired_rows``, ``window_pairs``), so a
run added, removed or changed, or a table edited by hand, fails here.
"""

from __future__ import annotations

import importlib.util
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = {"as published": "lfdem", "springs kept": "lfdem_keep"}


@pytest.fixture(scope="module")
def harness():
    spec = importlib.util.spec_from_file_location("lfdem_compare", ROOT / "benchmarks" / "lfdem_compare.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def runs(harness):
    return harness.load_runs(harness.DEFAULT_OUT)


@pytest.fixture(scope="module")
def rows(harness, runs):
    return harness.paired_rows(runs)


@pytest.fixture(scope="module")
def eta_rows(rows):
    return {(r["n"], r["stress"], r["lfdem_variant"]): r for r in rows
            if r["quantity"] == "eta_r" and r["strain"] == 6.0 and "diff" in r}


def _doc_tables() -> dict[int, list[tuple]]:
    """The steady-state tables of docs/validation.md, "Where it stands", by N:
    each follows a line ``*N = <n>...``."""
    text = (ROOT / "docs" / "validation.md").read_text()
    section = text[text.index("### Where it stands"):text.index("**2. The same state gives the same stress**")]
    pat = re.compile(r"^\| (\d+) \| (as published|springs kept) \| (\d+) \| ([\d.]+) \| ([\d.]+) \| "
                     r"([+-][\d.]+) \+- ([\d.]+|nan) \(([+-]?[\d.]+) %\) \| ([+-]?[\d.]+|nan) \(([+-]?[\d.]+)\) \| "
                     r"([\d.]+|nan) \|$", re.M)
    marks = list(re.finditer(r"^\*N = (\d+)", section, re.M))
    tables = {}
    for k, m in enumerate(marks):
        end = marks[k + 1].start() if k + 1 < len(marks) else len(section)
        tables[int(m.group(1))] = pat.findall(section[m.end():end])
    assert len(tables.get(500, [])) >= 5, "the N = 500 steady-state table of docs/validation.md was not found"
    assert tables.get(1000), "the N = 1000 steady-state table of docs/validation.md was not found"
    return tables


def _rounds_to(shown: str, value: float) -> bool:
    """``shown`` is ``value`` rounded to the digits it shows ("nan": a point with one pair has
    no spread, so no error and no z)."""
    if shown == "nan" or math.isnan(value):
        return shown == "nan" and math.isnan(value)
    digits = len(shown.split(".")[1]) if "." in shown else 0
    return abs(float(shown) - value) <= 0.5 * 10.0 ** -digits + 1e-9


@pytest.mark.parametrize("n", [500, 1000])
def test_doc_table_is_the_shipped_runs(eta_rows, n):
    """Every row of the N = 500 and N = 1000 tables is the shipped runs, and
    every paired state point of the runs has its row (no pair left out)."""
    table = _doc_tables()[n]
    shown = {(float(row[0]), VARIANTS[row[1]]) for row in table}
    assert shown == {(k[1], k[2]) for k in eta_rows if k[0] == n and k[2] in VARIANTS.values()}
    for stress, variant, seeds, susp, lf, diff, se, rel, z, z_run, p in table:
        r = eta_rows[(n, float(stress), VARIANTS[variant])]
        assert r["n_pairs"] == int(seeds), (stress, variant)
        for shown, value in ((susp, r["susp_mean"]), (lf, r["lfdem_mean"]), (diff, r["diff"]),
                             (se, r["diff_se"]), (rel, 100 * r["rel_diff"]), (z, r["z"]),
                             (z_run, r["z_within"]), (p, r["p_t"])):
            assert _rounds_to(shown, value), (stress, variant, shown, value)


def test_pooled_table_is_the_shipped_runs(harness, rows):
    """The pooled-over-N table of docs/validation.md is ``pooled_over_n`` of the
    shipped runs, with every pooled point shown."""
    text = (ROOT / "docs" / "validation.md").read_text()
    section = text[text.index("*Pooled over N*"):text.index("**2. The same state gives the same stress**")]
    pat = re.compile(r"^\| (\d+) \| (as published|springs kept) \| ([\d, ]+) \| (\d+) \| "
                     r"([+-][\d.]+) \+- ([\d.]+) % \| ([+-]?[\d.]+) \| ([\d.]+) \|$", re.M)
    table = pat.findall(section)
    assert table, "the pooled table of docs/validation.md was not found"
    pooled = {(r["stress"], r["lfdem_variant"]): r
              for r in harness.pooled_over_n(rows)
              if r["strain"] == 6.0 and r["lfdem_variant"] in VARIANTS.values()}
    assert {(float(row[0]), VARIANTS[row[1]]) for row in table} == set(pooled)
    for stress, variant, ns, pairs, rel, se, z, p in table:
        r = pooled[(float(stress), VARIANTS[variant])]
        assert ns.replace(" ", "").split(",") == r["n"].split()
        assert int(pairs) == r["n_pairs"]
        for shown, value in ((rel, 100 * r["rel_diff"]), (se, 100 * r["rel_diff_se"]), (z, r["z"]),
                             (p, r["p_t"])):
            assert _rounds_to(shown, value), (stress, variant, shown, value)


def test_pooled_over_n_is_the_per_seed_differences(harness, runs, rows):
    """Brute force: the pooled relative difference is the mean and standard
    error of every per-seed susp/LF_DEM - 1 of the runs, over both N."""
    pooled = {(r["stress"], r["lfdem_variant"]): r for r in harness.pooled_over_n(rows)
              if r["strain"] == 6.0}
    assert pooled
    for (stress, lc), r in pooled.items():
        by = {}
        for run in runs:
            if run["stress"] == stress and run["strain"] == 6.0 and run["code"] in ("susp", lc):
                by.setdefault((run["n"], run["seed"]), {})[run["code"]] = run["eta_r"]
        rel = np.array([v["susp"] / v[lc] - 1 for v in by.values() if len(v) == 2])
        assert len(rel) == r["n_pairs"]
        assert r["rel_diff"] == pytest.approx(rel.mean(), rel=1e-12)
        assert r["rel_diff_se"] == pytest.approx(rel.std(ddof=1) / np.sqrt(len(rel)), rel=1e-12)


def test_p_is_the_paired_t_test(harness, runs, eta_rows):
    """Brute force: each state point's p is scipy's paired t-test (ttest_rel) of
    the two codes' per-seed eta_r, and the pooled p is the one-sample t-test of
    the per-seed relative differences."""
    from scipy.stats import ttest_1samp, ttest_rel

    checked = 0
    for (n, stress, lc), r in eta_rows.items():
        if r["n_pairs"] < 2:
            continue
        by = {}
        for run in runs:
            if run["n"] == n and run["stress"] == stress and run["strain"] == 6.0 and run["code"] in ("susp", lc):
                by.setdefault(run["seed"], {})[run["code"]] = run["eta_r"]
        pairs = [(v["susp"], v[lc]) for v in by.values() if len(v) == 2]
        a, b = np.array(pairs).T
        assert r["p_t"] == pytest.approx(ttest_rel(a, b).pvalue, rel=1e-9), (n, stress, lc)
        checked += 1
    assert checked >= 8
    for r in harness.pooled_over_n(harness.paired_rows(runs)):
        rel = np.concatenate([x["rel_per_seed"] for x in harness.paired_rows(runs)
                              if x["quantity"] == "eta_r" and x["stress"] == r["stress"]
                              and x["strain"] == r["strain"] and x["lfdem_variant"] == r["lfdem_variant"]
                              and "rel_per_seed" in x])
        assert r["p_t"] == pytest.approx(ttest_1samp(rel, 0.0).pvalue, rel=1e-9)


def test_pooled_over_everything_is_every_pair(harness, runs, rows):
    """Brute force: one mean and error over every springs-kept pair at strain 6."""
    by = {}
    for run in runs:
        if run["strain"] == 6.0 and run["code"] in ("susp", "lfdem_keep"):
            by.setdefault((run["n"], run["stress"], run["seed"]), {})[run["code"]] = run["eta_r"]
    rel = np.array([v["susp"] / v["lfdem_keep"] - 1 for v in by.values() if len(v) == 2])
    r = harness.pooled_over_everything(rows)
    assert r["n_pairs"] == len(rel) >= 54
    assert r["rel_diff"] == pytest.approx(rel.mean(), rel=1e-12)
    assert r["rel_diff_se"] == pytest.approx(rel.std(ddof=1) / np.sqrt(len(rel)), rel=1e-12)


def test_splice_doc_tables_round_trips(harness, rows):
    """--report --update-doc writes the tables the doc already has (the doc is
    the harness's output), and replaces a stale table."""
    text = (ROOT / "docs" / "validation.md").read_text()
    assert harness.splice_doc_tables(text, rows) == text
    runs = harness.load_runs(harness.DEFAULT_OUT)
    typo = harness.yh_typo_share(harness.DEFAULT_OUT)
    assert harness.splice_doc_tables(text, rows, runs, typo) == text  # the hydrodynamic table too
    stale = text.replace("| --- | --- | --- | --- | --- | --- | --- | --- |\n| 1 |",
                         "| --- | --- | --- | --- | --- | --- | --- | --- |\n| 7 |", 1)
    assert stale != text
    assert harness.splice_doc_tables(stale, rows) == text
    stale_units = text.replace("| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n| 500 | 1 |",
                               "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n| 500 | 7 |", 1)
    assert stale_units != text  # the per-unit-of-strain table is there, and replaced when stale
    assert harness.splice_doc_tables(stale_units, rows, runs, typo) == text


def _pairs_at(runs, n: int, stress: float) -> list[dict]:
    """The strain-6 runs of (n, stress) that have both codes, as {code: run} per seed, by hand
    (not the harness's ``paired_runs``, which the checks below test)."""
    by = {}
    for run in runs:
        if run["n"] == n and run["stress"] == stress and run["strain"] == 6.0:
            by.setdefault(run["seed"], {})[run["code"]] = run
    return [v for _, v in sorted(by.items()) if "susp" in v and "lfdem_keep" in v]


def test_first_unit_of_strain_agrees_then_the_trajectories_part(harness, runs):
    """From the common packing the two codes agree over the first unit of
    strain at every state point (within 2 %, the same dynamics on the same
    configurations), and the pairs' spread then grows several-fold: past
    about one strain the runs are independent samples, so pairing cannot
    take out the steady state's run-to-run spread.  Brute force at one point:
    the unit means recomputed sample by sample."""
    units = harness.strain_unit_rows(runs)
    assert len(units) >= 8
    for u in units:
        first, later = u["units"][0], u["units"][2:]
        assert abs(first["rel_diff"]) < 0.02, u
        assert first["rel_diff_se"] < 0.4 * np.median([c["rel_diff_se"] for c in later]), u
    pick = next(u for u in units if u["n"] == 1000 and u["stress"] == 10.0)
    pairs = _pairs_at(runs, 1000, 10.0)
    assert pick["n_pairs"] == len(pairs)
    for k in (0, 3):
        rel = []
        for v in pairs:
            means = []
            for c in ("susp", "lfdem_keep"):
                vals = [e for g, e in zip(v[c]["series"]["strain"], v[c]["series"]["eta_r"])
                        if k < g - 1e-9 and g <= k + 1 + 1e-9 and e is not None]
                means.append(sum(vals) / len(vals))
            rel.append(means[0] / means[1] - 1)
        assert pick["units"][k]["rel_diff"] == pytest.approx(np.mean(rel), rel=1e-9)
        assert pick["units"][k]["rel_diff_se"] == pytest.approx(np.std(rel, ddof=1) / np.sqrt(len(rel)), rel=1e-9)


def test_stress10_windows_do_not_drift(harness):
    """N = 1000, stress 10, windows from susp's states (seeds 2 and 3, the
    pairs with the largest steady-state differences): LF_DEM/susp - 1 per
    fifth of a window stays at its start's booking (about -1.6 %), with no
    drift from the first fifth to the last: LF_DEM keeps susp's ensemble
    (docs/validation.md, "Stress 10")."""
    fifths = []
    for f in sorted((Path(harness.DEFAULT_OUT) / "check").glob("windows_N1000_S10_seed*_w0.5.json")):
        for r in harness.window_pairs(json.loads(f.read_text()), "lfdem_keep"):
            fifths.append([lf / su - 1 for su, lf in r["fifths"]])
    fifths = np.asarray(fifths)
    assert fifths.shape == (8, 5)
    mean = fifths.mean(axis=0)
    assert np.all(np.abs(mean) < 0.03), mean
    drift = fifths[:, -1] - fifths[:, 0]
    se = drift.std(ddof=1) / np.sqrt(len(drift))
    assert abs(drift.mean()) < 2 * se + 0.005, (drift.mean(), se)
    assert abs(drift.mean()) < 0.02


def test_hydro_part_differs_by_lfdem_typo_and_the_eta_lean_only(harness, runs):
    """The hydrodynamic part in LF_DEM's booking is higher in susp by 2 to 6.5 % at
    some points, beyond 2 s.e.: LF_DEM's Y^H typo (measured state by state in
    check/parts.json) and, within either code, a run's hydrodynamic part rising
    with its eta_r.  With both taken out, no point is beyond 2 s.e.; with the
    typo left in, some are (so the check can fail)."""
    typo = harness.yh_typo_share(harness.DEFAULT_OUT)
    assert -0.035 < typo < -0.015
    rows = harness.hydro_residuals(runs, typo)
    assert len(rows) >= 7
    for r in rows:
        assert abs(r["z"]) <= 2.0, r
    raw = harness.hydro_residuals(runs, 0.0)
    assert max(abs(r["after_eta"] / r["after_eta_se"]) for r in raw) > 2.0
    # brute force at one point: the slope and the mean, by hand
    pick = next(r for r in rows if r["n"] == 1000 and r["stress"] == 10.0)
    pairs = _pairs_at(runs, 1000, 10.0)
    es = np.log([p["susp"]["eta_r"] for p in pairs]); hs = np.log([p["susp"]["eta_r_hydro_lfbook"] for p in pairs])
    el = np.log([p["lfdem_keep"]["eta_r"] for p in pairs]); hl = np.log([p["lfdem_keep"]["eta_r_hydro"] for p in pairs])
    x = np.r_[es - es.mean(), el - el.mean()]
    y = np.r_[hs - hs.mean(), hl - hl.mean()]
    slope = np.polyfit(x, y, 1)[0]
    assert pick["slope"] == pytest.approx(slope, rel=1e-9)
    rest = (hs - hl + np.log1p(typo)) - slope * (es - el)
    assert pick["after_eta"] == pytest.approx(rest.mean(), rel=1e-9)


def test_verdict_no_eta_difference_beyond_two_standard_errors(eta_rows):
    """The verdict of the README and docs/validation.md at N = 500: with six
    pairs or more, no paired eta_r difference exceeds 2 s.e. (the issue's
    criterion), at every stress that has them, 1 to 1885."""
    six = {k: r for k, r in eta_rows.items() if k[0] == 500 and r["n_pairs"] >= 6
           and k[2] in VARIANTS.values()}
    assert {k[1] for k in six} >= {1.0, 10.0, 100.0, 1885.0}
    for key, r in six.items():
        assert abs(r["z"]) <= 2.0, (key, r["z"])


def test_verdict_at_n1000_where_the_readme_says_settled(harness, eta_rows, rows):
    """The README's verdict at N = 1000: stresses 1, 10, 100 and 1885 (twelve,
    eleven, six and six pairs or more) are within 2 s.e. of the paired
    difference, and so is every stress pooled over both N.  (Stress 1 stood
    at 2.07 s.e. after six pairs; seeds 7-12 settled it.)"""
    for stress, pairs in ((1.0, 12), (10.0, 11), (100.0, 6), (1885.0, 6)):
        r = eta_rows[(1000, stress, "lfdem_keep")]
        assert r["n_pairs"] >= pairs, (stress, r["n_pairs"])
        assert abs(r["z"]) <= 2.0, (stress, r["z"])
    pooled = [r for r in harness.pooled_over_n(rows) if r["strain"] == 6.0 and r["lfdem_variant"] == "lfdem_keep"]
    assert {r["stress"] for r in pooled} >= {1.0, 10.0, 100.0, 1885.0}
    for r in pooled:
        assert abs(r["z"]) <= 2.0, r


def _windows(harness, stress: float, quantity: str = "eta_r") -> list[dict]:
    rows = []
    for f in sorted((Path(harness.DEFAULT_OUT) / "check").glob(f"windows_N500_S{stress:g}_seed*_w0.5.json")):
        res = json.loads(f.read_text())
        for k, r in enumerate(harness.window_pairs(res, "lfdem_keep", quantity)):
            rows.append({**r, "state": f"{f.stem}_conf:{k}"})
    return rows


def test_stress1_windows_differ_by_the_booking_of_their_start(harness):
    """From susp's states at stress 1 the next 0.5 strain of LF_DEM differs
    from susp's by what LF_DEM's booking of the starting state does
    (--parts-check): the dynamics agree within 3 s.e. of the window mean."""
    parts = json.loads((Path(harness.DEFAULT_OUT) / "check" / "parts.json").read_text())
    rows = [r for r in _windows(harness, 1.0) if r["from"] == "susp"]
    assert len(rows) >= 8
    window = np.array([r["lfdem_keep"] / r["susp"] - 1 for r in rows])
    start = np.array([parts[r["state"]]["lfdem_keep"]["eta_r"] / parts[r["state"]]["susp"]["eta_r"] - 1
                      for r in rows])
    d = window - start
    assert abs(d.mean()) <= 3 * d.std(ddof=1) / np.sqrt(len(d)), (window.mean(), start.mean())
    # and the booking with the Y^H typo corrected stays within 1 % of susp
    yh = [parts[r["state"]]["lfdem_keep_yh"]["eta_r"] / parts[r["state"]]["susp"]["eta_r"] - 1 for r in rows]
    assert max(abs(x) for x in yh) < 0.01


@pytest.mark.parametrize("stress", [1.0, 1885.0])
def test_windows_keep_the_contact_number(harness, stress):
    """A state keeps the same contacts per particle over the next 0.5 strain in
    both codes (to 0.5 % on average, 1 % each), which is why a steady-state
    difference in it (stress 1: +2.4 %) is sampling."""
    rel = np.array([r["lfdem_keep"] / r["susp"] - 1 for r in _windows(harness, stress, "contacts_per_particle")])
    assert len(rel) >= 8
    assert abs(rel.mean()) < 0.005 and np.abs(rel).max() < 0.01


def test_susp_commit_dirty_only_for_engine_changes(tmp_path, harness):
    """A run file's susp_commit says '-dirty' when a tracked source file was changed,
    not when only the comparison's own results (benchmarks/results/) were rewritten."""
    import subprocess

    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    (tmp_path / "benchmarks" / "results").mkdir(parents=True)
    (tmp_path / "engine.py").write_text("x = 1\n")
    (tmp_path / "benchmarks" / "results" / "runs.csv").write_text("a\n")
    git("init", "-q")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "init")
    mod = harness
    clean = mod._susp_commit(tmp_path)
    assert clean and not clean.endswith("-dirty") and clean != "unknown"
    (tmp_path / "benchmarks" / "results" / "runs.csv").write_text("b\n")
    (tmp_path / "new_untracked.txt").write_text("u\n")
    assert mod._susp_commit(tmp_path) == clean
    (tmp_path / "engine.py").write_text("x = 2\n")
    assert mod._susp_commit(tmp_path) == clean + "-dirty"


def test_first_unit_lean_at_n1000_stress1_is_lfdem_typo(harness, runs):
    """docs/validation.md, stress 1: the first unit of strain at N = 1000 leans
    +0.4 % (2 s.e.), and LF_DEM's Y^H typo, scaled by the hydrodynamic share
    of its eta_r over that unit, accounts for it (within 1 s.e. once taken
    out).  Brute force: the share and the corrected mean recomputed by hand
    from the series."""
    typo = harness.yh_typo_share(harness.DEFAULT_OUT)
    units = harness.strain_unit_rows(runs, typo=typo)
    pick = next(u for u in units if u["n"] == 1000 and u["stress"] == 1.0)
    raw = pick["units"][0]
    assert raw["rel_diff"] / raw["rel_diff_se"] > 1.5
    assert abs(pick["first_unit_less_typo"]) < pick["first_unit_less_typo_se"]
    shares, fixed = [], []
    for v in _pairs_at(runs, 1000, 1.0):
        means = {}
        for c in ("susp", "lfdem_keep"):
            ser = v[c]["series"]
            sel = [i for i, g in enumerate(ser["strain"]) if 1e-9 < g <= 1 + 1e-9 and ser["eta_r"][i] is not None]
            means[c] = np.mean([ser["eta_r"][i] for i in sel])
            if c == "lfdem_keep":
                hydro = np.mean([ser["eta_r_hydro"][i] for i in sel])
        share = hydro / means["lfdem_keep"]
        shares.append(share)
        lf_fixed = means["lfdem_keep"] - hydro + hydro / (1 + typo)
        fixed.append(means["susp"] / lf_fixed - 1)
    assert pick["hydro_share"] == pytest.approx(np.mean(shares), rel=1e-9)
    assert pick["first_unit_less_typo"] == pytest.approx(np.mean(fixed), rel=1e-9, abs=1e-12)


def test_the_frictionless_check_gives_lfdem_the_frictionless_limit_of_the_susp_job(harness):
    """benchmarks/frictionless_layering.py runs LF_DEM with the harness's parameters but
    mu = 0, the job's stiffness (in the unit of stress 1, as susp's frictionless limit)
    and step, its strain, and a binary configuration at the end to measure layers on."""
    import sys

    sys.path.insert(0, str(ROOT / "benchmarks"))
    spec = importlib.util.spec_from_file_location("frictionless_layering", ROOT / "benchmarks" / "frictionless_layering.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    text = mod.lfdem_frictionless_parameters(81.25, 6.0, 2e-3, 0.05)
    params = dict(line.rstrip(";").split(" = ", 1) for line in text.splitlines() if " = " in line)
    assert params["mu_static"] == "0" and params["kn"] == "81.25cl" and params["disp_max"] == "0.002"
    assert params["time_end"] == "6h" and params["time_interval_output_data"] == "0.05h"
    assert params["out_binary_conf"] == "true" and params["time_interval_output_config"] == "6h"
    # everything else is the harness's comparison model (lubrication, dashpot at contact)
    base = dict(line.rstrip(";").split(" = ", 1) for line in harness.lfdem_parameters(1.0, 6.0, "lfdem").splitlines()
                if " = " in line)
    for key in ("lubrication_model", "lub_max_gap", "lub_reduce_parameter", "contact_relaxation_time",
                "integration_method", "kt"):
        assert params[key] == base[key], key
