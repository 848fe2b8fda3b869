"""``susp simulate`` as a user runs it: outputs, summary line, snapshots, errors."""

import pytest
import xarray as xr

from cli_helpers import run

SMALL = ["simulate", "--delta", "1.4", "--alpha", "0.5", "--phi", "0.5", "--stress", "10", "--n-particles", "60",
         "--strain", "0.06", "--transient-strain", "0.02", "--kn", "2000", "--seed", "2"]


def test_simulate_writes_dataset_snapshots_and_summary(tmp_path, capsys):
    out = tmp_path / "job.nc"
    code, stdout, _ = run(SMALL + ["--output", str(out), "--snapshot-interval", "0.02",
                                   "--plot", str(tmp_path / "snap.png")], capsys)
    assert code == 0
    assert "eta_r = " in stdout and "status ok" in stdout
    ds = xr.open_dataset(out)
    assert str(ds["status"].values) == "ok"
    assert float(ds["eta_r"]) > 1.0
    assert ds.attrs["params_json"]
    ds.close()
    ase_io = pytest.importorskip("ase.io")
    frames = ase_io.read(str(tmp_path / "job.xyz"), index=":")
    assert len(frames) >= 3  # strain 0, 0.02, 0.04, ...
    assert frames[-1].info["strain"] > frames[0].info["strain"]
    assert (tmp_path / "snap.png").stat().st_size > 1000


@pytest.mark.parametrize("bad, needle", [
    (["--phi", "1.2"], "--phi = 1.2"),
    (["--alpha", "-0.1"], "--alpha = -0.1"),
    (["--delta", "0.5"], "--delta = 0.5"),
    (["--stress", "-3"], "--stress = -3"),
    (["--n-particles", "20", "--delta", "4"], "--n-particles = 20: box too small"),
    (["--n-particles", "20", "--delta", "4"], "use n_particles >= "),
])
def test_bad_input_one_line_exit_2_no_file(tmp_path, capsys, bad, needle):
    out = tmp_path / "job.nc"
    code, _, err = run(SMALL + bad + ["--output", str(out)], capsys)
    assert code == 2
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in err
    assert not out.exists()


def test_a_box_too_small_is_refused_before_the_packing_is_built(tmp_path, capsys, monkeypatch):
    # bad input gets its line before any computation: no packing, no progress bar
    import susp_cli.sim.engine as engine

    def no_packing(*a, **k):
        raise AssertionError("the packing was built for a box the engine refuses")

    monkeypatch.setattr(engine, "random_packing", no_packing)
    out = tmp_path / "job.nc"
    code, stdout, err = run(SMALL + ["--n-particles", "145", "--delta", "4", "--alpha", "0.25", "--phi", "0.55",
                                     "--output", str(out)], capsys)
    assert code == 2 and "--n-particles = 145: box too small" in err and "use n_particles >= 146" in err
    assert "strain" not in stdout and not out.exists()


def test_a_psd_too_wide_for_any_box_is_refused_after_a_bounded_search(monkeypatch):
    # sigma_ln 3 spans ten decades of radius: the draw's largest sphere grows with N as fast as
    # the box, so no N the engine allows fits; the search for one must stop at that N and say so
    # (it once drew ever larger samples without end)
    import susp_cli.sim.polydisperse as poly
    from susp_cli.model.psd import lognormal_psd
    from susp_cli.sim.composition import psd_box_too_small

    draws, real_draw = [], poly.draw_radii

    def counted(radius, volume_fraction, n, seed):
        draws.append(n)
        assert len(draws) < 1000 and n <= 200_000, "the search for a box that fits does not stop"
        return real_draw(radius, volume_fraction, n, seed)

    monkeypatch.setattr(poly, "draw_radii", counted)
    pp = poly.psd_state_point(lognormal_psd(10, 3.0, n_classes=100))["psd"]
    why = psd_box_too_small(100, pp.radius, pp.volume_fraction, 0.55, 1)
    assert why.startswith("box too small") and "every N up to the engine's 200000" in why
    assert max(draws) == 200_000 and "\n" not in why
    # a PSD that fits at a larger N is told that N, and it does fit there
    pp = poly.psd_state_point(lognormal_psd(10, 1.0, n_classes=100))["psd"]
    why = psd_box_too_small(1000, pp.radius, pp.volume_fraction, 0.55, 1)
    n_min = int(why.split("use n_particles >= ")[1].split(",")[0])
    assert n_min > 1000 and psd_box_too_small(n_min, pp.radius, pp.volume_fraction, 0.55, 1) is None


