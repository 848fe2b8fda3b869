"""The install (pyproject.toml): what the default install, the extras and
the wheel give a user.

* A solver backend or the dask cluster path whose optional package is
  missing stops with one line naming the option and the extra to install
  (exit 2, nothing written); "auto" falls back with a warning naming it.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import run
from susp_cli.sim import solver as S

REPO = Path(__file__).resolve().parents[1]


def block(monkeypatch, *modules: str) -> None:
    """Make ``import m`` raise ImportError, as if the package were not installed."""
    for m in modules:
        monkeypatch.setitem(sys.modules, m, None)


@pytest.mark.parametrize("backend", sorted(S.BACKEND_PACKAGES))
def test_a_named_backend_whose_package_is_missing_says_what_to_install(monkeypatch, backend):
    package, how = S.BACKEND_PACKAGES[backend]
    block(monkeypatch, package)
    with pytest.raises(S.BackendUnavailable) as exc:
        S.SPDSolver(backend)
    assert package in str(exc.value) and how in str(exc.value)
    assert isinstance(exc.value, ImportError)  # callers catching ImportError keep working
    why = S.unavailable_reason(backend)
    assert why is not None and package in why and how in why


def test_the_scipy_backends_need_nothing_extra():
    for backend in ("superlu", "cg"):
        assert S.unavailable_reason(backend) is None


def test_auto_without_mkl_falls_back_and_warns_once_naming_the_package(monkeypatch):
    block(monkeypatch, "pypardiso")
    monkeypatch.setattr(S, "_WARNED", set())
    with pytest.warns(RuntimeWarning, match=r"pardiso32.*pypardiso.*pip install pypardiso") as rec:
        s = S.SPDSolver("auto")
    assert s.name not in ("pardiso32", "pardiso") and s.name in S.AUTO_ORDER
    assert s.name in str(rec[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        S.SPDSolver("auto")  # once per process
    # and it solves
    A = np.diag(np.arange(1.0, 7.0))
    s.set_pattern(np.arange(7), np.arange(6), 6)
    s.factorize(np.diag(A).copy())
    assert np.allclose(s.solve(np.ones(6)), 1.0 / np.arange(1.0, 7.0))


def test_the_default_install_is_on_the_fastest_backend_without_a_warning():
    if S.unavailable_reason(S.DEFAULT_BACKEND) is not None:
        pytest.skip("MKL PARDISO is not installed here (no x86-64 wheel)")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert S.SPDSolver("auto").name == S.DEFAULT_BACKEND == "pardiso32"


def test_simulate_with_a_solver_that_is_not_installed_exits_2_naming_the_extra(monkeypatch, tmp_path, capsys):
    block(monkeypatch, "cvxopt")
    out = tmp_path / "job.nc"
    code, _, err = run(["simulate", "--delta", "2", "--alpha", "0.5", "--phi", "0.3", "--stress", "1",
                        "--n-particles", "30", "--strain", "0.1", "--transient-strain", "0.05",
                        "--solver", "cholmod", "--output", str(out)], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--solver = cholmod" in lines[0] and "susp[solvers]" in lines[0], err
    assert list(tmp_path.iterdir()) == []


SPEC = """\
name: nodask
system: {n_particles: 30}
grid: {delta: [2], alpha: [0.5], phi: [0.3], stress: [1], realizations: 1}
run: {strain: 0.1, transient_strain: 0.05}
"""


@pytest.mark.parametrize("where", ["--scheduler", "execution.scheduler"])
def test_a_cluster_run_without_dask_exits_2_naming_the_extra(monkeypatch, tmp_path, capsys, where):
    block(monkeypatch, "distributed", "dask")
    spec = tmp_path / "s.yaml"
    address = "tcp://127.0.0.1:8786"
    spec.write_text(SPEC + (f"execution: {{scheduler: '{address}'}}\n" if where != "--scheduler" else ""))
    out = tmp_path / "out"
    argv = ["run", str(spec), "--output", str(out)] + (["--scheduler", address] if where == "--scheduler" else [])
    code, _, err = run(argv, capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].count(f"{where} = {address}") == 1, err
    assert "susp[cluster]" in lines[0]
    assert not out.exists()
