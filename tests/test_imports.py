"""The package's import graph: no module imports itself through others.

Imports inside functions count too (a lazy import still ties the two modules
together; lubrication.py and assembly.py once imported each other that way).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import susp_cli

ROOT = Path(susp_cli.__file__).resolve().parent


def _modules() -> dict[str, Path]:
    out = {}
    for f in ROOT.rglob("*.py"):
        parts = ("susp_cli",) + f.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def import_graph() -> dict[str, set[str]]:
    """module -> the susp_cli modules it imports (top level or inside functions)."""
    mods = _modules()
    graph = {}
    for name, path in mods.items():
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                deps.add(node.module)
                deps.update(f"{node.module}.{a.name}" for a in node.names)
            elif isinstance(node, ast.Import):
                deps.update(a.name for a in node.names)
        graph[name] = {d for d in deps if d in mods and d != name}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of nodes (first == last), or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: finished
    path: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        path.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                return path[path.index(w):] + [w]
            if w not in state:
                found = visit(w)
                if found:
                    return found
        state[v] = 2
        path.pop()
        return None

    for v in sorted(graph):
        if v not in state:
            found = visit(v)
            if found:
                return found
    return None


def test_find_cycle_finds_a_planted_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_the_graph_sees_lazy_imports():
    graph = import_graph()
    # engine.py imports assembly at the top; assembly.py imports neighbors inside a function
    assert "susp_cli.sim.assembly" in graph["susp_cli.sim.engine"]
    assert "susp_cli.sim.neighbors" in graph["susp_cli.sim.assembly"]


def test_no_import_cycles_in_the_package():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_pair_kernels_do_not_import_the_assembly():
    assert "susp_cli.sim.assembly" not in import_graph()["susp_cli.sim.lubrication"]


def test_the_cli_starts_without_the_heavy_libraries():
    """Every ``susp`` command, ``--help`` and each bad-input error pay for
    ``import susp_cli.cli``: it must not load xarray (and through it pandas),
    numba or scipy, ~1.5 s of the 2.4 s it took when ``susp show`` imported
    the read side at the top.  Each command imports them when it runs."""
    import subprocess
    import sys

    heavy = ("xarray", "pandas", "numba", "scipy", "netCDF4", "dask", "matplotlib")
    code = ("import sys, susp_cli.cli; "
            f"print(','.join(m for m in {heavy!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "", f"import susp_cli.cli loads {out.stdout.strip()}"


@pytest.mark.parametrize("argv", [
    ["simulate", "--delta", "2", "--alpha", "1.5", "--phi", "0.5", "--stress", "1"],
    ["predict", "flow-curve", "--alpha", "2", "--phi", "0.5"],
], ids=["simulate", "predict"])
def test_a_bad_option_is_refused_before_the_engine_or_xarray_load(argv):
    """Bad input is refused at once: the one-line error and exit 2 come before
    numba (the engine) or xarray (the datasets) is imported."""
    import subprocess
    import sys

    code = ("import sys\n"
            "from susp_cli.cli import main\n"
            "try:\n    main(sys.argv[1:])\n"
            "except SystemExit as e:\n"
            "    print(e.code, ','.join(m for m in ('xarray', 'numba', 'netCDF4') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, timeout=120)
    assert out.stderr.strip().startswith("Error: --alpha"), out.stderr
    assert out.stdout.split() == ["2"], f"exit code and modules loaded: {out.stdout!r}"