@pytest.mark.parametrize("sigma_ln, delta", [("1.5", "45.1"), ("3", "1331")])
def test_a_psd_whose_equivalent_mixture_the_engine_refuses_is_told_so_naming_the_option(
        tmp_path, capsys, sigma_ln, delta):
    out = tmp_path / "job.nc"
    code, _, err = run(["simulate", "--lognormal", "10", sigma_ln, "--n-particles", "1000", "--strain", "0.01",
                        "--transient-strain", "0", "--output", str(out)], capsys)
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and not out.exists(), err
    assert lines[0].startswith(f"Error: --lognormal: its equivalent bidisperse mixture (delta {delta}")
    assert "delta = " in lines[0] and "[1, 20]" in lines[0]


def test_show_reads_one_jobs_file(tmp_path, capsys):
    # what `susp simulate` wrote, as `susp show` tells it: the state point, the status and
    # every steady-state value with its error, the one asked for first; the header is one line
    # even where the path is long (a campaign's jobs/ folder deep in a project tree)
    out = tmp_path / ("a_long_project_folder_name_" * 3) / "job.nc"
    out.parent.mkdir()
    assert run(SMALL + ["--output", str(out)], capsys)[0] == 0
    ds = xr.open_dataset(out)
    code, stdout, _ = run(["show", str(out), "--var", "N1"], capsys)
    assert code == 0
    assert "one job, delta 1.4, alpha 0.5, phi 0.5, stress 10 (sigma/sigma0), N = 60, seed 2" in stdout
    assert "status: ok" in stdout
    rows = [ln for ln in stdout.splitlines() if ln.startswith("│ ")]
    first = [c.strip() for c in rows[0].strip("│").split("│")]
    assert first[0] == "N1" and first[1] == f"{float(ds['N1']):.4g} ± {float(ds['N1_sem']):.2g}"
    eta = next([c.strip() for c in r.strip("│").split("│")] for r in rows if r.startswith("│ eta_r "))
    assert eta[1] == f"{float(ds['eta_r']):.4g} ± {float(ds['eta_r_sem']):.2g}" and eta[2] == "eta/eta0"
    assert not any(r.startswith("│ eta_r_sem ") for r in rows)  # errors stand beside their values
    assert "eta_r_creep" in stdout.split("left out:")[1]  # NaN for a flowing run: said, not tabulated
    ds.close()
    code, _, err = run(["show", str(out), "--var", "bogus"], capsys)
    assert code == 2 and err.count("\n") == 1 and "--var = bogus: not a summary variable" in err


def test_show_of_a_jammed_jobs_file_says_why_it_jammed(capsys):
    from pathlib import Path

    jobs = Path(__file__).resolve().parent.parent / "docs" / "data" / "claim5" / "jobs"
    for f in sorted(jobs.glob("*.nc")):
        with xr.open_dataset(f) as ds:
            if ds.attrs["status"] == "jammed":
                reason = ds.attrs["jam_reason"]
                break
    else:
        pytest.skip("no jammed job file shipped")
    code, stdout, _ = run(["show", str(f)], capsys)
    assert code == 0 and f"status: jammed ({reason})" in " ".join(stdout.split())
    eta = next(ln for ln in stdout.splitlines() if ln.startswith("│ eta_r "))
    assert [c.strip() for c in eta.strip("│").split("│")][1] == "inf"


