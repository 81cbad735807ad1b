"""SQL over every run: ``python -m benchmarks.results [--dir DIR] "SELECT ... FROM runs ..."``.

Each job of ``benchmarks.run`` writes its metrics and experiment keys as one Parquet file into
``results.dir`` (:mod:`vmsctl.jobs.results_db`; config keys ``results.dir``, default
``$VMSCTL_RESULTS_DIR`` or ``results`` relative to the command's working dir, i.e. beside
Hydra's default ``outputs/`` and ``multirun/``, and ``results.enabled``). This command runs one
DuckDB query over that dataset, the table being ``runs``, and prints the answer as a table
(``--format csv`` or ``markdown`` for other uses). Columns with a dot are quoted in SQL:
``SELECT controller, "scenario.duration", pos_mean_cm FROM runs``. A query DuckDB rejects, or a
dir without a dataset, is one line ``vmsctl: error: ...`` and exit 2. See docs/results-sql.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vmsctl.jobs.results_db import ResultsError, record_row

__all__ = ["record_job", "record_row", "main"]


def record_job(metrics: dict, container: dict, out_dir: Path, only_missing: bool = False):
    """:func:`record_row` for the running Hydra job (``HydraConfig``: its overrides, working
    dir, sweep dir and job number)."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    hc = HydraConfig.get()
    multirun = hc.mode == RunMode.MULTIRUN
    return record_row(metrics, container, list(hc.overrides.task), out_dir,
                      container.get("results"), hc.runtime.cwd,
                      sweep_dir=hc.sweep.dir if multirun else None,
                      job_num=hc.job.num if multirun else None, only_missing=only_missing)


def _print(df, fmt: str) -> None:
    if fmt == "csv":
        sys.stdout.write(df.to_csv(index=False))
        return
    from tabulate import tabulate

    tablefmt = "github" if fmt == "markdown" else "simple"
    shown = df.astype(object).where(df.notna(), None) if len(df) else df  # NULL, not <NA>
    print(tabulate(shown, headers="keys", tablefmt=tablefmt, showindex=False, missingval="NULL"))
    print(f"({len(df)} row{'s' if len(df) != 1 else ''})")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.results",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("sql", help='a DuckDB query over the table runs, e.g. "SELECT controller, '
                   'avg(pos_mean_cm) FROM runs GROUP BY controller"')
    p.add_argument("--dir", default=None, help="the results dataset (default "
                   "$VMSCTL_RESULTS_DIR or ./results)")
    p.add_argument("--format", choices=("table", "csv", "markdown"), default="table")
    a = p.parse_args(argv)
    from vmsctl.jobs.results_db import query

    try:
        df = query(a.sql, a.dir)
    except ResultsError as exc:
        print(f"vmsctl: error: {exc}", file=sys.stderr)
        return 2
    _print(df, a.format)
    return 0


if __name__ == "__main__":
    sys.exit(main())
