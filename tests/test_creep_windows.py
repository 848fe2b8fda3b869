"""benchmarks/creep_windows.py: steps a checkpoint and prints its creep per window,
writing nothing; with --as-run through the engine's driver (k_n steered), with
the jam tests off."""

from __future__ import annotations

import hashlib
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

from susp_cli.jobrun import save_checkpoint
from susp_cli.sim.engine import Simulation
from susp_cli.sim.params import SimParams

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "benchmarks" / "creep_windows.py"


def _checkpoint(tmp_path, **overrides) -> tuple[Path, SimParams]:
    """A checkpoint after 30 steps of a small dense run (and its parameters)."""
    kw = dict(delta=1.4, alpha=0.5, phi=0.55, stress=50.0, n_particles=60, seed=3, strain=2.0,
              transient_strain=1.0, output_interval=0.002)
    p = SimParams(**{**kw, **overrides})
    sim = Simulation(p)
    for _ in range(30):
        sim.step()
    path = tmp_path / "job.ckpt"
    save_checkpoint(path, p, sim.s)
    return path, p


def _lines(path: Path, *args) -> list[str]:
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    r = subprocess.run([sys.executable, str(SCRIPT), str(path), *args], capture_output=True, text=True,
                       cwd=REPO, timeout=600)
    assert r.returncode == 0, r.stderr
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before  # writes nothing
    return r.stdout.splitlines()


def test_plain_windows_step_at_fixed_stiffness_and_as_run_steers_it(tmp_path):
    path, _ = _checkpoint(tmp_path)
    plain = _lines(path, "3", "40")
    assert len(plain) == 4 and "(as run)" not in plain[0]
    kns = {re.search(r"k_n ([0-9.e+]+),", line).group(1) for line in plain[1:]}
    assert kns == {"5e+03"}  # 100 x stress, never steered: no samples close
    steps = [int(re.match(r"step (\d+):", line).group(1)) for line in plain[1:]]
    assert steps == [70, 110, 150]  # from the checkpoint's step 30, windows of 40
    gained = [float(re.search(r"\(\+([0-9.e+-]+)\)", line).group(1)) for line in plain[1:]]
    assert all(g > 0 for g in gained)
    # as run: the driver's samples steer k_n from KN_STEER_AFTER_STEPS steps on; here its
    # strain clock (a quarter of the transient, 0.25) is far off, and 50,000 steps too,
    # so k_n stays, and the windows equal the plain ones bit for bit
    as_run = _lines(path, "3", "40", "--as-run")
    assert "(as run)" in as_run[0]
    strip = [re.sub(r", \d+ s$", "", line) for line in plain[1:]]
    assert [re.sub(r", \d+ s$", "", line) for line in as_run[1:]] == strip


def test_as_run_steers_the_stiffness_and_is_not_ended_by_the_jam_tests(tmp_path):
    """Past a quarter of its (short) transient, 0.02 of 0.08, the driver steers k_n at every
    sample, and with jam_eta_r at 10.5 the solvent-strain jam test would end
    this dense run within its first windows: --as-run goes on through all of
    them, k_n changing; the plain windows keep it."""
    from susp_cli.jobrun import load_checkpoint

    path, p = _checkpoint(tmp_path, transient_strain=0.08, jam_eta_r=10.5)
    assert Simulation(p, state=load_checkpoint(path, p)).run().status == "jammed"  # what the run itself does
    as_run = _lines(path, "3", "40", "--as-run")
    plain = _lines(path, "3", "40")
    kn = lambda lines: [float(re.search(r"k_n ([0-9.e+]+)", x).group(1)) for x in lines]  # noqa: E731
    assert len(as_run) == 4 and kn(as_run)[0] == 5e3 and kn(as_run)[-1] != 5e3  # steered
    assert set(kn(plain)) == {5e3}