def test_a_run_too_short_for_an_error_bar_says_so_instead_of_nan(tmp_path, capsys):
    """One sample past the transient has no blocking error: the summary line says why, not '+- nan'."""
    out = tmp_path / "one.nc"
    code, stdout, _ = run(["simulate", "--delta", "2", "--alpha", "0.5", "--phi", "0.45", "--n-particles", "40",
                           "--strain", "0.01", "--transient-strain", "0", "--output-interval", "0.01",
                           "-o", str(out)], capsys)
    assert code == 0
    with xr.open_dataset(out) as ds:
        assert not float(ds["eta_r_sem"]) == float(ds["eta_r_sem"])  # NaN: a single sample
    line = next(ln for ln in stdout.splitlines() if ln.startswith("eta_r = "))
    assert "nan" not in line and "no error bar: too few samples" in line, line


def test_show_reads_a_checkpoint_of_a_run_that_is_still_going(tmp_path, capsys):
    """`susp show JOB.ckpt` tells how far a run has got and what its last samples
    are, so that a long (creeping) run is watched without stopping it: the state
    point, strain / steps / job time, and the last 10 samples' eta_r as saved."""
    import numpy as np

    from susp_cli.jobrun import save_checkpoint
    from susp_cli.sim.engine import SAMPLE_FIELDS, Simulation
    from susp_cli.sim.params import SimParams

    params = SimParams(delta=1.4, alpha=0.5, phi=0.5, stress=10.0, n_particles=60, strain=0.2,
                       transient_strain=0.04, seed=2, kn=2000.0, output_interval=0.01, checkpoint_interval=0.12)
    ckpt = tmp_path / "job.ckpt"

    class Stop(Exception):
        pass

    def save_and_stop(state):  # the run is stopped at its first checkpoint, as by a kill after it
        save_checkpoint(ckpt, params, state)
        raise Stop

    with pytest.raises(Stop):
        Simulation(params).run(checkpoint=save_and_stop)
    with np.load(ckpt) as z:
        strain, step, samples = float(z["strain"]), int(z["step"]), z["samples"]
    assert samples.shape[0] == 12
    code, stdout, _ = run(["show", str(ckpt)], capsys)
    assert code == 0, stdout
    assert (f"{ckpt}: checkpoint of one job, delta 1.4, alpha 0.5, phi 0.5, stress 10 (sigma/sigma0), N = 60, "
            "seed 2, strain 0.2") in stdout
    assert f"reached: strain {strain:.4g} of 0.2 in {step:,} steps" in stdout
    assert "last 10 of 12 samples" in stdout
    rows = [[c.strip() for c in ln.strip("│").split("│")] for ln in stdout.splitlines() if ln.startswith("│ ")]
    i = SAMPLE_FIELDS.index("eta_r")
    assert [r[1] for r in rows] == [f"{v:.4g}" for v in samples[-10:, i]]
    assert [r[0] for r in rows] == [f"{v:.4g}" for v in samples[-10:, SAMPLE_FIELDS.index("strain")]]
    # --var adds a column of the samples; one that is none is refused with the allowed ones
    code, stdout, _ = run(["show", str(ckpt), "--var", "N1"], capsys)
    header = next([c.strip() for c in ln.strip("┃").split("┃")] for ln in stdout.splitlines() if ln.startswith("┃"))
    assert code == 0 and header[:3] == ["strain", "N1", "eta_r"]
    code, _, err = run(["show", str(ckpt), "--var", "bogus"], capsys)
    assert code == 2 and err.count("\n") == 1 and "--var = bogus: not a sample column" in err
    # not a checkpoint: one line, exit 2
    (tmp_path / "other.ckpt").write_text("not one")
    code, _, err = run(["show", str(tmp_path / "other.ckpt")], capsys)
    assert code == 2 and err.strip() == f"Error: RESULTS = {tmp_path / 'other.ckpt'}: not a susp checkpoint " \
                                        "(written by `susp run` or `susp simulate --checkpoint`)"
