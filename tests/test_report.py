"""report.html (issue 29, item 1): written at a sweep's end, rewritten by benchmarks.sweep.report,
self-contained, and loaded by a real browser (Debian's chromium, headless) without a script
error, with every image decoded and the sweep's rows in its table.

The browser tests skip, saying why, where no chromium is installed (``.ci/run`` installs it
where apt-get and root are available). The page's own check (:mod:`benchmarks.sweep.report_html`)
writes the decoded images and script errors into ``<body>``'s attributes; a page broken on
purpose shows that check failing, and chromium's console log is read as a second witness.
"""

from __future__ import annotations

import io
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from cli_env import pythonwarnings

ROOT = Path(__file__).resolve().parent.parent
TINY = ["scenario=short", "scenario.duration=0.3", "scenario.transient=0.1", "quiet=true"]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="no chromium on PATH (Debian: apt-get install chromium; .ci/run "
    "installs it where apt-get and root are available)")


def _py(args, timeout=300):
    env = dict(os.environ, PYTHONWARNINGS=pythonwarnings(), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """A real short experiment=table2 sweep (4 laws, 0.3 s each) with its figures."""
    tmp = tmp_path_factory.mktemp("report")
    out = tmp / "t2"
    r = _py(["-m", "benchmarks.run", "-m", "experiment=table2", *TINY,
             f"hydra.sweep.dir={out}", f"results.dir={tmp / 'results'}"], timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert f"wrote {out}/report.html" in r.stdout
    return out


def _tbody_rows(text: str, table_id: str) -> list[list[str]]:
    """The text of each cell of ``<table id=table_id>``'s body (the browser's DOM or the file)."""
    m = re.search(rf'<table[^>]*id="{re.escape(table_id)}".*?<tbody>(.*?)</tbody>', text, re.S)
    assert m, f"no table {table_id}"
    return [[re.sub(r"<[^>]+>", "", c) for c in re.findall(r"<td[^>]*>(.*?)</td>", row, re.S)]
            for row in re.findall(r"<tr[^>]*>(.*?)</tr>", m.group(1), re.S)]


def test_the_sweep_writes_a_self_contained_report(sweep):
    html = (sweep / "report.html").read_text()
    table = pd.read_csv(sweep / "table2.csv")
    rows = _tbody_rows(html, "t-table2-csv")
    # 4 laws; the paper's rows stand only beside runs of the paper's scenario (not scenario=short)
    assert len(rows) == len(table) == 4
    assert "paper" not in set(table["source"])
    assert [r[1] for r in rows] == list(table["controller"])
    # nothing from the network: no external src/href, no script or style files
    assert not re.findall(r'(?:src|href)="(?:https?:)?//', html)
    assert "<script src" not in html and "<link" not in html
    pngs = sorted(p.name for p in sweep.glob("*.png"))
    assert {"fig1.png", "fig2.png", "energy.png"} <= set(pngs)
    assert html.count('src="data:image/png;base64,') == len(pngs)
    jobs = _tbody_rows(html, "t-jobs")
    assert [r[0] for r in jobs] == ["0", "1", "2", "3"] and {r[2] for r in jobs} == {"ok"}
    assert 'href="0/metrics.json"' in html and 'href="fig1.pdf"' in html
    # provenance: the commit of every job and the command that makes the sweep again
    commit = json.loads((sweep / "0" / "metrics.json").read_text())["provenance"]["git"]
    if commit:
        assert commit["commit"] in html
    assert ("python -m benchmarks.run -m experiment=table2 scenario=short "
            "scenario.duration=0.3 scenario.transient=0.1 quiet=true results.dir=") in html
    assert f"hydra.sweep.dir={sweep}" in html and "hydra.mode=" not in html


def test_benchmarks_report_rewrites_it_and_rejects_foreign_dirs(sweep, tmp_path):
    before = (sweep / "report.html").read_text()
    (sweep / "report.html").unlink()
    r = _py(["-m", "benchmarks.report", str(sweep)])
    assert r.returncode == 0 and r.stdout.strip() == f"wrote {sweep}/report.html", r.stderr
    assert _tbody_rows((sweep / "report.html").read_text(), "t-table2-csv") == \
        _tbody_rows(before, "t-table2-csv")
    (tmp_path / "notes.txt").write_text("not a sweep")
    for bad in (tmp_path / "nope", tmp_path):
        r = _py(["-m", "benchmarks.report", str(bad)])
        assert r.returncode == 2 and r.stdout == "", r.stderr
        assert r.stderr.count("\n") == 1 and r.stderr.startswith(f"vmsctl: error: DIR={bad} ")


def _chromium(url: str, profile: Path, *extra: str, timeout: int = 120):
    args = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
            "--no-first-run", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0",
            "--virtual-time-budget=5000", *extra, url]
    return subprocess.run(args, capture_output=True, text=True, timeout=timeout)


def _body(dom: str) -> dict[str, str]:
    m = re.search(r"<body([^>]*)>", dom)
    assert m, dom[:500]
    return dict(re.findall(r'(data-[\w-]+)="([^"]*)"', m.group(1)))


def _gif() -> bytes:
    from PIL import Image

    frames = [Image.new("RGB", (32, 24), c) for c in ((200, 40, 40), (40, 200, 40))]
    buf = io.BytesIO()
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], duration=100)
    return buf.getvalue()


