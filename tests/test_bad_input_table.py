"""Bad input, command by command, as a careful (or hostile) user types it.

Each row is one invocation in a folder that holds a user's own files (a
NetCDF, a figure and a snapshot file that susp did not write), a campaign's
results and jamming files and some run specs.  Every row must give exactly one
line on stderr, starting "Error:", naming the option or YAML path as typed and
saying what is allowed; exit code 2; no traceback; and no file in the folder
created, changed or deleted (the folder is hashed before and after).
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import pytest

from cli_helpers import run
from test_cli_faults import folder_hash

REPO = Path(__file__).resolve().parent.parent
VALIDATION = REPO / "docs" / "data" / "validation"

SIM = ["simulate", "--delta", "1", "--alpha", "0.5", "--phi", "0.4", "--stress", "10", "--n-particles", "60",
       "--strain", "0.1", "--transient-strain", "0"]
GRID = "grid: {delta: [2], alpha: [0.5], phi: [0.4], stress: [10]}\n"
PSD_SYSTEM = "system: {n_particles: 300, psd: [{name: a, lognormal: [10, 0.2], n_classes: 20}]}\n"
PSD_GRID = "grid: {phi: [0.4], stress: [10]}\n"
SPECS = {
    "good.yaml": "name: g\n" + GRID + "run: {strain: 0.05, transient_strain: 0}\n",
    "dupkey.yaml": "name: g\n" + GRID + "name: h\n",
    "huge.yaml": "name: g\ngrid: {delta: [2], alpha: [0.5], phi: [0.4], stress: [1e400]}\n",
    "tiny_stress.yaml": "name: g\ngrid: {delta: [2], alpha: [0.5], phi: [0.4], stress: [1e-9]}\n",
    "boolreal.yaml": "name: g\ngrid: {delta: [2], alpha: [0.5], phi: [0.4], stress: [10], realizations: true}\n",
    "strn.yaml": "name: g\n" + GRID + "system: {n_particles: \"500\"}\n",
    "smallbox.yaml": "name: g\ngrid: {delta: [4], alpha: [0.5], phi: [0.4], stress: [10]}\n"
                     "system: {n_particles: 50}\n",
    "list.yaml": "- 1\n- 2\n",
    "numname.yaml": "name: 2024\n" + GRID,
    "badyaml.yaml": "name: g\ngrid: {delta: [2\n",
    "unknown.yaml": "name: g\n" + GRID + "run: {strian: 3}\n",
    # campaigns over PSDs (system.psd)
    "psd_delta.yaml": "name: g\n" + PSD_SYSTEM + "grid: {delta: [2], phi: [0.4], stress: [10]}\n",
    "psd_file.yaml": "name: g\nsystem: {n_particles: 300, psd: [{name: a, file: nope.csv}]}\n" + PSD_GRID,
    "psd_neg.yaml": "name: g\nsystem: {n_particles: 300, psd: [{name: a, file: neg.csv}]}\n" + PSD_GRID,
    "psd_sigma.yaml": "name: g\nsystem: {psd: [{name: a, lognormal: [10, 0]}]}\n" + PSD_GRID,
    "psd_two.yaml": "name: g\nsystem: {psd: [{name: a, lognormal: [10, 0.2], normal: [10, 1]}]}\n" + PSD_GRID,
    "psd_dup.yaml": "name: g\nsystem: {psd: [{name: a, lognormal: [10, 0.2]}, {name: a, lognormal: [10, 0.3]}]}\n"
                    + PSD_GRID,
    "psd_box.yaml": "name: g\nsystem: {n_particles: 20, psd: [{name: a, lognormal: [10, 0.3]}]}\n" + PSD_GRID,
    "psd_large.yaml": "name: g\nsystem: {min_large_spheres: 10, psd: [{name: a, lognormal: [10, 0.3]}]}\n"
                      + PSD_GRID,
}

PSDS = {
    "neg.csv": "diameter_um,volume_fraction\n-2,0.5\n4,0.5\n",
    "sum.csv": "diameter_um,volume_fraction\n2,0.49\n4,0.5\n",
    "cum.csv": "diameter_um,cumulative_percent\n1,0\n2,50\n3,40\n4,100\n",
    "single.csv": "diameter_um,volume_fraction\n2,1\n4,0\n",
    "many.csv": "diameter_um,volume_fraction\n" + "".join(f"{1 + i},{1 / 201!r}\n" for i in range(201)),
    "nounit.csv": "diameter,volume_fraction\n2,0.5\n4,0.5\n",
    "tiny.csv": "diameter_um,volume_percent\n1e-300,50\n20,50\n",
    "total.csv": "diameter_um,volume_percent\n10,50\n20,50\nTotal,100\n",
    "blank.csv": "diameter_um,volume_percent\n10,50\n20,\n",
    "twofrac.csv": "Size (um),Volume (%),Cumulative (%)\n10,50,50\n20,50,100\n",
    "atoms.csv": "diameter_m,volume_percent\n1e-160,50\n2e-160,50\n",
}


@pytest.fixture(scope="module")
def userdir_template(tmp_path_factory) -> Path:
    """The working folder of ``userdir``, built once (its PSD campaign's results.nc takes seconds)."""
    d = tmp_path_factory.mktemp("template") / "work"
    d.mkdir()
    (d / "mine.nc").write_bytes(b"CDF\x01 my own data, not susp's")
    (d / "mine.png").write_bytes(b"\x89PNG\r\n\x1a\n my own picture")
    (d / "mine.xyz").write_text("2\nmy own snapshot\nA 0 0 0\nB 1 1 1\n")
    (d / "notes.txt").write_text("a user's notes\n")
    (d / "sub").mkdir()
    (d / "binary.yaml").write_bytes(bytes(range(128, 256)))
    for name, text in SPECS.items():
        (d / name).write_text(text)
    for name, text in PSDS.items():
        (d / name).write_text(text)
    shutil.copy(VALIDATION / "results.nc", d / "results.nc")
    shutil.copy(VALIDATION / "jamming.nc", d / "jamming.nc")
    # another campaign's results in a run folder
    (d / "other").mkdir()
    shutil.copy(VALIDATION / "results.nc", d / "other" / "results.nc")
    # a campaign folder with a finished job file
    (d / "camp" / "jobs").mkdir(parents=True)
    shutil.copy(VALIDATION / "results.nc", d / "camp" / "results.nc")
    shutil.copy(sorted((VALIDATION / "jobs").glob("*.nc"))[0], d / "camp" / "jobs" / "j.nc")
    # a campaign over PSDs whose jobs have not run yet: its results.nc, every point missing
    from susp_cli.spec import load_spec
    from susp_cli.sweep.grid import expand
    from susp_cli.sweep.storage import CampaignDir, combine

    (d / "psdcamp").mkdir()
    (d / "psdcamp" / "psd.yaml").write_text("name: g\n" + PSD_SYSTEM + "grid: {phi: [0.4, 0.45], stress: [0, .inf]}\n")
    spec, text = load_spec(d / "psdcamp" / "psd.yaml")
    combine(spec, text, expand(spec), CampaignDir(d / "psdcamp"))
    shutil.copy(d / "psdcamp" / "results.nc", d / "psd_results.nc")
    return d


@pytest.fixture
def userdir(userdir_template, tmp_path, monkeypatch):
    """A working folder with the user's own files and a finished campaign's outputs: a fresh
    copy of the template for each case, so that no case sees what another did."""
    d = tmp_path / "work"
    shutil.copytree(userdir_template, d)
    monkeypatch.chdir(d)
    return d


# (id, argv, what the one line must say)
CASES = [
    # --- simulate: numbers ---------------------------------------------------------------------
    ("sim-n-negative", SIM + ["--n-particles", "-3"], "--n-particles = -3"),
    ("sim-n-float", SIM + ["--n-particles", "60.5"], "'--n-particles'"),
    ("sim-phi-nan", SIM + ["--phi", "nan"], "--phi = nan"),
    ("sim-phi-above", SIM + ["--phi", "0.86"], "--phi = 0.86"),
    ("sim-delta-below", SIM + ["--delta", "0.5"], "--delta = 0.5"),
    ("sim-alpha-above", SIM + ["--alpha", "1.0000001"], "--alpha = 1.0000001"),
    ("sim-stress-negative", SIM + ["--stress", "-1"], "--stress = -1.0: must be 0, inf, or a number in [1e-06, 1e+06]"),
    ("sim-stress-denormal", SIM + ["--stress", "1e-320"], "--stress = 1e-320: must be 0, inf, or a number in"),
    ("sim-stress-huge", SIM + ["--stress", "2e6"], "--stress = 2000000.0: must be 0, inf, or a number in"),
    ("sim-stress-minus-inf", SIM + ["--stress", "-inf"], "--stress = -inf"),
    ("sim-strain-inf", SIM + ["--strain", "inf"], "--strain = inf"),
    ("sim-transient", SIM + ["--transient-strain", "0.2"], "--transient-strain = 0.2 must be < --strain = 0.1"),
    ("sim-kn-huge", SIM + ["--kn", "1e300"], "--kn = 1e+300"),
    ("sim-kn-inf", SIM + ["--kn", "inf"], "--kn = inf"),
    ("sim-mu-nan", SIM + ["--mu", "nan"], "--mu = nan"),
    ("sim-disp-max", SIM + ["--disp-max", "0"], "--disp-max = 0.0"),
    ("sim-seed", SIM + ["--seed", "-1"], "--seed = -1"),
    ("sim-max-steps", SIM + ["--max-steps", "0"], "--max-steps = 0"),
    ("sim-integrator", SIM + ["--integrator", "EULER"], "--integrator"),
    ("sim-lever", SIM + ["--contact-lever", "middle"], "--contact-lever"),
    ("sim-solver", SIM + ["--solver", "bogus"], "--solver = bogus: must be auto or one of"),
    ("sim-unknown-option", SIM + ["--bogus", "1"], "--bogus"),
    ("sim-box-too-small", SIM + ["--delta", "4", "--n-particles", "20"], "--n-particles = 20: box too small"),
    ("sim-psd-box-too-small", ["simulate", "--lognormal", "10", "0.3", "--n-particles", "20", "--strain", "0.1"],
     "--n-particles = 20: box too small"),
    ("sim-psd-delta-out-of-range", ["simulate", "--lognormal", "10", "3", "--strain", "0.1"],
     "--lognormal: its equivalent bidisperse mixture (delta 1331"),
    # --- simulate: paths -------------------------------------------------------------------------
    ("sim-output-foreign", SIM + ["--output", "mine.nc"], "--output = mine.nc: exists and was not written by susp"),
    # a susp file of another kind, or a campaign's job file, is not this command's to replace
    ("sim-output-over-jamming", SIM + ["--output", "jamming.nc"],
     "--output = jamming.nc: holds a jamming-point fit (susp fit), not a simulation job file; it would be overwritten"),
    ("sim-output-over-results", SIM + ["--output", "results.nc"],
     "--output = results.nc: holds a campaign's results (susp run), not a simulation job file"),
    ("sim-output-over-campaign-job", SIM + ["--output", "camp/jobs/j.nc"],
     "--output = camp/jobs/j.nc: is a job file of the campaign in camp (susp run writes it)"),
    ("sim-output-suffix", SIM + ["--output", "o.txt"], "--output = o.txt: the file name must end in .nc"),
    ("sim-output-folder", SIM + ["--output", "sub"], "--output = sub"),
    ("sim-output-nofolder", SIM + ["--output", "nodir/o.nc"], "--output = nodir/o.nc: folder nodir does not exist"),
    ("sim-checkpoint-foreign", SIM + ["--output", "o.nc", "--checkpoint", "mine.nc"], "--checkpoint = mine.nc"),
    ("sim-checkpoint-same", SIM + ["--output", "o.nc", "--checkpoint", "o.nc"], "the same file as the output"),
    ("sim-checkpoint-folder", SIM + ["--output", "o.nc", "--checkpoint", "sub"], "--checkpoint = sub: is a folder"),
    ("sim-plot-foreign", SIM + ["--output", "o.nc", "--plot", "mine.png"], "--plot = mine.png: exists and was not"),
    ("sim-snapshot-png-foreign", SIM + ["--output", "o.nc", "--snapshot-png", "mine.png"],
     "--snapshot-png = mine.png: exists and was not written by susp"),
    ("sim-plot-nofolder", SIM + ["--output", "o.nc", "--plot", "nodir/x.png"], "--plot = nodir/x.png: folder nodir"),
    ("sim-snapshots-foreign", SIM + ["--output", "o.nc", "--snapshot-interval", "0.01", "--snapshots", "mine.xyz"],
     "--snapshots = mine.xyz: exists and was not written by susp"),
    ("sim-snapshots-default-foreign", SIM + ["--output", "mine_run.nc", "--snapshot-interval", "0.01"],
     None),  # filled in below: OUTPUT.xyz is the user's file
    ("sim-snapshots-no-interval", SIM + ["--output", "o.nc", "--snapshots", "s.xyz"],
     "--snapshots = s.xyz: needs --snapshot-interval"),
    ("sim-snapshots-suffix", SIM + ["--output", "o.nc", "--snapshot-interval", "0.01", "--snapshots", "s.txt"],
     "--snapshots = s.txt: the file name must end in .xyz"),
    # --- run -------------------------------------------------------------------------------------
    ("run-missing", ["run", "nope.yaml"], "SPEC = nope.yaml: no such file"),
    ("run-folder", ["run", "sub"], "SPEC = sub"),
    ("run-binary", ["run", "binary.yaml"], "SPEC = binary.yaml: not a text file"),
    ("run-not-mapping", ["run", "list.yaml"], "list.yaml: a run spec must be a YAML mapping"),
    ("run-bad-yaml", ["run", "badyaml.yaml"], "badyaml.yaml: not valid YAML at line"),
    ("run-duplicate-key", ["run", "dupkey.yaml"], "key 'name' appears twice"),
    ("run-name-a-number", ["run", "numname.yaml"],
     "numname.yaml: name = 2024: must be text, and YAML reads this as a number: put it in quotes (\"2024\")"),
    ("run-overflow", ["run", "huge.yaml"], "1e400: too large for a number"),
    ("run-tiny-stress", ["run", "tiny_stress.yaml"], "grid.stress[0] = 1e-09: must be 0, inf, or a number in"),
    ("run-bool-int", ["run", "boolreal.yaml"], "grid.realizations = true: must be an integer in [1, 1000]"),
    ("run-string-int", ["run", "strn.yaml"], "system.n_particles = '500': must be an integer"),
    ("run-small-box", ["run", "smallbox.yaml"], "system.n_particles = 50:"),
    ("run-unknown-key", ["run", "unknown.yaml"], "run.strian: unknown key (did you mean strain?)"),
    ("run-psd-delta", ["run", "psd_delta.yaml"], "grid.delta: not with system.psd"),
    ("run-psd-file", ["run", "psd_file.yaml"], "system.psd[0].file = nope.csv: file not found"),
    ("run-psd-negative", ["run", "psd_neg.yaml"], "system.psd[0].file = neg.csv: diameter -2 um: sizes must be"),
    ("run-psd-sigma", ["run", "psd_sigma.yaml"], "system.psd[0].lognormal SIGMA_LN = 0.0: must be in (0, 3]"),
    ("run-psd-two-sources", ["run", "psd_two.yaml"], "system.psd[0]: give exactly one of file, lognormal, normal"),
    ("run-psd-duplicate", ["run", "psd_dup.yaml"], "system.psd[1].name = 'a': duplicate name"),
    ("run-psd-small-box", ["run", "psd_box.yaml"], "system.n_particles = 20: "),
    ("run-psd-min-large", ["run", "psd_large.yaml"], "system.min_large_spheres: not with system.psd"),
    ("run-output-file", ["run", "good.yaml", "-o", "notes.txt"], "--output = notes.txt: exists and is not a folder"),
    ("run-output-uncreatable", ["run", "good.yaml", "-o", "notes.txt/x"], "--output = notes.txt/x: cannot create"),
    ("run-foreign-results", ["run", "good.yaml", "-o", "other"], "other"),
    ("run-workers", ["run", "good.yaml", "--workers", "0"], "--workers = 0: must be an integer >= 1"),
    ("run-scheduler", ["run", "good.yaml", "--scheduler", "nonsense"], "--scheduler = nonsense"),
    ("run-collect-dry", ["run", "good.yaml", "--collect", "--dry-run"], "--collect: cannot be combined with --dry-run"),
    # a mistyped campaign folder is not made: nothing to collect there
    ("run-collect-nowhere", ["run", "good.yaml", "--collect", "-o", "typo"],
     "--output = typo: no campaign there (no jobs/ folder), nothing for --collect to read"),
    ("run-resummarize-workers", ["run", "good.yaml", "--resummarize", "--workers", "2", "-o", "fresh"],
     "--resummarize: runs no jobs, so --workers and --scheduler do not apply"),
    ("run-dry-run-other-campaign", ["run", "good.yaml", "-o", "other", "--dry-run"],
     "--output = other: holds the results.nc of campaign 'validation', not 'g'; refusing to replace it"),
    ("run-reuse-nowhere", ["run", "good.yaml", "--reuse-from", "typo"],
     "--reuse-from = typo: no campaign there (no jobs/ folder)"),
    ("run-reuse-itself", ["run", "good.yaml", "-o", "psdcamp", "--reuse-from", "psdcamp"],
     "--reuse-from = psdcamp: is the output folder itself"),
    # --- show ------------------------------------------------------------------------------------
    ("show-missing", ["show", "nope.nc"], "nope.nc"),
    ("show-foreign", ["show", "mine.nc"], "mine.nc"),
    ("show-var", ["show", "results.nc", "--var", "bogus"], "--var = bogus"),
    ("show-folder", ["show", "other"], "RESULTS = other: a folder, not a file (needs a results.nc written by "
                                       "`susp run`); in it: other/results.nc"),
    ("fit-folder", ["fit", "sub"], "RESULTS = sub: a folder, not a file"),
    ("show-psd-var", ["show", "psd_results.nc", "--var", "delta"], "--var = delta: not a summary variable"),
    # --- fit -------------------------------------------------------------------------------------
    ("fit-missing", ["fit", "nope.nc"], "nope.nc"),
    ("fit-foreign", ["fit", "mine.nc"], "mine.nc"),
    ("fit-jamming-file", ["fit", "jamming.nc"], "jamming.nc"),
    ("fit-output-foreign", ["fit", "results.nc", "--output", "mine.nc"], "--output = mine.nc: exists and was not"),
    ("fit-plot-foreign", ["fit", "results.nc", "--plot", "mine.png"], "--plot = mine.png: exists and was not"),
    ("fit-output-over-results", ["fit", "results.nc", "--output", "other/results.nc"],
     "--output = other/results.nc: holds a campaign's results (susp run), not a jamming-point fit"),
    ("fit-output-over-job", ["fit", "results.nc", "--output", "camp/jobs/j.nc"],
     "--output = camp/jobs/j.nc: is a job file of the campaign in camp"),
    ("fit-output-suffix", ["fit", "results.nc", "--output", "j.txt"], "--output = j.txt"),
    ("fit-low-stress", ["fit", "results.nc", "--low-stress", "7"], "--low-stress"),
    ("fit-branches-swapped", ["fit", "results.nc", "--low-stress", "100", "--high-stress", "0.1"],
     "--low-stress = 100: the frictionless branch (--low-stress, here 100) must not be at a higher stress than the "
     "frictional one (--high-stress, here 0.1); results.nc has stresses 0.1, 1, 10, 100"),
    ("fit-psd-plot", ["fit", "psd_results.nc", "--plot", "f.png"], "--plot: not for psd_results.nc, a campaign over"),
    ("fit-psd-nothing", ["fit", "psd_results.nc"], "psd_results.nc: nothing to fit: no (psd) has two flowing"),
    # --- plot ------------------------------------------------------------------------------------
    ("plot-kind", ["plot", "results.nc", "--kind", "bogus", "--plot", "f.png"], "--kind"),
    ("plot-foreign-figure", ["plot", "results.nc", "--kind", "flow-curve", "--phi", "0.55", "--plot", "mine.png"],
     "--plot = mine.png: exists and was not written by susp"),
    ("plot-foreign-figure-old-option", ["plot", "results.nc", "--kind", "flow-curve", "--phi", "0.55", "-o",
                                        "mine.png"], "mine.png: exists and was not written by susp"),
    ("plot-suffix", ["plot", "results.nc", "--kind", "flow-curve", "--phi", "0.55", "--plot", "f.bmp"], "f.bmp"),
    ("plot-phi-absent", ["plot", "results.nc", "--kind", "flow-curve", "--phi", "0.9", "--plot", "f.png"], "--phi"),
    ("plot-foreign-input", ["plot", "mine.nc", "--kind", "flow-curve", "--plot", "f.png"], "mine.nc"),
    ("plot-psd-kind", ["plot", "psd_results.nc", "--kind", "eta-alpha", "--plot", "f.png"],
     "--kind eta-alpha: not for psd_results.nc, a campaign over PSDs"),
    ("plot-psd-per", ["plot", "psd_results.nc", "--kind", "flow-curve", "--per", "alpha", "--plot", "f.png"],
     "--per = alpha: must be psd or phi"),
    ("plot-psd-name", ["plot", "psd_results.nc", "--kind", "flow-curve", "--per", "phi", "--psd", "b", "--plot",
                       "f.png"], "--psd = b: not in the dataset (available: a)"),
    ("plot-psd-missing", ["plot", "psd_results.nc", "--kind", "eta-phi", "--stress", "0", "--plot", "f.png"],
     "no finished state points at stress = 0"),
    ("plot-sigma0", ["plot", "results.nc", "--kind", "flow-curve", "--phi", "0.55", "--plot", "f.png",
                     "--sigma0-pa", "-1"], "--sigma0-pa = -1"),
    # --- predict ---------------------------------------------------------------------------------
    ("predict-alpha", ["predict", "flow-curve", "--alpha", "1.5", "--phi", "0.5", "--stress", "1"], "--alpha"),
    ("predict-phi", ["predict", "flow-curve", "--alpha", "0.5", "--phi", "1.2", "--stress", "1"], "--phi"),
    ("predict-stress", ["predict", "flow-curve", "--alpha", "0.5", "--phi", "0.5", "--stress", "-1"], "--stress"),
    ("predict-delta", ["predict", "flow-curve", "--delta", "0.5", "--alpha", "0.5", "--phi", "0.5", "--stress", "1"],
     "--delta"),
    ("predict-output-foreign", ["predict", "flow-curve", "--alpha", "0.5", "--phi", "0.5", "--stress", "1",
                                "--output", "mine.nc"], "--output = mine.nc: exists and was not written by susp"),
    # sizes no suspension has: their powers leave floating point (a traceback or NaN before)
    ("predict-psd-lognormal-tiny", ["predict", "psd", "--lognormal", "1e-120", "0.3", "--phi", "0.55"],
     "--lognormal 1e-120 0.3 (um): radius 1.52415e-121 um is outside [1e-06, 1e+07] um (1 pm to 10 m)"),
    ("predict-psd-lognormal-huge", ["predict", "psd", "--lognormal", "1e120", "0.3", "--phi", "0.55"],
     "--lognormal 1e+120 0.3 (um): radius 1.52415e+119 um is outside"),
    ("predict-psd-csv-tiny-class", ["predict", "psd", "--psd", "tiny.csv", "--phi", "0.55"],
     "--psd = tiny.csv: radius 5e-301 um is outside [1e-06, 1e+07] um"),
    # an export's extra rows and columns: where they are
    ("predict-psd-csv-total-row", ["predict", "psd", "--psd", "total.csv", "--phi", "0.55"],
     "--psd = total.csv: data row 3, column 'diameter_um': 'Total', not a number"),
    ("predict-psd-csv-blank-cell", ["predict", "psd", "--psd", "blank.csv", "--phi", "0.55"],
     "--psd = blank.csv: data row 2, column 'volume_percent': an empty cell"),
    ("predict-psd-csv-two-fractions", ["predict", "psd", "--psd", "twofrac.csv", "--phi", "0.55"],
     "--psd = twofrac.csv: needs exactly one size and one fraction column, found 'Size (um)', 'Volume (%)', "
     "'Cumulative (%)'"),
    ("predict-psd-csv-atoms", ["predict", "psd", "--psd", "atoms.csv", "--phi", "0.55"],
     "--psd = atoms.csv: radius 5e-161 m is outside [1e-12, 10] m"),
    ("sim-psd-lognormal-tiny", ["simulate", "--lognormal", "1e-200", "0.1", "--phi", "0.5", "--n-particles", "300",
                                "--strain", "0.01"], "--lognormal 1e-200 0.1 (um): radius"),
    # options that another option makes moot are refused when typed, not ignored
    ("predict-fitted-phi-j0", ["predict", "flow-curve", "--alpha", "0.5", "--phi", "0.5", "--stress", "1",
                               "--packing", "fitted", "--jamming", "jamming.nc", "--phi-j0", "0.6"],
     "--phi-j0 = 0.6: not used with --packing fitted, whose jamming points (the pure ends included) come from "
     "--jamming"),
    ("predict-fitted-phi-jmu", ["predict", "fines", "--delta", "4", "--packing", "fitted", "--jamming", "jamming.nc",
                                "--phi-jmu", "0.55"], "--phi-jmu = 0.55: not used with --packing fitted"),
    ("predict-psd-file-n-classes", ["predict", "psd", "--psd", "neg.csv", "--n-classes", "5", "--phi", "0.5"],
     "--n-classes = 5: only with --lognormal or --normal; --psd = neg.csv has its own size classes"),
    ("sim-n-classes-without-psd", SIM + ["--n-classes", "5"],
     "--n-classes = 5: only with --lognormal or --normal (the classes of a size distribution)"),
    ("predict-output-over-results", ["predict", "flow-curve", "--alpha", "0.5", "--phi", "0.5", "--stress", "1",
                                     "--output", "results.nc"],
     "--output = results.nc: holds a campaign's results (susp run), not a model prediction; it would be overwritten"),
    ("predict-psd-output-over-jamming", ["predict", "psd", "--lognormal", "10", "0.3", "--phi", "0.5",
                                         "--output", "jamming.nc"],
     "--output = jamming.nc: holds a jamming-point fit (susp fit), not a model prediction"),
    ("predict-plot-foreign", ["predict", "flow-curve", "--alpha", "0.5", "--phi", "0.5", "--stress", "1",
                              "--plot", "mine.png"], "--plot = mine.png: exists and was not written by susp"),
    ("predict-jamming-foreign", ["predict", "flow-curve", "--alpha", "0.5", "--phi", "0.5", "--stress", "1",
                                 "--packing", "fitted", "--jamming", "mine.nc"], "mine.nc"),
    ("predict-eta0", ["predict", "flow-curve", "--alpha", "0.5", "--phi", "0.5", "--stress", "1",
                      "--eta0-pa-s", "0"], "--eta0-pa-s = 0"),
    # --- predict psd -----------------------------------------------------------------------------
    ("psd-missing", ["predict", "psd", "--psd", "nope.csv", "--phi", "0.5"], "--psd = nope.csv: file not found"),
    ("psd-binary", ["predict", "psd", "--psd", "binary.yaml", "--phi", "0.5"], "--psd = binary.yaml: not a readable"),
    ("psd-not-csv", ["predict", "psd", "--psd", "notes.txt", "--phi", "0.5"], "--psd = notes.txt"),
    ("psd-negative", ["predict", "psd", "--psd", "neg.csv", "--phi", "0.5"], "--psd = neg.csv: diameter -2 um: sizes"),
    ("psd-sum", ["predict", "psd", "--psd", "sum.csv", "--phi", "0.5"],
     "--psd = sum.csv: volume fractions sum to 0.99; must sum to 1 within 1e-06"),
    ("psd-cumulative", ["predict", "psd", "--psd", "cum.csv", "--phi", "0.5"], "must not decrease"),
    ("psd-single", ["predict", "psd", "--psd", "single.csv", "--phi", "0.5"], "--psd = single.csv: a single size"),
    ("psd-too-many", ["predict", "psd", "--psd", "many.csv", "--phi", "0.5"], "201 size classes; at most 200"),
    ("psd-no-unit", ["predict", "psd", "--psd", "nounit.csv", "--phi", "0.5"], "states no unit"),
    ("psd-size-unit", ["predict", "psd", "--psd", "nounit.csv", "--size-unit", "inch", "--phi", "0.5"],
     "--size-unit = inch: unknown length unit"),
    ("psd-none", ["predict", "psd", "--phi", "0.5"], "--psd: required"),
    ("psd-two", ["predict", "psd", "--psd", "neg.csv", "--lognormal", "10", "0.3", "--phi", "0.5"],
     "--lognormal: give one of"),
    ("psd-lognormal", ["predict", "psd", "--lognormal", "10", "0", "--phi", "0.5"], "--lognormal SIGMA_LN = 0.0"),
    ("psd-normal", ["predict", "psd", "--normal", "-1", "1", "--phi", "0.5"], "--normal MEAN = -1.0"),
    ("psd-n-classes", ["predict", "psd", "--lognormal", "10", "0.3", "--n-classes", "500", "--phi", "0.5"],
     "--n-classes = 500"),
    ("psd-phi", ["predict", "psd", "--lognormal", "10", "0.3", "--phi", "1"], "--phi = 1.0"),
    ("psd-jmu-above-j0", ["predict", "psd", "--lognormal", "10", "0.3", "--phi", "0.5", "--phi-jmu", "0.7"],
     "--phi-jmu = 0.7: must be in (0, --phi-j0 = 0.64]"),
    ("psd-no-phi", ["predict", "psd", "--lognormal", "10", "0.3"], "--phi: required"),
    ("psd-mass-no-densities", ["predict", "psd", "--lognormal", "10", "0.3", "--mass-fraction", "0.7"],
     "--densities: required with --mass-fraction"),
    ("psd-mass-and-phi", ["predict", "psd", "--lognormal", "10", "0.3", "--mass-fraction", "0.7", "--phi", "0.5",
                          "--densities", "2.7", "1"], "--mass-fraction: give --phi or --mass-fraction, not both"),
    ("psd-mass-range", ["predict", "psd", "--lognormal", "10", "0.3", "--mass-fraction", "1.2", "--densities",
                        "2.7", "1"], "--mass-fraction = 1.2: must be in (0, 1)"),
    ("psd-density", ["predict", "psd", "--lognormal", "10", "0.3", "--mass-fraction", "0.7", "--densities",
                     "0", "1"], "--densities RHO_SOLID = 0.0: must be in (0, inf)"),
    ("psd-density-alone", ["predict", "psd", "--lognormal", "10", "0.3", "--phi", "0.5", "--densities", "2.7", "1"],
     "--densities: only used with --mass-fraction"),
    ("psd-mass-add", ["predict", "psd", "--lognormal", "10", "0.3", "--add", "neg.csv", "--mass-fraction", "0.7"],
     "--mass-fraction: not used with --add"),
    ("psd-output-foreign", ["predict", "psd", "--lognormal", "10", "0.3", "--phi", "0.5", "-o", "mine.nc"],
     "--output = mine.nc: exists and was not written by susp"),
    ("psd-add-missing", ["predict", "psd", "--lognormal", "10", "0.3", "--add", "nope.csv"], "--add = nope.csv"),
    ("psd-add-phi", ["predict", "psd", "--lognormal", "10", "0.3", "--add", "neg.csv", "--phi", "0.5"],
     "--phi: not used with --add"),
    ("psd-add-path", ["predict", "psd", "--lognormal", "10", "0.3", "--add", "neg.csv", "--path", "uphill"],
     "--path = uphill"),
    ("psd-phi-init-alone", ["predict", "psd", "--lognormal", "10", "0.3", "--phi-init", "0.5"],
     "--phi-init: only used with --add"),
    ("predict-oversized", ["predict", "flow-curve", "--alpha", "0.5", "--phi", "0.5", "--stress-range", "1", "100",
                           "--n-stress", "100000000"], "--n-stress"),
]


def test_the_table_covers_every_command():
    from susp_cli.cli import app

    commands = {c.name for c in app.registered_commands} | {g.name for g in app.registered_groups}
    covered = {argv[0] for _, argv, _ in CASES}
    assert commands <= covered, commands - covered


@pytest.mark.parametrize("argv, needle", [(argv, needle) for _, argv, needle in CASES],
                         ids=[case_id for case_id, _, _ in CASES])
def test_bad_input_gets_one_line_exit_2_and_changes_no_file(argv, needle, userdir, capsys):
    if needle is None:  # the default snapshot file OUTPUT.xyz is one of the user's
        (userdir / "mine_run.xyz").write_text((userdir / "mine.xyz").read_text())
        needle = "--snapshots (default OUTPUT with .xyz) = mine_run.xyz: exists and was not written by susp"
    before = folder_hash(userdir)
    t0 = time.perf_counter()
    code, out, err = run(argv, capsys)
    elapsed = time.perf_counter() - t0
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert code == 2, (code, out[-500:], err[-2000:])
    assert len(lines) == 1, err
    assert lines[0].startswith("Error: ") and needle in lines[0], lines[0]
    assert "Traceback" not in err + out
    assert folder_hash(userdir) == before, "a file changed"
    # refused before any computation (the slowest row reads a results file or builds a packing)
    assert elapsed < 30, elapsed
