"""The recorded time series of a run: rows as the recorder makes them, CSV without pandas.

The closed loop (:mod:`vmsctl.sim.experiment`) appends one dict per recorded step. A job only needs
those rows as ``timeseries.csv.gz``, so :meth:`TimeSeries.to_csv` writes them directly, with
the bytes ``pandas.DataFrame(rows).to_csv(index=False)`` gives (held equal by
``tests/test_timeseries.py``): a float column as the shortest round-trip text (Python's
``repr``, the same text as numpy's ``ndarray.astype(str)`` that pandas writes for float64),
NaN as an empty field, an int column as ``str(int)``, a bool column as ``True``/``False``.
Rows of other shapes (keys differing between rows, mixed types in a column, names that would
need quoting) go through pandas itself, so the file is always what pandas would write.
:attr:`TimeSeries.frame` is the DataFrame, built (and pandas imported) only when asked for: a
job of ``benchmarks.run`` never imports pandas.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["TimeSeries"]

_NEEDS_QUOTES = (",", '"', "\n", "\r")


class TimeSeries:
    """The rows of one run (a list of dicts, one per recorded step), or the same as columns
    (:meth:`from_columns`: name -> list of Python scalars, one per row, in the rows' key
    order; the rows are built from them only when asked for)."""

    def __init__(self, rows: list[dict]):
        self._rows = rows
        self._cols: dict[str, list] | None = None
        self._frame = None

    @classmethod
    def from_columns(cls, columns: dict[str, list]) -> TimeSeries:
        """The series whose rows are ``{name: columns[name][i]}`` (all columns one length)."""
        self = cls([])
        self._rows = None
        self._cols = columns
        return self

    @property
    def rows(self) -> list[dict]:
        """One dict per recorded step."""
        if self._rows is None:
            keys = list(self._cols)
            self._rows = [dict(zip(keys, vals, strict=True))
                          for vals in zip(*self._cols.values(), strict=True)]
        return self._rows

    def __len__(self) -> int:
        if self._rows is None:
            return len(next(iter(self._cols.values()), []))
        return len(self._rows)

    @property
    def frame(self) -> pd.DataFrame:
        """``pandas.DataFrame(rows)`` (built once)."""
        if self._frame is None:
            import pandas as pd

            self._frame = (pd.DataFrame(self.rows) if self._rows is not None or not self._cols
                           else pd.DataFrame(self._cols))
        return self._frame

    def to_csv(self) -> str:
        """The CSV text ``self.frame.to_csv(index=False)`` gives, written without pandas
        where the rows are regular (see the module docstring)."""
        text = self._fast_csv()
        return self.frame.to_csv(index=False) if text is None else text

    def _fast_csv(self) -> str | None:
        """The CSV of regular rows (every row the same keys, one type per column), else None."""
        if self._rows is None:  # columns: regular by construction
            return self._csv_text(tuple(self._cols), list(self._cols.values()))
        rows = self.rows
        if not rows:
            return None
        keys = tuple(rows[0])
        for r in rows:
            if tuple(r) != keys:
                return None
        return self._csv_text(keys, [[r[k] for r in rows] for k in keys])

    @staticmethod
    def _csv_text(keys: tuple, columns: list[list]) -> str | None:
        if not columns or not columns[0] \
                or any(any(c in str(k) for c in _NEEDS_QUOTES) for k in keys) \
                or not all(map(_regular_column, columns)):
            return None
        # every field is its value's repr: a float's shortest round-trip text (the same as
        # numpy's ``ndarray.astype(str)``, which pandas writes for float64), ``str`` of an int,
        # True/False; written row by row (about half the time of column by column)
        lines = [",".join(map(repr, row)) for row in zip(*columns, strict=True)]
        # NaN is an empty field ("nan" is no other value's repr); a lone column's empty field
        # pandas writes as '""': that case goes through pandas
        if any("nan" in line for line in lines):
            if len(columns) == 1:
                return None
            lines = [",".join("" if f == "nan" else f for f in line.split(","))
                     if "nan" in line else line for line in lines]
        return ",".join(str(k) for k in keys) + "\n" + "\n".join(lines) + "\n"


def _regular_column(values: list) -> bool:
    """A column pandas writes as the fast writer does: all Python floats, all ints or all
    bools (not mixed types, None, numpy scalars)."""
    kinds = {type(v) for v in values}
    return len(kinds) == 1 and next(iter(kinds)) in (float, int, bool)