_CLICK = """<script>window.addEventListener('load', function () {
  var t = document.getElementById('t-table2-csv');
  var hs = Array.prototype.slice.call(t.tHead.rows[0].cells);
  var i = hs.findIndex(function (h) { return h.textContent === 'pos_mean_cm'; });
  hs[i].click();
  var v = Array.prototype.map.call(t.tBodies[0].rows, function (r) {
    return r.cells[i].getAttribute('data-v') || r.cells[i].textContent; });
  document.body.setAttribute('data-sorted', v.join(' '));
});</script></body>"""


@needs_chromium
def test_chromium_renders_the_report(sweep, tmp_path):
    """A copy of the sweep with claims, statistics and a rendered (GIF) video beside it."""
    d = tmp_path / "copy"
    shutil.copytree(sweep, d)
    if not (d / "claims.csv").exists():
        (d / "claims.csv").write_text("id,statement,plant,numbers,holds,cause\n"
                                      "smc_beats_csma,SMC <= CSMA,aiauv,0.2 <= 0.3,yes,\n")
    (d / "stats.csv").write_text("law,metric,n,mean,median,ci_low,ci_high\n"
                                 "smc,pos_mean_cm,5,0.10,0.09,0.05,0.15\n"
                                 "csma,pos_mean_cm,5,0.30,0.28,0.20,0.40\n")
    (d / "pairwise.csv").write_text("law_a,law_b,metric,statistic,p,p_holm,effect\n"
                                    "smc,csma,pos_mean_cm,0.0,0.0625,0.0625,-1.0\n")
    (d / "video.gif").write_bytes(_gif())
    assert _py(["-m", "benchmarks.report", str(d)]).returncode == 0
    html = (d / "report.html").read_text()
    assert 'src="video.gif"' in html and "<svg" in html and 'id="t-claims"' in html
    (d / "check.html").write_text(html.replace("</body>", _CLICK))
    r = _chromium((d / "check.html").as_uri(), tmp_path / "profile", "--dump-dom")
    assert r.returncode == 0, r.stderr[-2000:]
    body = _body(r.stdout)
    n_img = html.count("<img ")
    assert n_img == len(list(sweep.glob("*.png"))) + 1
    assert body["data-images-ok"] == str(n_img) and body["data-images-failed"] == "", body
    assert body["data-script-errors"] == "0" and "Uncaught" not in r.stderr
    assert len(_tbody_rows(r.stdout, "t-table2-csv")) == 4
    assert len(_tbody_rows(r.stdout, "t-pairwise")) == 1
    values = [float(v) for v in body["data-sorted"].split()]
    assert len(values) == 4 and values == sorted(values)  # the header click sorted the rows


@needs_chromium
def test_chromium_check_sees_a_broken_page(sweep, tmp_path):
    """The same check fails for a page with a script error and an image that does not decode."""
    html = (sweep / "report.html").read_text()
    broken = html.replace("</body>", '<img alt="broken.png" src="data:image/png;base64,AAAA">'
                          "<script>noSuchFunction();</script></body>")
    page = tmp_path / "broken.html"
    page.write_text(broken)
    r = _chromium(page.as_uri(), tmp_path / "profile", "--dump-dom")
    body = _body(r.stdout)
    assert body["data-script-errors"] == "1" and body["data-images-failed"] == "broken.png"
    assert "noSuchFunction" in r.stderr  # chromium's console log says so too


def test_a_robustness_study_shows_its_grid_margins_and_heatmap(tmp_path):
    """A 2 x 2 grid of experiment=robustness for one law (4 short runs)."""
    out = tmp_path / "rob"
    r = _py(["-m", "benchmarks.run", "-m", "experiment=robustness", "controller=csma",
             "model_error.inertia_scale=1.0,1.4", "disturbance.value=0.0,1.0", *TINY,
             f"hydra.sweep.dir={out}"], timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    html = (out / "report.html").read_text()
    assert "<title>vmsctl: Robustness study rob</title>" in html
    assert len(_tbody_rows(html, "t-robustness-csv")) == len(pd.read_csv(out / "robustness.csv"))
    assert len(_tbody_rows(html, "t-margins-csv")) == 1
    assert 'alt="heatmap.png"' in html and 'href="heatmap.pdf"' in html
    assert len(_tbody_rows(html, "t-jobs")) == 4
