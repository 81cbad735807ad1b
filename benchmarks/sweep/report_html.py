"""The HTML of ``report.html`` (:mod:`benchmarks.sweep.report`): plain strings and ``html.escape``.

One self-contained page: its style and its small vanilla JavaScript are inline (no CDN, no
network), figures are embedded as ``data:`` URIs (PNG or SVG, base64), intervals are drawn as
inline SVG, and only the job files and a rendered video are linked, by paths relative to the
report (so the sweep dir can be moved or zipped whole). The script sorts a table by a column
(click its header: numbers numerically, text alphabetically, again to reverse) and checks the
page after loading: it writes the number of decoded images and any script error into the
footer (``#page-check``, ``data-images-ok`` / ``data-images-failed`` / ``data-script-errors``
on ``<body>``), which the browser test reads.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Iterable, Sequence
from pathlib import Path

__all__ = ["page", "table", "figure", "video", "intervals_svg", "definition_list", "esc",
           "number_text", "link", "STYLE", "SCRIPT"]

#: the error trap, first in <head> so it sees every later script's errors
_TRAP = """window.vmsctlErrors = [];
window.addEventListener('error', function (e) {
  if (!(e instanceof ErrorEvent)) { return; }  // an image that fails: counted by the check
  window.vmsctlErrors.push(String(e.message || e.type) + (e.filename ? ' (' + e.filename + ':' +
    e.lineno + ')' : ''));
}, true);"""

SCRIPT = r"""(function () {
  'use strict';
  function key(cell) {
    var v = cell.getAttribute('data-v');
    if (v === null) { v = cell.textContent.trim(); }
    var x = parseFloat(v);
    return (v !== '' && isFinite(x) && /^[-+0-9.eE]+$/.test(v)) ? [0, x] : [1, v.toLowerCase()];
  }
  function compare(a, b) {
    if (a[0] !== b[0]) { return a[0] - b[0]; }
    return a[1] < b[1] ? -1 : (a[1] > b[1] ? 1 : 0);
  }
  function sortBy(th) {
    var table = th.closest('table');
    var col = Array.prototype.indexOf.call(th.parentNode.children, th);
    var down = th.getAttribute('aria-sort') === 'ascending';
    Array.prototype.forEach.call(th.parentNode.children, function (h) {
      h.removeAttribute('aria-sort');
    });
    th.setAttribute('aria-sort', down ? 'descending' : 'ascending');
    var body = table.tBodies[0];
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (r, s) {
      var c = compare(key(r.cells[col]), key(s.cells[col]));
      return down ? -c : c;
    });
    rows.forEach(function (r) { body.appendChild(r); });
  }
  document.querySelectorAll('table.sortable th').forEach(function (th) {
    th.addEventListener('click', function () { sortBy(th); });
    th.title = 'sort by this column';
  });
  function check() {
    var imgs = Array.prototype.slice.call(document.images);
    var bad = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); });
    var b = document.body;
    b.setAttribute('data-images-ok', String(imgs.length - bad.length));
    b.setAttribute('data-images-failed', bad.map(function (i) { return i.alt; }).join('; '));
    b.setAttribute('data-script-errors', String(window.vmsctlErrors.length));
    var out = document.getElementById('page-check');
    if (out) {
      out.textContent = 'page check: ' + (imgs.length - bad.length) + ' of ' + imgs.length +
        ' images decoded' + (bad.length ? ' (not: ' + b.getAttribute('data-images-failed') +
        ')' : '') + '; script errors: ' + (window.vmsctlErrors.length ?
        window.vmsctlErrors.join(' | ') : 'none') + '.';
    }
  }
  if (document.readyState === 'complete') { check(); } else {
    window.addEventListener('load', check);
  }
})();"""

STYLE = """:root { --fg: #1d232b; --mute: #5b6672; --line: #d5dbe1; --bg2: #f3f5f7;
  --ok: #1f7a3d; --bad: #b3261e; --warn: #8a5a00; }
* { box-sizing: border-box; }
body { font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: var(--fg);
  margin: 0 auto; max-width: 1280px; padding: 18px 24px 40px; }
h1 { font-size: 22px; margin: 0 0 4px; } h2 { font-size: 17px; margin: 28px 0 8px;
  border-bottom: 1px solid var(--line); padding-bottom: 3px; }
h3 { font-size: 14px; margin: 16px 0 6px; }
.sub { color: var(--mute); margin: 0 0 10px; }
nav a { margin-right: 12px; }
a { color: #0b5cad; }
.scroll { overflow-x: auto; max-height: 620px; overflow-y: auto; border: 1px solid var(--line); }
table { border-collapse: collapse; font-size: 12.5px; font-variant-numeric: tabular-nums; }
th, td { padding: 3px 7px; border-bottom: 1px solid var(--line); white-space: nowrap;
  text-align: left; }
td.n { text-align: right; }
table.wrap td { white-space: normal; max-width: 460px; vertical-align: top; }
thead th { position: sticky; top: 0; background: var(--bg2); cursor: pointer; }
th[aria-sort=ascending]::after { content: " \\25B2"; } th[aria-sort=descending]::after {
  content: " \\25BC"; }
tr.paper td { color: var(--mute); font-style: italic; }
.st-ok, .yes { color: var(--ok); } .st-diverged, .st-failed, .st-missing, .no { color: var(--bad);
  font-weight: 600; }
.figs { display: flex; flex-wrap: wrap; gap: 14px; align-items: flex-start; }
figure { margin: 0; border: 1px solid var(--line); padding: 6px; background: #fff; }
figure img, figure video { max-width: 580px; width: 100%; height: auto; display: block; }
figcaption { color: var(--mute); font-size: 12px; margin-top: 4px; }
pre, code { font: 12px/1.4 ui-monospace, SFMono-Regular, Menlo, Consolas, monospace; }
pre { background: var(--bg2); padding: 8px 10px; overflow-x: auto; white-space: pre-wrap; }
dl { display: grid; grid-template-columns: max-content 1fr; gap: 3px 14px; margin: 0; }
dt { color: var(--mute); } dd { margin: 0; overflow-wrap: anywhere; }
ul.warn li { color: var(--warn); }
footer { margin-top: 30px; color: var(--mute); font-size: 12px; }
svg text { font: 11px system-ui, sans-serif; fill: var(--fg); }"""


def esc(x: object) -> str:
    return html.escape(str(x), quote=True)


def number_text(text: str) -> tuple[str, bool]:
    """A CSV cell as shown: a float with more than 4 significant digits rounded to 4 (the exact
    value stays in ``data-v`` for sorting); ``(shown, is a number)``."""
    t = text.strip()
    try:
        x = float(t)
    except ValueError:
        return text, False
    if t.lower() in ("nan", "inf", "-inf", "infinity", "-infinity") or not math.isfinite(x):
        return t, True
    if t.lstrip("+-").isdigit():
        return t, True
    return format(x, ".4g"), True


def link(href: str, text: str | None = None) -> str:
    return f'<a href="{esc(href)}">{esc(text if text is not None else href)}</a>'


def table(header: Sequence[str], rows: Iterable[Sequence[object]], tid: str,
          raw_columns: Sequence[str] = (), row_class=None, wrap: bool = False) -> str:
    """A sortable table; cells are escaped text except in ``raw_columns`` (already HTML, e.g.
    links). ``row_class(row)``: a CSS class per row (e.g. the paper's rows); ``wrap``: long
    text wraps (claims) instead of scrolling."""
    cls = "sortable wrap" if wrap else "sortable"
    out = [f'<div class="scroll"><table class="{cls}" id="{esc(tid)}"><thead><tr>']
    out += [f"<th>{esc(h)}</th>" for h in header]
    out.append("</tr></thead><tbody>")
    raw = {header.index(c) for c in raw_columns if c in header}
    for row in rows:
        cls = row_class(row) if row_class else ""
        out.append(f'<tr class="{esc(cls)}">' if cls else "<tr>")
        for i, cell in enumerate(row):
            if i in raw:
                out.append(f"<td>{cell}</td>")
                continue
            text = "" if cell is None else str(cell)
            shown, num = number_text(text)
            col = header[i] if i < len(header) else ""
            css = ' class="n"' if num else (f' class="st-{esc(text)}"' if col == "status" else "")
            dv = f' data-v="{esc(text)}"' if num and shown != text else ""
            out.append(f"<td{css}{dv}>{esc(shown)}</td>")
        out.append("</tr>")
    out.append("</tbody></table></div>")
    return "".join(out)


_MIME = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg", ".jpeg": "image/jpeg",
         ".gif": "image/gif", ".webp": "image/webp"}


def figure(path: Path, caption: str, extra_links: Sequence[tuple[str, str]] = ()) -> str:
    """``path`` embedded as a ``data:`` URI, with its caption and links (e.g. the PDF)."""
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    mime = _MIME.get(Path(path).suffix.lower(), "application/octet-stream")
    links = "".join(f" &middot; {link(h, t)}" for h, t in extra_links)
    return (f'<figure><img alt="{esc(Path(path).name)}" src="data:{mime};base64,{data}">'
            f"<figcaption>{esc(caption)}{links}</figcaption></figure>")


def video(href: str, caption: str) -> str:
    """A rendered video beside the report, linked relatively (mp4: a player; gif/webp: an
    image)."""
    if href.lower().endswith(".mp4"):
        body = (f'<video controls preload="metadata" src="{esc(href)}"></video>')
    else:
        body = f'<img alt="{esc(href)}" src="{esc(href)}">'
    return f"<figure>{body}<figcaption>{esc(caption)} &middot; {link(href)}</figcaption></figure>"


def _finite(x: object) -> float | None:
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def intervals_svg(title: str, rows: Sequence[dict], width: int = 460) -> str:
    """One metric's intervals (``stats.csv`` rows: law, mean, median, ci_low, ci_high, n) as an
    inline SVG: per law a bar from ci_low to ci_high, a dot at the mean, a tick at the median;
    a shared linear axis from the smallest low to the largest high."""
    vals = [v for r in rows for v in (_finite(r.get(k)) for k in ("ci_low", "ci_high", "mean"))
            if v is not None]
    if not vals:
        return ""
    lo, hi = min(vals), max(vals)
    if hi == lo:
        lo, hi = lo - 1.0, hi + 1.0
    left, right, step = 110, width - 20, 20
    height = 34 + step * len(rows)

    def x(v: float) -> float:
        return left + (v - lo) / (hi - lo) * (right - left)

    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
             f'role="img" aria-label="{esc(title)}"><text x="4" y="13">{esc(title)}</text>']
    for i, r in enumerate(rows):
        y = 30 + i * step
        parts.append(f'<text x="4" y="{y + 4}">{esc(r.get("law", ""))} (n={esc(r.get("n", ""))})'
                     "</text>")
        a, b = _finite(r.get("ci_low")), _finite(r.get("ci_high"))
        if a is not None and b is not None:
            parts.append(f'<line x1="{x(a):.1f}" x2="{x(b):.1f}" y1="{y}" y2="{y}" '
                         'stroke="#0b5cad" stroke-width="3"/>')
        m, med = _finite(r.get("mean")), _finite(r.get("median"))
        if med is not None:
            parts.append(f'<line x1="{x(med):.1f}" x2="{x(med):.1f}" y1="{y - 6}" '
                         f'y2="{y + 6}" stroke="#1d232b"/>')
        if m is not None:
            parts.append(f'<circle cx="{x(m):.1f}" cy="{y}" r="4" fill="#b3261e"/>')
    yb = height - 6
    parts.append(f'<text x="{left}" y="{yb}">{esc(format(lo, ".4g"))}</text>'
                 f'<text x="{right}" y="{yb}" text-anchor="end">{esc(format(hi, ".4g"))}</text>'
                 "</svg>")
    return "".join(parts)


def definition_list(items: Iterable[tuple[str, str]], raw: bool = False) -> str:
    """``<dl>`` of (term, value); values escaped unless ``raw``."""
    body = "".join(f"<dt>{esc(k)}</dt><dd>{v if raw else esc(v)}</dd>" for k, v in items)
    return f"<dl>{body}</dl>"


def page(title: str, subtitle: str, sections: Sequence[tuple[str, str, str]],
         footer: str) -> str:
    """The whole document: ``sections`` are (anchor, heading, HTML body)."""
    nav = " ".join(f'<a href="#{esc(a)}">{esc(h)}</a>' for a, h, _ in sections)
    body = "".join(f'<section id="{esc(a)}"><h2>{esc(h)}</h2>{b}</section>'
                   for a, h, b in sections)
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>{esc(title)}</title><script>{_TRAP}</script><style>{STYLE}</style></head>"
            f"<body><header><h1>{esc(title)}</h1><p class=\"sub\">{subtitle}</p>"
            f"<nav>{nav}</nav></header>{body}<footer>{footer}"
            "<p id=\"page-check\">page check: not run (JavaScript off)</p></footer>"
            f"<script>{SCRIPT}</script></body></html>\n")
