"""The compiled path's tables (vmsctl.kernels.layout) and its cache guard."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vmsctl import kernels as K


def test_every_buffer_name_once_and_the_records_lead_the_context():
    for table in (K.OUT, K.WORK, K.CONTEXT):
        names = [row[0] for row in table]
        assert len(names) == len(set(names))
    fields = K.Params._fields + K.Tables._fields + K.State._fields
    assert tuple(n for n, _, _ in K.CONTEXT[:len(fields)]) == fields
    assert [n for n, _, _ in K.CONTEXT].index("wlay") < [n for n, _, _ in K.CONTEXT].index("M")


def test_layout_offsets_are_contiguous_and_match_fused_layout():
    dims = dict(nv=14, m=20, nu=15, r=5, nmax=6, nb=18, ns=9)
    for table in (K.OUT, K.WORK):
        lay, size = K.layout(table, **dims)
        ends = lay[:, 0] + lay[:, 1] * np.maximum(lay[:, 2], 1)
        np.testing.assert_array_equal(lay[1:, 0], ends[:-1])
        assert ends[-1] == size
    fl = K.fused_layout(14, 20, 15)
    lay, size = K.layout(K.OUT, **dims)
    assert fl["size"][0] == size
    assert fl["B"] == (int(lay[K.O.B, 0]), 14 * 15)
    assert fl["J"] == (int(lay[K.O.J, 0]), 20 * 14)


def test_context_checks_dtype_and_rank():
    arrays = {n: np.zeros((2, 2) if nd == 2 else 2, dtype=dt) for n, dt, nd in K.CONTEXT}
    ctx = K.context(arrays, head=(7, 8), upto="ip")
    assert ctx.tolist()[:2] == [7, 8] and ctx[3] == 2 and ctx[4] == 0
    arrays["fsc"] = np.zeros(2, dtype=np.int64)
    with pytest.raises(TypeError, match="fsc is int64"):
        K.context(arrays, upto="fsc")


def _import_kernels(root: Path) -> None:
    """Import vmsctl.kernels from the copy under ``root`` in a fresh interpreter (its cache
    guard runs at import)."""
    code = ("import vmsctl.kernels as K, pathlib, sys; "
            f"assert pathlib.Path(K.__file__).is_relative_to({str(root)!r}), K.__file__")
    env = dict(os.environ, PYTHONPATH=str(root))
    p = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]


def test_an_edit_of_one_kernel_file_drops_its_callers_cache(tmp_path):
    # numba re-validates a cached function against its own file only: fused_evaluate
    # (kernels/fused.py) calls the linear algebra of kernels/linalg.py, so an edit of linalg.py
    # must drop fused.py's cache too (vmsctl.kernels' guard, one hash over the package's
    # sources). On a copy of the package: an import with unchanged sources keeps the cache,
    # an import after the edit drops the caller's entries and records the new sources.
    src = Path(K.__file__).resolve().parent.parent
    shutil.copytree(src, tmp_path / "vmsctl", copy_function=shutil.copy2)
    cache = tmp_path / "vmsctl" / "kernels" / "__pycache__"
    cache.mkdir(exist_ok=True)
    # the caller's entries as numba names them (real ones where this checkout compiled them)
    (cache / "fused.fused_evaluate-1.py311.nbi").write_bytes(b"index")
    (cache / "fused.fused_evaluate-1.py311.1.nbc").write_bytes(b"object code")
    _import_kernels(tmp_path)
    callers = sorted(cache.glob("fused.*.nb[ic]"))
    assert len(callers) >= 2  # unchanged sources: the cache is kept
    stamp = (cache / "kernels.sources").read_text()
    linalg = tmp_path / "vmsctl" / "kernels" / "linalg.py"
    linalg.write_text(linalg.read_text() + "\n# an edited kernel file\n")
    _import_kernels(tmp_path)
    assert not any(f.exists() for f in callers)
    assert sorted(cache.glob("*.nb[ic]")) == []
    assert (cache / "kernels.sources").read_text() != stamp
