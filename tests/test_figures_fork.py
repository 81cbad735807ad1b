"""benchmarks.sweep.figures._save_figs: the PDFs drawn in a forked child, the PNGs here; the files
equal those written one by one (issue 17: figure cost at a sweep's end)."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import benchmarks.sweep.figures as bfig  # noqa: E402


def _figs():
    out = []
    for k in range(2):
        fig, ax = plt.subplots(figsize=(3, 2))
        ax.semilogy([0, 1, 2], [1e-3 * (k + 1), 1e-2, 1e-1], label=f"job {k}")
        ax.set_title(f"figure {k}")
        out.append(fig)
    return out


def _write(tmp, figs, tag):
    saves = [(f, tmp / f"{tag}{i}.{ext}", None) for i, f in enumerate(figs)
             for ext in ("png", "pdf")]
    bfig._save_figs(saves)
    return saves


def test_forked_pdfs_and_pngs_equal_serial_saves(tmp_path, monkeypatch):
    forks, real_fork = [], os.fork

    def counting_fork():
        forks.append(1)
        return real_fork()

    monkeypatch.setattr(os, "fork", counting_fork)
    figs = _figs()
    forked = _write(tmp_path, figs, "fork")
    assert forks == [1]  # the PDFs were drawn in a child
    for _, path, _ in forked:
        assert path.stat().st_size > 500, path
        assert path.read_bytes()[:4] == (b"%PDF" if path.suffix == ".pdf" else b"\x89PNG")
    monkeypatch.delattr(os, "fork")  # no fork: every file written here
    serial = _write(tmp_path, figs, "serial")
    for (_, a, _), (_, b, _) in zip(forked, serial, strict=True):
        if a.suffix == ".png":
            assert a.read_bytes() == b.read_bytes()
        else:  # a PDF differs only in its creation date
            assert abs(a.stat().st_size - b.stat().st_size) < 64
    for f in figs:
        plt.close(f)


def test_a_failed_fork_writes_every_file_here(tmp_path, monkeypatch):
    def no_fork():
        raise OSError("no more processes")

    monkeypatch.setattr(os, "fork", no_fork)
    figs = _figs()
    for _, path, _ in _write(tmp_path, figs, "x"):
        assert path.stat().st_size > 500
    for f in figs:
        plt.close(f)
