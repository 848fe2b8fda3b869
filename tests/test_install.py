"""The install (pyproject.toml): what the default install, the extras and
the wheel give a user.

* A solver backend or the dask cluster path whose optional package is
  missing stops with one line naming the option, the extra and the package
  to install (exit 2, nothing written); "auto" falls back with a warning
  naming it.
* The wheel carries the cost model (``susp_cli/data/cost_model.json``), and
  an installed package reads it from there, not from the repository's
  ``benchmarks/``; the shipped file is the fit of the engine benchmark.
"""

from __future__ import annotations

import ast
import importlib.util
import json
import re
import shutil
import subprocess
import sys
import warnings
import zipfile
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import run
from susp_cli.sim import solver as S
from susp_cli.sweep.cost import fit_cost_model, load_cost_model, placeholder_model

REPO = Path(__file__).resolve().parents[1]


def block(monkeypatch, *modules: str) -> None:
    """Make ``import m`` raise ImportError, as if the package were not installed."""
    for m in modules:
        monkeypatch.setitem(sys.modules, m, None)


def _canon(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _imports(path: Path) -> list[tuple[str, bool]]:
    """(top-level module, imported when the module is) of every absolute import
    in ``path``; imports inside functions run only when those are called."""
    out = []

    def visit(node, at_import: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Import):
                out.extend((a.name.split(".")[0], at_import) for a in child.names)
            elif isinstance(child, ast.ImportFrom) and child.level == 0 and child.module:
                out.append((child.module.split(".")[0], at_import))
            visit(child, at_import and not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)))

    visit(ast.parse(path.read_text()), True)
    return out


def test_every_package_susp_imports_is_a_dependency_or_lazily_imported_from_an_extra():
    """The default install must import what the code imports (click went
    missing when dask, which brought it, became an extra); a package of an
    extra is imported only inside the function that needs it."""
    tomllib = pytest.importorskip("tomllib")
    from packaging.requirements import Requirement

    def with_theirs(reqs: list[str]) -> set[str]:
        """The distributions of ``reqs`` and those they require (as installed here), one level."""
        out = set()
        for r in map(Requirement, reqs):
            if r.marker is not None and not r.marker.evaluate({"extra": ""}):
                continue
            out.add(_canon(r.name))
            try:
                theirs = [Requirement(q) for q in metadata.requires(r.name) or []]
            except metadata.PackageNotFoundError:
                continue
            wanted = [{"extra": e} for e in r.extras] + [{"extra": ""}]
            out |= {_canon(q.name) for q in theirs if q.marker is None or any(map(q.marker.evaluate, wanted))}
        return out

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    brought = with_theirs(project["dependencies"])
    extras = {k: with_theirs(v) for k, v in project["optional-dependencies"].items()}
    dist_of = metadata.packages_distributions()
    checked = set()
    for path in sorted((REPO / "susp_cli").rglob("*.py")):
        for module, at_import in _imports(path):
            if module in sys.stdlib_module_names or module == "susp_cli":
                continue
            dist = _canon(dist_of.get(module, [module])[0])
            checked.add(dist)
            if dist in brought:
                continue
            optional = [k for k, v in extras.items() if dist in v and k != "test"]
            where = path.relative_to(REPO)
            assert optional, f"{where} imports {module} ({dist}): neither a dependency nor in an extra"
            assert not at_import, f"{where} imports {module} of the {optional[0]} extra at import time"
    assert {"numpy", "click", "distributed", "cvxopt"} <= checked


@pytest.mark.parametrize("backend", sorted(S.BACKEND_PACKAGES))
def test_a_named_backend_whose_package_is_missing_says_what_to_install(monkeypatch, backend):
    package, extra = S.BACKEND_PACKAGES[backend]
    block(monkeypatch, package)
    with pytest.raises(S.BackendUnavailable) as exc:
        S.SPDSolver(backend)
    how = f"pip install '.[{extra}]'" if extra else f"pip install {package}"
    assert f"needs {package}" in str(exc.value) and how in str(exc.value)
    assert isinstance(exc.value, ImportError)  # callers catching ImportError keep working
    why = S.unavailable_reason(backend)
    assert why is not None and f"needs {package}" in why and how in why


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
    assert len(lines) == 1 and "--solver = cholmod" in lines[0] and "'.[solvers]'" in lines[0], err
    assert "pip install cvxopt" in lines[0]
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
    assert "'.[cluster]'" in lines[0] and "pip install 'dask[distributed]'" in lines[0]
    assert not out.exists()


