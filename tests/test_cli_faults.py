"""Bad paths, impossible numbers and faults in ``susp simulate`` (issue: bad
input and faults): one line naming the option, exit 2 before any
computation, and no file that the run did not write changed; a run that
cannot reach its strain ends with an error instead of running for days."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cli_helpers import run
from susp_cli.sim import engine
from susp_cli.sim.engine import Simulation, StallError
from susp_cli.sim.params import SimParams

B = ["simulate", "--delta", "1", "--alpha", "0.5", "--phi", "0.4", "--stress", "10", "--n-particles", "60",
     "--strain", "0.1", "--transient-strain", "0"]


def folder_hash(path):
    h = hashlib.sha256()
    for p in sorted(path.rglob("*")):
        h.update(str(p.relative_to(path)).encode())
        if p.is_file():
            h.update(p.read_bytes())
    return h.hexdigest()


def one_line(err, needle):
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert needle in lines[0], lines[0]
    assert "Traceback" not in err


def _checkpoint(path, stress):
    """A genuine checkpoint of the run B at ``stress``, after three steps; its params and state."""
    from susp_cli.jobrun import save_checkpoint

    p = SimParams(delta=1, alpha=0.5, phi=0.4, stress=stress, n_particles=60, strain=0.1, transient_strain=0)
    sim = Simulation(p)
    for _ in range(3):
        sim.step()
    save_checkpoint(path, p, sim.s)
    return p, sim.s


def _other_checkpoint(tmp_path):
    """A genuine checkpoint, of another run (other parameters)."""
    _checkpoint(tmp_path / "other.ckpt", 20)
    return tmp_path / "other.ckpt"


@pytest.mark.parametrize("extra, needle", [
    (["--transient-strain", "0.2"], "--transient-strain = 0.2 must be < --strain = 0.1"),
    (["--solver", "bogus"], "--solver = bogus: must be auto or one of pardiso32"),
    (["--stress", "nan"], "--stress = nan"),
])
def test_messages_name_the_options(tmp_path, capsys, extra, needle):
    before = folder_hash(tmp_path)
    code, _, err = run(B + extra + ["--output", str(tmp_path / "o.nc")], capsys)
    assert code == 2
    one_line(err, needle)
    assert folder_hash(tmp_path) == before


def test_a_short_run_without_transient_strain_names_the_default_and_the_range(tmp_path, capsys):
    """--strain 0.5 alone: the default --transient-strain (2) is what stands in the way; say so."""
    short = B[:B.index("--transient-strain")] + ["--strain", "0.5"]  # B's --strain 0.1 is overridden
    code, _, err = run(short + ["--output", str(tmp_path / "o.nc")], capsys)
    assert code == 2
    one_line(err, "--strain = 0.5: must exceed --transient-strain, the strain discarded before averaging "
                  "(2 by default); give --transient-strain in [0, 0.5)")
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("case", ["precious", "same-as-output", "other-run", "strain-inf", "kn-huge", "kn-inf",
                                  "output-is-dir", "snapshot-png-nodir", "checkpoint-nodir"])
def test_bad_paths_and_numbers_one_line_exit_2_nothing_touched(tmp_path, capsys, case):
    out = tmp_path / "c2.nc"
    extra, needle = [], ""
    if case == "precious":
        (tmp_path / "precious.nc").write_bytes(b"years of work")
        extra, needle = ["--checkpoint", str(tmp_path / "precious.nc")], "--checkpoint = "
    elif case == "same-as-output":
        extra, needle = ["--checkpoint", str(out)], "the same file as the output"
    elif case == "other-run":
        extra, needle = ["--checkpoint", str(_other_checkpoint(tmp_path))], "another run's checkpoint"
    elif case == "strain-inf":
        extra, needle = ["--strain", "inf"], "--strain = inf"
    elif case == "kn-huge":
        extra, needle = ["--kn", "1e300"], "--kn = 1e+300"
    elif case == "kn-inf":
        extra, needle = ["--kn", "inf"], "--kn = inf"
    elif case == "output-is-dir":
        (tmp_path / "d.nc").mkdir()
        out, needle = tmp_path / "d.nc", "is a folder"
    elif case == "snapshot-png-nodir":
        extra, needle = ["--snapshot-png", str(tmp_path / "nodir" / "x.png")], "--snapshot-png = "
    elif case == "checkpoint-nodir":
        extra, needle = ["--checkpoint", str(tmp_path / "nodir" / "c.ckpt")], "--checkpoint = "
    before = folder_hash(tmp_path)
    code, _, err = run(B + extra + ["--output", str(out)], capsys)
    assert code == 2
    one_line(err, needle)
    assert folder_hash(tmp_path) == before


def test_a_stalled_run_stops_with_its_reason(monkeypatch):
    """A run whose pace cannot reach its strain within max_steps stops at the
    next pace check with StallError naming the strain per step, not after
    max_steps (days at the real cap)."""
    monkeypatch.setattr(engine, "STALL_CHECK_STEPS", 40)
    p = SimParams(delta=1, alpha=0.5, phi=0.4, stress=10, n_particles=60, strain=50.0, transient_strain=0,
                  max_steps=5000)
    sim = Simulation(p)
    with pytest.raises(StallError, match=r"stalled at strain .* strain per step .*max_steps = 5000"):
        sim.run()
    assert sim.s.step == 40  # stopped at the first check, long before the cap
    # a run at a pace that does reach its strain is left alone
    q = p.model_copy(update=dict(strain=0.05, max_steps=10_000))
    assert Simulation(q).run().status == "ok"


def test_a_run_creeping_above_the_jam_viscosity_ends_jammed(monkeypatch):
    """At a pace that cannot reach the strain, a run whose viscosity over the
    last steps is above jam_eta_r is jammed (with the reason), not failed: slow
    creep of a jammed packing, where the solvent-strain jam test would need a
    million more steps because overlap relaxation keeps the steps short."""
    monkeypatch.setattr(engine, "STALL_CHECK_STEPS", 40)
    p = SimParams(delta=1, alpha=0.5, phi=0.55, stress=10, n_particles=60, strain=50.0, transient_strain=0,
                  max_steps=5000, jam_eta_r=10.5,  # eta_r of this dense suspension is above 10.5
                  jam_strain_window=1e3)  # so that the solvent-strain jam test cannot fire first
    sim = Simulation(p)
    infos = []
    st = sim.run(progress=infos.append, progress_every=0.0)
    assert st.status == "jammed" and st.step == 40
    assert "creeping at eta_r" in sim.jam_reason and ">= jam_eta_r" in sim.jam_reason
    # the creep viscosity it was judged on is in the summary, the number of the reason
    creep = engine.summarize(p, st)["eta_r_creep"]
    assert 10.5 <= creep < math.inf and f"eta_r {creep:.3g} " in sim.jam_reason
    # its progress reports said so beforehand, by the check's own rule, once a
    # tenth of the window had passed, with the steps left to the check
    running = [i for i in infos if i["status"] == "running"]
    assert running and all(i["ends_at_pace_check"] == (i["steps"] >= 4) for i in running)
    assert all(i["steps_to_pace_check"] == 40 - i["steps"] for i in running)
    assert all(i["steps_to_pace_end"] == 40 - i["steps"] for i in running if i["ends_at_pace_check"])
    assert not infos[-1]["ends_at_pace_check"]  # the final report: the run has ended
    # a run that flows to its strain is never said to end at a check
    q = p.model_copy(update=dict(phi=0.4, strain=0.05, max_steps=10_000, jam_eta_r=1e5))
    infos = []
    assert Simulation(q).run(progress=infos.append, progress_every=0.0).status == "ok"
    assert infos and not any(i["ends_at_pace_check"] for i in infos)


def _checks_brute_force(step, strain, mark_step, mark_strain, r, target, max_steps, window):
    """Steps until a pace check ends a run that from ``step`` on gains ``r`` strain per
    step, found by stepping it through the next two checks as Simulation.run does."""
    for k in range(step, mark_step + 2 * window + 1):
        if k - mark_step >= window:  # the check, before the step from k
            gained = strain - mark_strain
            per_step = gained / (k - mark_step)
            need = (target - strain) / per_step if per_step > 0 else np.inf
            if k + need > max_steps:
                return k - step
            mark_step, mark_strain = k, strain
        strain += r
    return None


@settings(max_examples=300, deadline=None)
@given(window=st.integers(10, 400), seen=st.floats(0.0, 1.0), start_pace=st.floats(0.0, 1e-3),
       recent=st.floats(0.0, 1e-3), max_steps=st.integers(1_000, 200_000))
def test_the_pace_outlook_is_the_next_two_checks_stepped_through(window, seen, start_pace, recent, max_steps):
    """engine.pace_outlook, the progress reports' "ends at a pace check in N steps", gives
    what stepping the run on at its recent pace through the next two pace checks gives
    (brute force, the check's rule as Simulation.run applies it), whatever pace the run
    had since the last check."""
    mark_step = 1000
    step = mark_step + int(seen * window)
    strain = 0.3 + start_pace * (step - mark_step)
    want = _checks_brute_force(step, strain, mark_step, 0.3, recent, 6.0, max_steps, window)
    got = engine.pace_outlook(step, strain, mark_step, 0.3, recent, 6.0, max_steps, window)
    if want is None or got is None:
        assert want == got
    else:  # float round-off of the stepped strain may move a knife-edge case by one check
        assert got == want or abs(got - want) == window


def test_a_run_that_flowed_before_it_crept_is_said_to_end_at_the_check_after_next():
    """A run that flowed fast since the last check and creeps now passes the next check
    (its pace since the mark still reaches the strain), and at its creeping pace the
    check after that, whose window is all creep, ends it: the outlook says so, with the
    steps to that check, where the pace since the mark alone would say it runs on."""
    mark_step, window, max_steps, target = 0, 10_000, 50_000_000, 6.0
    step, strain = 5_000, 0.05  # 1e-5 per step so far: the next check passes
    creep = 1e-8                # now: 6 strain would take 6e8 steps
    assert step + engine.pace(step, strain, mark_step, 0.0, target)[1] < max_steps
    assert engine.pace_outlook(step, strain, mark_step, 0.0, creep, target, max_steps, window) == 15_000
    assert engine.pace_outlook(step, strain, mark_step, 0.0, 1e-5, target, max_steps, window) is None


def test_a_fault_during_the_run_is_one_line_exit_1_and_no_output(tmp_path, capsys, monkeypatch):
    def stall(self, *a, **k):
        raise StallError("stalled at strain 0.001: 1e-12 strain per step")

    monkeypatch.setattr(Simulation, "run", stall)
    out = tmp_path / "o.nc"
    code, _, err = run(B + ["--output", str(out)], capsys)
    assert code == 1
    one_line(err, "the run failed: StallError: stalled at strain 0.001")
    assert not out.exists()


def test_a_checkpoint_of_this_run_is_still_continued(tmp_path):
    """The refusals leave the real use alone: an interrupted run's own
    checkpoint is continued and removed at the end."""
    from susp_cli.jobrun import check_job_paths

    ck = tmp_path / "mine.ckpt"
    p, st = _checkpoint(ck, 10)
    state = check_job_paths(p, tmp_path / "o.nc", ck)
    assert state is not None and state.step == 3
    np.testing.assert_array_equal(state.pos, st.pos)


@pytest.mark.parametrize("argv", [
    ["predict", "fines", "--delta", "2", "--phi-init", "0.45", "--stress", "inf", "--output", "OUT"],
    B + ["--output", "OUT"],
])
def test_a_full_disk_is_one_line_exit_1_and_no_partial_file(tmp_path, capsys, monkeypatch, argv):
    """Writing the output fails with ENOSPC (the disk is full): one line, exit
    1, no traceback, and no output or temporary file left behind."""
    import errno

    import xarray as xr

    def full(self, path=None, *a, **k):
        # the atomic writer's temporary file: created, then the disk is full
        if path is not None:
            open(path, "wb").close()
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(xr.Dataset, "to_netcdf", full)
    out = tmp_path / "o.nc"
    code, _, err = run([str(out) if a == "OUT" else a for a in argv], capsys)
    assert code == 1
    one_line(err, "No space left on device")
    assert list(tmp_path.iterdir()) == []


def test_an_oversized_prediction_is_refused_before_computing(tmp_path, capsys):
    """--n-alpha x --phi-init x --stress beyond the cap: one line naming the options."""
    argv = ["predict", "fines", "--delta", "2", "--n-alpha", "100001"]
    for s in range(30):
        argv += ["--stress", str(1 + s)]
    code, _, err = run(argv + ["--output", str(tmp_path / "p.nc")], capsys)
    assert code == 2
    one_line(err, "--n-alpha x --phi-init x --stress = 100001 x 3 x 30")
    assert list(tmp_path.iterdir()) == []


def test_simulate_takes_every_parameter_a_spec_takes():
    """One source of truth: every SimParams field is an option of susp
    simulate (and so a key of the spec, tested in test_spec), with its default."""
    import inspect

    from susp_cli.commands.simulate import simulate

    sig = inspect.signature(simulate).parameters
    missing = sorted(set(SimParams.model_fields) - set(sig))
    assert not missing, missing
    for name, field in SimParams.model_fields.items():
        if name in ("delta", "alpha", "transient_strain"):
            # left out with --psd (the size distribution sets them), or (transient_strain) so that a
            # short run can name the default it collides with: None, showing the field's default
            import typing

            opt = typing.get_type_hints(simulate, include_extras=True)[name].__metadata__[0]
            assert sig[name].default is None and opt.show_default == f"{field.default:g}", name
        elif field.default is not None:
            assert sig[name].default == field.default, name


@pytest.mark.parametrize("extra, needle", [
    (["--contact-lever", "middle"], "--contact-lever = middle"),
    (["--lub-max-gap", "3"], "--lub-max-gap = 3"),
    (["--max-steps", "0"], "--max-steps = 0"),
    (["--integrator", "rk4"], "--integrator = rk4"),
])
def test_the_other_parameters_are_checked_by_their_range(tmp_path, capsys, extra, needle):
    code, _, err = run(B + extra + ["--output", str(tmp_path / "o.nc")], capsys)
    assert code == 2
    one_line(err, needle)
