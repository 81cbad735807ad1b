"""The compiled path's tables (vmsctl.kernels.layout) and its cache guard."""

from __future__ import annotations

import hashlib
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


def test_cache_stamp_is_the_hash_of_the_current_sources():
    here = Path(K.__file__).resolve().parent
    h = hashlib.sha1()
    for p in sorted(here.glob("*.py")):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    assert (here / "__pycache__" / "kernels.sources").read_text() == h.hexdigest()