def test_the_shipped_cost_model_is_the_fit_of_the_engine_benchmark():
    """One source: susp_cli/data/cost_model.json is what benchmarks/cost_model.py
    makes of benchmarks/results/engine.csv (rerun it after the benchmark)."""
    shipped = load_cost_model()
    fitted = fit_cost_model(REPO / "benchmarks" / "results" / "engine.csv")
    assert shipped != placeholder_model() and shipped.source.startswith("susp_cli/data/cost_model.json")
    assert shipped.n == fitted.n and shipped.disp_max == fitted.disp_max
    assert shipped.s_per_strain == pytest.approx(fitted.s_per_strain, rel=1e-12)
    assert shipped.exponent == pytest.approx(fitted.exponent, rel=1e-12)


def test_the_refit_script_writes_a_model_that_loads(tmp_path):
    csv = tmp_path / "engine.csv"
    csv.write_text("n_particles,solver,s_per_strain,disp_max\n"
                   + "".join(f"{n},pardiso32,{2e-2 * n ** 1.3},0.002\n" for n in (100, 400, 1600)))
    out = tmp_path / "model.json"
    script = REPO / "benchmarks" / "cost_model.py"
    # no job files: the state factor's fit over the shipped ones is test_cost_model's (30 s here)
    r = subprocess.run([sys.executable, str(script), "--csv", str(csv), "--out", str(out),
                        "--jobs", str(tmp_path / "none" / "*.nc")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    m = load_cost_model(out)
    assert m.exponent == pytest.approx(1.3, rel=1e-9) and m.disp_max == 1e-3
    # rows at disp_max 2e-3 take half the steps of the model's 1e-3
    assert m.seconds_per_strain(800) == pytest.approx(2 * 2e-2 * 800 ** 1.3, rel=1e-9)
    bad = tmp_path / "empty.csv"
    bad.write_text("n_particles,s_per_strain\n")
    r = subprocess.run([sys.executable, str(script), "--csv", str(bad), "--out", str(tmp_path / "x.json")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--csv" in r.stderr and not (tmp_path / "x.json").exists()
    # a file that is not a cost model is refused: the placeholder, not a wrong model
    assert load_cost_model(csv.with_suffix(".json")) == placeholder_model()
    (tmp_path / "other.json").write_text('{"n": [1], "s_per_strain": [1]}')
    assert load_cost_model(tmp_path / "other.json") == placeholder_model()


def test_the_wheel_carries_the_cost_model_and_the_installed_package_reads_it(tmp_path):
    """Build the wheel from the project's files, unpack it as an installed
    package away from the repository, and load the cost model there."""
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, src / name)
    shutil.copytree(REPO / "susp_cli", src / "susp_cli", ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    wheels = tmp_path / "wheels"
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(src)]
    if importlib.util.find_spec("setuptools") and importlib.util.find_spec("wheel"):
        cmd.insert(4, "--no-build-isolation")  # with the build tools here (else pip fetches them, as install does)
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    (wheel,) = wheels.glob("susp-*.whl")
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as z:
        assert "susp_cli/data/cost_model.json" in z.namelist()
        z.extractall(site)
    code = ("import json, susp_cli; from susp_cli.sweep.cost import load_cost_model; m = load_cost_model(); "
            "print(json.dumps([susp_cli.__file__, m.source, m.n, m.s_per_strain, m.exponent]))")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    r = subprocess.run([sys.executable, "-c", code], cwd=elsewhere, capture_output=True, text=True,
                       env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stderr
    path, source, n, s, exponent = json.loads(r.stdout)
    assert Path(path).is_relative_to(site)
    shipped = load_cost_model()
    assert source.startswith("susp_cli/data/cost_model.json")
    assert tuple(n) == shipped.n and s == pytest.approx(shipped.s_per_strain) and exponent == pytest.approx(
        shipped.exponent)
