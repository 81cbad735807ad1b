"""The layers of docs/design.md as tests: import-linter's contracts of pyproject.toml hold
(``lint-imports``), a back import breaks them (shown in a temporary copy of the project), no
module-level import circle remains, and no module imports another module's underscore names.
Static analysis only (nothing is imported): seconds."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parent.parent
LINT = shutil.which("lint-imports") or str(Path(sys.executable).with_name("lint-imports"))
PACKAGES = ("vmsctl", "benchmarks")
#: underscore names still imported across modules, inside the compiled kernels (the kernels'
#: own re-layout, issue 25 item 4, takes their signatures apart): no other may be added
KERNEL_PRIVATE_IMPORTS = {("vmsctl.kernels", "vmsctl.kernels.jacobians", "_model_terms"),
                          ("vmsctl.kernels.callback", "vmsctl.kernels.tasks", "_stack"),
                          *(("vmsctl.kernels", "vmsctl.kernels.callback", n)
                            for n in ("_cb_disturbance", "_cb_full_m", "_i2p", "_p2i"))}


def _lint(root: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(root))
    return subprocess.run([LINT, "--no-cache"], cwd=root, env=env, capture_output=True,
                          text=True, timeout=300)


def _copy_project(dest: Path) -> Path:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc")
    for pkg in PACKAGES:
        shutil.copytree(ROOT / pkg, dest / pkg, ignore=ignore)
    shutil.copy(ROOT / "pyproject.toml", dest / "pyproject.toml")
    return dest


def test_lint_imports_keeps_every_contract():
    r = _lint(ROOT)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert "0 broken" in r.stdout
    for name in ("benchmarks -> vmsctl.jobs -> vmsctl.sim", "vmsctl never imports benchmarks"):
        assert name in r.stdout.replace("\n", " ").replace("| ", "|"), r.stdout[-2000:]


@pytest.mark.parametrize("module, line, broken", [
    # the control layer importing the simulation above it
    ("vmsctl/control/tasks.py", "from vmsctl.sim import loop",
     "vmsctl.control.tasks -> vmsctl.sim.loop"),
    # the compiled kernels importing a Python law class (the circle issue 25 removed)
    ("vmsctl/kernels/laws.py", "from vmsctl.control.laws.table1 import CSMALaw",
     "vmsctl.kernels.laws -> vmsctl.control.laws.table1"),
    # the library importing the harness
    ("vmsctl/plants/plant.py", "import benchmarks.run", "vmsctl.plants.plant -> benchmarks.run"),
])
def test_a_back_import_breaks_the_contracts(tmp_path, module, line, broken):
    root = _copy_project(tmp_path)
    assert _lint(root).returncode == 0  # the copy as committed keeps them
    path = root / module
    path.write_text(path.read_text() + f"\n{line}  # noqa: E402,F401\n")
    r = _lint(root)
    assert r.returncode != 0, r.stdout[-3000:]
    assert "BROKEN" in r.stdout and broken in r.stdout, r.stdout[-3000:]


def _cycles(graph) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in sorted(graph.modules):
        if root in index:
            continue
        work = [(root, iter(sorted(graph.find_modules_directly_imported_by(root))))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph.find_modules_directly_imported_by(w)))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    x = stack.pop()
                    on.discard(x)
                    comp.append(x)
                    if x == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


def test_no_import_circle():
    """Every import counts (also those inside functions and under TYPE_CHECKING)."""
    sys.path.insert(0, str(ROOT))
    try:
        graph = grimp.build_graph(*PACKAGES, cache_dir=None)
    finally:
        sys.path.remove(str(ROOT))
    assert _cycles(graph) == []


def test_the_cycle_finder_finds_a_circle():
    graph = grimp.ImportGraph()
    for a, b in (("p.a", "p.b"), ("p.b", "p.c"), ("p.c", "p.a"), ("p.c", "p.d")):
        graph.add_import(importer=a, imported=b)
    assert _cycles(graph) == [["p.a", "p.b", "p.c"]]


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _private_imports() -> set[tuple[str, str, str]]:
    """(importer, module, name) for each ``from <project module> import _name``."""
    found = set()
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            me = _module_name(path)
            base = me if path.name == "__init__.py" else me.rpartition(".")[0]
            for node in ast.walk(ast.parse(path.read_text())):
                if not isinstance(node, ast.ImportFrom):
                    continue
                mod = node.module or ""
                if node.level:
                    up = base.split(".")[: len(base.split(".")) - (node.level - 1)]
                    mod = ".".join([*up, mod] if mod else up)
                if mod.split(".")[0] not in PACKAGES:
                    continue
                for a in node.names:
                    if a.name.startswith("_") and not a.name.startswith("__"):
                        found.add((me, mod, a.name))
    return found


def test_no_module_imports_another_modules_underscore_names():
    assert _private_imports() <= KERNEL_PRIVATE_IMPORTS, sorted(
        _private_imports() - KERNEL_PRIVATE_IMPORTS)
