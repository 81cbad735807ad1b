"""The documentation: nothing in the repository points outside it, the README stays short and
its links resolve, and the mkdocs site builds in strict mode (docs/index.md, mkdocs.yml).

``mkdocs build --strict`` fails on a broken link or anchor and, through mkdocs.yml's
``validation`` block, on a page left out of the nav (mkdocs reports those only as INFO by
default); the negative control below shows that with the same block on a two-page site.
The build tests skip where mkdocs-material is not installed (``pip install -e ".[docs]"``;
``.ci/run`` installs it and builds the site itself as well).
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]

# Built from pieces so that this file does not match itself.
OUTSIDE = [
    re.compile(re.escape(".." + "/shared")),  # the session's shared folder beside the checkout
    re.compile(r"(?<![\w.~-])/" + "work/"),  # an absolute path on the machine it was written on
]
#: Documents that exist only outside the repository: a mention of one points outside.
OUTSIDE_DOCS = ["SPEC" + ".md", "PLANTS" + ".md", "BASELINES" + ".md", "DESIGN" + ".md"]
#: Provenance records: they say on which machine and path a committed gate baseline was made
#: (the interpreter and the command line), which is a fact about its making, not a pointer for
#: a reader. Only these may hold such paths.
PROVENANCE = re.compile(r"^benchmarks/baselines/[\w.-]+\.meta\.json$")

HAS_MKDOCS = all(importlib.util.find_spec(m) is not None for m in ("mkdocs", "material"))
NEEDS_MKDOCS = pytest.mark.skipif(
    not HAS_MKDOCS, reason='mkdocs-material not installed (pip install -e ".[docs]")')


def tracked_files() -> list[str]:
    """The repository's tracked files (git ls-files), or skip where this is no git checkout."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout: no list of tracked files")
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True)
    return [p for p in out.stdout.decode().split("\0") if p]


def outside_pointers(text: str) -> list[str]:
    """Every substring of ``text`` that points to a file outside the repository."""
    hits = [m.group(0) for pat in OUTSIDE for m in pat.finditer(text)]
    return hits + [name for name in OUTSIDE_DOCS if name in text]


def test_the_outside_pointer_check_finds_what_it_should():
    assert outside_pointers("see " + ".." + "/shared/BASE" + "LINES.md") == [
        ".." + "/shared", "BASE" + "LINES.md"]
    assert outside_pointers("python at /" + "work/wt/x/.venv") == ["/" + "work/"]
    ok = "tune.dir=/shared/studies/x, a /network/work/ dir, docs/design.md"
    assert outside_pointers(ok) == []


def test_no_tracked_file_points_outside_the_repository():
    files = tracked_files()
    names = {Path(p).name for p in files}
    assert not names & set(OUTSIDE_DOCS), "a document named as outside is tracked now: update"
    found = []
    for rel in files:
        path = ROOT / rel
        if not path.is_file() or PROVENANCE.match(rel):
            continue
        data = path.read_bytes()
        if b"\0" in data[:8192]:
            continue  # binary (images, archives)
        for hit in outside_pointers(data.decode("utf-8", errors="replace")):
            found.append(f"{rel}: {hit}")
    assert found == [], "\n".join(found)


def test_readme_is_short_and_its_links_resolve():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 300
    links = re.findall(r"\]\(([^)\s]+)\)", text)
    local = [link.split("#")[0] for link in links if "://" not in link and link.split("#")[0]]
    assert "docs/index.md" in local  # the README links the docs site's pages
    missing = [link for link in local if not (ROOT / link).exists()]
    assert missing == []


def nav_pages(node) -> list[str]:
    """The page paths of an mkdocs nav (strings, {title: page} and {title: [children]})."""
    if isinstance(node, str):
        return [node]
    if isinstance(node, dict):
        return [p for v in node.values() for p in nav_pages(v)]
    return [p for item in node for p in nav_pages(item)]


def test_every_docs_page_is_in_the_nav():
    """mkdocs would say so too (validation), but this needs no mkdocs and names the file."""
    conf = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    nav = set(nav_pages(conf["nav"]))
    pages = sorted(p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs").rglob("*.md"))
    assert [p for p in pages if p not in nav] == []
    assert sorted(p for p in nav if not (ROOT / "docs" / p).is_file()) == []
    assert all(conf["validation"][k] == "warn" for k in
               ("omitted_files", "not_found", "absolute_links", "unrecognized_links", "anchors"))


def mkdocs_build(config: Path, site: Path, cwd: Path) -> subprocess.CompletedProcess:
    """``mkdocs build --strict``; never with ``-q``, which hides the warnings strict counts."""
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict",
                           "-f", str(config), "-d", str(site)],
                          cwd=cwd, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})


@NEEDS_MKDOCS
def test_mkdocs_strict_fails_on_an_orphan_page_with_our_validation(tmp_path):
    conf = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "index.md").write_text("# Home\n")
    (tmp_path / "docs" / "orphan.md").write_text("# Not in the nav\n")
    small = {"site_name": "t", "nav": ["index.md"], "validation": conf["validation"]}
    (tmp_path / "mkdocs.yml").write_text(yaml.safe_dump(small))
    res = mkdocs_build(tmp_path / "mkdocs.yml", tmp_path / "site", tmp_path)
    assert res.returncode != 0 and "orphan.md" in res.stdout + res.stderr
    del small["validation"]  # mkdocs' default: only INFO, strict passes (why the block exists)
    (tmp_path / "mkdocs.yml").write_text(yaml.safe_dump(small))
    assert mkdocs_build(tmp_path / "mkdocs.yml", tmp_path / "site", tmp_path).returncode == 0


@NEEDS_MKDOCS
def test_mkdocs_build_strict(tmp_path):
    res = mkdocs_build(ROOT / "mkdocs.yml", tmp_path / "site", ROOT)
    assert res.returncode == 0, res.stdout + res.stderr
    assert (tmp_path / "site" / "baselines" / "index.html").read_text().count("phi1(s)") >= 1
    assert "Third wave" in (tmp_path / "site" / "changelog" / "index.html").read_text()


def test_ci_builds_the_site_strictly():
    """.ci/run builds the site with --strict and without -q (which would hide the warnings)."""
    lines = [ln for ln in (ROOT / ".ci" / "run").read_text().splitlines()
             if "mkdocs build" in ln and not ln.lstrip().startswith("#")]
    assert len(lines) == 1 and "--strict" in lines[0]
    assert not re.search(r"\s(-q|--quiet)\b", lines[0])
