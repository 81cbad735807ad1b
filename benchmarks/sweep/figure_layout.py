"""A figure's layout computed once and reused: the sweep's figures laid out ahead (issue 17).

Saving one of the sweep's figures (:mod:`benchmarks.sweep.aggregate`) costs three passes over its
~400 ticks besides the drawing itself: ``tight_layout`` (the text extents of every tick label),
then, in ``savefig(bbox_inches="tight")``, a draw without rendering and
``Figure.get_tightbbox`` (per format: the PNG's and the PDF's text extents differ). What those
passes compute, the subplot parameters and each format's crop box, depends on the data only
through each axes' view limits and scales (the data lines are clipped to their axes, so no
layout sees them) and on the texts: labels, titles, legend entries. :func:`plan` computes them
for one figure and keeps them with that figure's :func:`layout_key`; another figure whose key
is equal is laid out the same (:func:`apply`) and saved with the kept crop box
(:func:`save`), one drawing pass per file. The files are byte for byte those of
``tight_layout`` + ``savefig(bbox_inches="tight")`` (tested).

The sweep's aggregation worker plans the layout of each figure at the last job's start, with
that job's lines still empty (:func:`benchmarks.sweep.figures.draw_ahead`); at the end the figures
are built again with every line and laid out by the plan where their key is unchanged (the last
job stayed inside the others' view limits), else as before.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Layout", "layout_key", "plan", "apply", "save", "tight_layout", "DPI", "PARAMS"]

#: the resolution of the PNGs (``savefig(dpi=...)``)
DPI = 150
#: the subplot parameters ``tight_layout`` sets
PARAMS = ("left", "right", "bottom", "top", "wspace", "hspace")


@dataclass
class Layout:
    """A figure's layout: the :func:`layout_key` it holds for, its subplot parameters as
    ``tight_layout`` set them and the crop box (inches, padded) per file format."""

    key: tuple
    params: dict[str, float]
    bboxes: dict[str, Any] = field(default_factory=dict)


def layout_key(fig) -> tuple:
    """What a layout of this module's figures depends on that the data can change: the figure's
    size, and per axes its visibility, position, view limits, scales, labels and title, its
    tick labels where they are fixed (a bar chart's names), and the figure's texts (suptitle)
    and legend entries. Everything else (tick parameters, fonts, the legend's place) is the
    same code either way. Reading the view limits autoscales them, as the first draw would."""
    axes = []
    for ax in fig.axes:
        axes.append((ax.get_visible(), tuple(ax.get_position().bounds),
                     tuple(float(v) for v in ax.viewLim.bounds), ax.get_xscale(),
                     ax.get_yscale(), ax.get_xlabel(), ax.get_ylabel(), ax.get_title(),
                     _fixed_labels(ax.xaxis), _fixed_labels(ax.yaxis)))
    legends = tuple(tuple(t.get_text() for t in leg.get_texts()) for leg in fig.legends)
    texts = tuple(t.get_text() for t in fig.texts)
    suptitle = fig.get_suptitle() if hasattr(fig, "get_suptitle") else None
    return (tuple(float(v) for v in fig.get_size_inches()), float(fig.dpi), tuple(axes),
            legends, texts, suptitle)


def _fixed_labels(axis) -> tuple | None:
    from matplotlib.ticker import FixedFormatter

    fmt = axis.get_major_formatter()
    return tuple(str(s) for s in fmt.seq) if isinstance(fmt, FixedFormatter) else None


def tight_layout(fig, rect) -> None:
    """``fig.tight_layout`` as the figure's builder asks (``rect`` None: the default; a
    function: the rect it gives for ``fig``)."""
    if callable(rect):
        rect = rect(fig)
    if rect is None:
        fig.tight_layout()
    else:
        fig.tight_layout(rect=rect)


def plan(fig, rect: tuple | None, formats: tuple[str, ...]) -> Layout:
    """Lay ``fig`` out (``tight_layout``) and compute each format's crop box, as
    ``savefig(bbox_inches="tight")`` would: the key first (before the layout moves the axes)."""
    key = layout_key(fig)
    tight_layout(fig, rect)
    return Layout(key, {k: float(getattr(fig.subplotpars, k)) for k in PARAMS},
                  {fmt: crop_box(fig, fmt) for fmt in formats})


def apply(fig, layout: Layout | None) -> dict[str, Any] | None:
    """Lay ``fig`` out by ``layout`` if its key is ``fig``'s (returns the crop boxes), else
    None (the caller lays it out itself)."""
    if layout is None or layout.key != layout_key(fig):
        return None
    fig.subplots_adjust(**layout.params)
    return layout.bboxes


class _Captured(Exception):
    pass


def crop_box(fig, fmt: str):
    """The padded tight bbox (inches) that ``savefig(format=fmt, dpi=DPI,
    bbox_inches="tight")`` crops ``fig`` to: its own draw without rendering and its
    ``Figure.get_tightbbox`` call, stopped there (no drawing, no file)."""
    import matplotlib

    got = []
    real = fig.get_tightbbox

    def capture(*args, **kwargs):
        got.append(real(*args, **kwargs).frozen())  # inches at the save's dpi, now
        raise _Captured

    fig.get_tightbbox = capture
    try:
        fig.savefig(io.BytesIO(), format=fmt, dpi=DPI, bbox_inches="tight")
    except _Captured:
        pass
    finally:
        del fig.get_tightbbox
    pad = matplotlib.rcParams["savefig.pad_inches"]
    if not got or not isinstance(pad, int | float) or not math.isfinite(pad):
        raise RuntimeError(f"no crop box for {fmt}")
    return got[0].padded(pad, pad)


def save(fig, buf, fmt: str, bbox=None) -> None:
    """``fig.savefig`` into ``buf`` as the sweep saves its figures: ``bbox`` None: cropped by
    ``bbox_inches="tight"``; else by the given crop box (:func:`crop_box`), which skips the
    save's layout passes. A PDF is always drawn at 72 dpi (its ``dpi`` only sets the
    resolution of rasterized artists, which these figures have none of); the tight path leaves
    the figure at 72 dpi when it crops, so a given box is applied at 72 dpi too: the same
    floats, the same bytes."""
    if bbox is None:
        fig.savefig(buf, format=fmt, dpi=DPI, bbox_inches="tight")
    else:
        fig.savefig(buf, format=fmt, dpi=72 if fmt == "pdf" else DPI, bbox_inches=bbox)
