"""The XML writer the MJCF generators share: numbers as MJCF attribute text and the output."""

from __future__ import annotations

__all__ = ["fmt", "vec", "write_xml"]


def fmt(x: float) -> str:
    """A number as an MJCF attribute (6 significant digits)."""
    return f"{x:.6g}"


def vec(v) -> str:
    """A vector as an MJCF attribute: its numbers (:func:`fmt`) separated by spaces."""
    return " ".join(fmt(float(x)) for x in v)


def write_xml(xml: str, out: str) -> None:
    """A generator's output: to stdout for ``out == "-"``, else to the file ``out``."""
    if out == "-":
        print(xml, end="")
    else:
        with open(out, "w") as fh:
            fh.write(xml)
