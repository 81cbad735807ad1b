"""The example notebook examples/compare_laws.ipynb runs top to bottom (nbclient, a real
ipykernel), with 0.5 s runs (VMSCTL_EXAMPLE_SHORT=1), and draws its figures; its jupytext
script examples/compare_laws.py holds the same code."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

ROOT = Path(__file__).resolve().parent.parent
NB = ROOT / "examples" / "compare_laws.ipynb"


def test_compare_laws_notebook_runs(monkeypatch):
    monkeypatch.setenv("VMSCTL_EXAMPLE_SHORT", "1")
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's inline backend
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    nb = nbformat.read(NB, as_version=4)
    assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code")  # committed clean
    client = nbclient.NotebookClient(nb, timeout=240, kernel_name="python3",
                                     resources={"metadata": {"path": str(ROOT)}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 2  # the error over time and the bar charts
    tables = [o for o in outputs if "text/html" in o.get("data", {})]
    assert tables and "pos_mean_cm" in tables[0]["data"]["text/html"]


def test_notebook_and_its_jupytext_script_agree():
    jupytext = pytest.importorskip("jupytext")
    script = jupytext.read(ROOT / "examples" / "compare_laws.py")
    nb = nbformat.read(NB, as_version=4)
    assert ([c.source for c in script.cells if c.cell_type == "code"]
            == [c.source for c in nb.cells if c.cell_type == "code"])
