"""The recorded time series of a run: rows as the recorder makes them, CSV without pandas.

The closed loop (:mod:`vmsctl.simulate`) appends one dict per recorded step. A job only needs
those rows as ``timeseries.csv.gz``, so :meth:`TimeSeries.to_csv` writes them directly, with
the bytes ``pandas.DataFrame(rows).to_csv(index=False)`` gives (held equal by
``tests/test_timeseries.py``): a float column as numpy's shortest round-trip text
(``ndarray.astype(str)``, what pandas does for float64), NaN as an empty field, an int column
as ``str(int)``, a bool column as ``True``/``False``. Rows of other shapes (keys differing
between rows, mixed types in a column, names that would need quoting) go through pandas
itself, so the file is always what pandas would write. :attr:`TimeSeries.frame` is the
DataFrame, built (and pandas imported) only when asked for: a job of ``benchmarks.run`` never
imports pandas.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["TimeSeries"]

_NEEDS_QUOTES = (",", '"', "\n", "\r")


class TimeSeries:
    """The rows of one run (a list of dicts, one per recorded step)."""

    def __init__(self, rows: list[dict]):
        self.rows = rows
        self._frame = None

    def __len__(self) -> int:
        return len(self.rows)

    @property
    def frame(self) -> pd.DataFrame:
        """``pandas.DataFrame(rows)`` (built once)."""
        if self._frame is None:
            import pandas as pd

            self._frame = pd.DataFrame(self.rows)
        return self._frame

    def to_csv(self) -> str:
        """The CSV text ``self.frame.to_csv(index=False)`` gives, written without pandas
        where the rows are regular (see the module docstring)."""
        text = self._fast_csv()
        return self.frame.to_csv(index=False) if text is None else text

    def _fast_csv(self) -> str | None:
        """The CSV of regular rows (every row the same keys, one type per column), else None."""
        rows = self.rows
        if not rows:
            return None
        keys = tuple(rows[0])
        if any(any(c in str(k) for c in _NEEDS_QUOTES) for k in keys):
            return None
        for r in rows:
            if tuple(r) != keys:
                return None
        cols = []
        for k in keys:
            values = [r[k] for r in rows]
            text = _column_text(values)
            if text is None:
                return None
            cols.append(text)
        header = ",".join(str(k) for k in keys)
        body = "\n".join(",".join(fields) for fields in zip(*cols, strict=True))
        return header + "\n" + body + "\n"


def _column_text(values: list) -> list[str] | None:
    """The fields of one column as pandas writes them, or None for a column pandas would
    type otherwise (mixed types, None, numpy scalars)."""
    kinds = {type(v) for v in values}
    if kinds == {float}:
        arr = np.array(values, dtype=np.float64)
        text = arr.astype(str)
        nan = np.isnan(arr)
        if nan.any():
            text = text.astype(object)
            text[nan] = ""
        return text.tolist()
    if kinds == {int}:
        return [str(v) for v in values]
    if kinds == {bool}:
        return ["True" if v else "False" for v in values]
    return None
