"""The shape of the code (issue 25, item 4), checked on the AST of vmsctl/ and benchmarks/:

- no function longer than :data:`MAX_LINES` lines, unless its docstring says why its one
  stage cannot split (a paragraph starting with :data:`NOT_SPLIT`, followed by the reason);
- no numba-compiled function (``@jit``, ``@njit``, ``@numba.njit(...)``, ``@numba.cfunc(...)``,
  or ``numba.njit(...)(f)``) with more than :data:`MAX_COMPILED_PARAMS` parameters: the
  compiled path passes records (``vmsctl.kernels.layout``: ``Params``, ``Tables``, ``State``,
  ``Buffers``, the workspace).

:data:`ALLOWED_LONG` and :data:`ALLOWED_WIDE` list the exceptions allowed (each with why);
anything else found fails, with its place and size.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FOLDERS = ("vmsctl", "benchmarks")
MAX_LINES = 100
MAX_COMPILED_PARAMS = 8
#: the docstring marker of a function that is one stage and stays long
NOT_SPLIT = "Not split:"
#: functions over MAX_LINES allowed without the marker ("path:qualname" -> why)
ALLOWED_LONG: dict[str, str] = {}
#: compiled functions over MAX_COMPILED_PARAMS allowed ("path:qualname" -> why)
ALLOWED_WIDE: dict[str, str] = {}

_JIT_NAMES = {"jit", "njit", "cfunc", "generated_jit"}


def _is_numba_decorator(node: ast.expr) -> bool:
    """``jit``, ``njit``, ``numba.njit``, and those called (``numba.njit(cache=True)``)."""
    if isinstance(node, ast.Call):
        node = node.func
    if isinstance(node, ast.Name):
        return node.id in _JIT_NAMES
    if isinstance(node, ast.Attribute):
        return node.attr in _JIT_NAMES and isinstance(node.value, ast.Name) \
            and node.value.id == "numba"
    return False


def _wrapped_by_call(tree: ast.AST) -> set[str]:
    """Names of functions compiled as ``numba.njit(...)(f)`` / ``jit(f)`` in a module."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and _is_numba_decorator(node.func) and node.args \
                and isinstance(node.args[0], ast.Name):
            names.add(node.args[0].id)
    return names


def _functions(tree: ast.AST):
    """(qualname, node) of every function in a module, nested ones included."""
    out = []

    def visit(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                q = f"{prefix}{child.name}"
                out.append((q, child))
                visit(child, q + ".")
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")
            else:
                visit(child, prefix)

    visit(tree, "")
    return out


def _n_params(fn: ast.FunctionDef) -> int:
    a = fn.args
    return (len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs) + (a.vararg is not None)
            + (a.kwarg is not None))


def _has_reason(fn: ast.FunctionDef) -> bool:
    doc = ast.get_docstring(fn) or ""
    for para in doc.split("\n\n"):
        para = para.strip()
        if para.startswith(NOT_SPLIT) and len(para) > len(NOT_SPLIT) + 20:
            return True
    return False


def scan(root: Path = ROOT, folders=FOLDERS) -> tuple[dict, dict, dict]:
    """(long functions without the marker, long ones with it, wide compiled ones):
    ``"path:qualname" -> lines / parameters``."""
    long, reasoned, wide = {}, {}, {}
    for folder in folders:
        for path in sorted((root / folder).rglob("*.py")):
            rel = path.relative_to(root).as_posix()
            tree = ast.parse(path.read_text(encoding="utf-8"), filename=rel)
            by_call = _wrapped_by_call(tree)
            for q, fn in _functions(tree):
                key = f"{rel}:{q}"
                n = fn.end_lineno - fn.lineno + 1
                if n > MAX_LINES:
                    (reasoned if _has_reason(fn) else long)[key] = n
                compiled = any(_is_numba_decorator(d) for d in fn.decorator_list) \
                    or fn.name in by_call
                if compiled and _n_params(fn) > MAX_COMPILED_PARAMS:
                    wide[key] = _n_params(fn)
    return long, reasoned, wide


def test_no_long_function_without_a_reason():
    long, reasoned, _ = scan()
    bad = {k: n for k, n in long.items() if k not in ALLOWED_LONG}
    assert not bad, (f"functions over {MAX_LINES} lines (split them, or say why one stage "
                     f"cannot split in a docstring paragraph '{NOT_SPLIT} ...'): {bad}")
    stale = sorted(k for k in ALLOWED_LONG if k not in long)
    assert not stale, f"ALLOWED_LONG lists functions that are short now (remove them): {stale}"
    print(f"long functions with a '{NOT_SPLIT}' reason: {reasoned}")


def test_no_wide_compiled_function():
    _, _, wide = scan()
    bad = {k: n for k, n in wide.items() if k not in ALLOWED_WIDE}
    assert not bad, (f"compiled functions with more than {MAX_COMPILED_PARAMS} parameters "
                     f"(pass the records of vmsctl.kernels.layout): {bad}")
    stale = sorted(k for k in ALLOWED_WIDE if k not in wide)
    assert not stale, f"ALLOWED_WIDE lists functions that are narrow now (remove them): {stale}"


def test_the_checker_finds_what_it_should(tmp_path):
    """A long function, a reasoned one and a wide compiled one in a temporary package."""
    pkg = tmp_path / "vmsctl"
    pkg.mkdir()
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_LINES))
    reason = f'    """One stage.\n\n    {NOT_SPLIT} the loop carries its state across.\n    """'
    (pkg / "m.py").write_text(
        "import numba\nfrom x import jit\n\n"
        f"def long_one():\n{body}\n\n"
        f"def reasoned():\n{reason}\n{body}\n\n"
        "@jit\ndef wide(a, b, c, d, e, f, g, h, i):\n    return a\n\n"
        "@numba.njit(cache=True)\ndef narrow(a, b, c, d, e, f, g, h):\n    return a\n\n"
        "def plain(a, b, c, d, e, f, g, h, i):\n    return a\n\n"
        "def _k(a, b, c, d, e, f, g, h, i, j):\n    return a\n\n"
        "k = numba.njit(cache=True)(_k)\n")
    long, reasoned, wide = scan(tmp_path, ("vmsctl",))
    assert long == {"vmsctl/m.py:long_one": MAX_LINES + 1}
    assert reasoned == {"vmsctl/m.py:reasoned": MAX_LINES + 5}
    assert wide == {"vmsctl/m.py:wide": 9, "vmsctl/m.py:_k": 10}
