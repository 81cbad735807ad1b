"""All runs in one SQL table: one Parquet file per job in a results dataset (``results.dir``).

Every job of ``python -m benchmarks.run`` (single run or multirun, any launcher) writes one
row, its metrics and its experiment keys, as one Parquet file into ``results.dir``
(:func:`write_run`); :func:`results` reads every file back as one pandas DataFrame, and
:func:`query` answers SQL over them with DuckDB, the table being ``runs``::

    SELECT * FROM read_parquet('<dir>/*.parquet', union_by_name = true)

(`DuckDB: reading multiple files <https://duckdb.org/docs/data/multiple_files/overview>`_:
``union_by_name`` matches columns by name, so files with other columns, e.g. of a sweep over
other keys, still form one table, the missing cells NULL).

**Concurrent writers.** Each job writes its own file, named after its job dir
(:func:`run_file_name`: sha256 of the absolute job dir), first to a temporary file in the same
dir, then ``os.replace`` onto the final name (atomic on POSIX file systems). Jobs of one sweep
or of several sweeps, launched by joblib, Slurm or by hand, therefore never write the same file,
and a reader sees each file whole or not at all: no row is lost or half written. A job run
again into the same job dir (a re-run of a sweep) replaces its own row, so the dataset mirrors
the job dirs. Temporary files (``.*.tmp``) never match ``*.parquet``.

**Columns** (:func:`run_row`): ``run_id`` (the file's stem), ``job_dir``, ``sweep_dir`` (NULL
for a single run), ``job_num``, ``timestamp`` (ISO 8601, UTC), ``host``, the experiment keys
``plant, controller, gain_set, model_error, disturbance, scenario, sensing, seed`` (the config
groups' names), one column per override of the command line or the sweep named by its dotted
key (``"scenario.duration"``, ``"model_error.inertia_scale"``: quote them in SQL) holding the
resolved value, ``overrides`` (the overrides, space-separated), every scalar of metrics.json
(numbers as DOUBLE, so rows of failed jobs, whose metrics are NULL, keep the type), ``warnings``
(a list of strings), nested metrics as JSON text, the provenance's ``config_sha256,
code_sha256, mjcf_sha256, git_commit, git_dirty`` and ``config`` (the resolved config as JSON:
``json_extract(config, '$.controller.kp')``).

The rows are written with DuckDB (``COPY ... TO ... (FORMAT parquet)``), which a job imports
without pandas; :func:`results` needs pandas (a core dependency).
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import platform
import sys
import tempfile
import threading
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

__all__ = ["DEFAULT_DIR", "DIR_ENV", "default_dir", "record_row", "run_file_name", "run_row",
           "write_run", "connect", "query", "results", "ResultsError"]

#: ``results.dir`` where neither the config nor :data:`DIR_ENV` names one (relative: to the
#: command's working dir, beside Hydra's ``outputs/`` and ``multirun/``)
DEFAULT_DIR = "results"
#: environment variable read by ``conf/config.yaml``'s ``results.dir`` and by :func:`default_dir`
DIR_ENV = "VMSCTL_RESULTS_DIR"

#: the experiment keys every row has: column -> dotted key of the resolved config
_KEY_COLUMNS = {"plant": "plant.name", "controller": "controller.name",
                "gain_set": "controller.gain_set", "model_error": "model_error.name",
                "disturbance": "disturbance.name", "scenario": "scenario.name",
                "sensing": "sensing.name", "seed": "seed"}
#: override keys that are no experiment key (output, console, resume, the results switch)
_NOT_KEYS = ("hydra", "quiet", "resume", "results", "experiment")
#: metrics.json keys not copied as columns (the provenance's parts are columns of their own)
_SKIP_METRICS = ("provenance", "overrides", "output_dir")


class ResultsError(ValueError):
    """A results dataset that is missing or cannot be read, or a query DuckDB rejects."""


def default_dir() -> Path:
    """``$VMSCTL_RESULTS_DIR`` or ``results`` (relative to the working dir)."""
    return Path(os.environ.get(DIR_ENV) or DEFAULT_DIR)


def run_file_name(job_dir: str | Path) -> str:
    """The dataset file of the job in ``job_dir``: ``<sha256 of its absolute path, 20 hex>.parquet``
    (one per job dir: unique across jobs and sweeps, the same when a job is run again)."""
    key = str(Path(job_dir).resolve()).encode("utf-8")
    return hashlib.sha256(key).hexdigest()[:20] + ".parquet"


def _select(d: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        if not isinstance(d, Mapping) or part not in d:
            return None
        d = d[part]
    return d


def _cell(value: Any) -> tuple[str, Any]:
    """``(DuckDB type, value)`` of one cell: numbers DOUBLE, bools BOOLEAN, strings VARCHAR,
    a list of strings VARCHAR[], anything else its JSON text (non-finite floats NULL)."""
    if value is None:
        return "DOUBLE", None
    if isinstance(value, bool):
        return "BOOLEAN", value
    if isinstance(value, int | float):
        v = float(value)
        return "DOUBLE", v if math.isfinite(v) else None
    if isinstance(value, str):
        return "VARCHAR", value
    if isinstance(value, list | tuple) and all(isinstance(v, str) for v in value):
        return "VARCHAR[]", list(value)
    from vmsctl.provenance import canonical_json

    return "VARCHAR", canonical_json(value)


def _override_keys(overrides: Iterable[str]) -> list[str]:
    keys = []
    for tok in overrides:
        key, sep, _ = str(tok).partition("=")
        key = key.lstrip("+~")
        if sep and key.split(".")[0].split("/")[0] not in _NOT_KEYS and key not in keys:
            keys.append(key)
    return keys


def _key_value(config: Mapping, key: str) -> Any:
    """The resolved value of an override key: a config group (``controller=csma``) by its name."""
    value = _select(config, key)
    if isinstance(value, Mapping):
        return value.get("name", value)
    return value


def run_row(metrics: Mapping, config: Mapping, overrides: Iterable[str], job_dir: str | Path,
            sweep_dir: str | Path | None = None, job_num: int | None = None
            ) -> dict[str, tuple[str, Any]]:
    """The row of one job: column -> ``(DuckDB type, value)`` (see the module docstring)."""
    overrides = [str(o) for o in overrides]
    prov = metrics.get("provenance") or {}
    git = prov.get("git") or {}
    row: dict[str, tuple[str, Any]] = {
        "run_id": ("VARCHAR", run_file_name(job_dir).removesuffix(".parquet")),
        "job_dir": ("VARCHAR", str(Path(job_dir).resolve())),
        "sweep_dir": ("VARCHAR", None if sweep_dir is None else str(Path(sweep_dir).resolve())),
        "job_num": ("BIGINT", None if job_num is None else int(job_num)),
        "timestamp": ("VARCHAR", prov.get("timestamp")),
        "host": ("VARCHAR", platform.node()),
    }
    for col, key in _KEY_COLUMNS.items():
        val = _select(config, key)
        if col == "seed":
            row[col] = ("BIGINT", None if val is None else int(val))
        else:
            row[col] = ("VARCHAR", None if val is None else str(val))
    for key in _override_keys(overrides):
        if key not in row:
            row[key] = _cell(_key_value(config, key))
    row["overrides"] = ("VARCHAR", " ".join(overrides))
    for key, value in metrics.items():
        if key not in _SKIP_METRICS and key not in row:
            row[key] = _cell(value)
    if "warnings" in row:
        row["warnings"] = ("VARCHAR[]", [str(w) for w in metrics.get("warnings") or ()])
    for key in ("config_sha256", "code_sha256", "mjcf_sha256"):
        row[key] = ("VARCHAR", prov.get(key))
    row["git_commit"] = ("VARCHAR", git.get("commit"))
    row["git_dirty"] = ("BOOLEAN", git.get("dirty"))
    from vmsctl.provenance import canonical_json

    row["config"] = ("VARCHAR", canonical_json(config))
    return row


def _ident(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


def _literal(text: str) -> str:
    return "'" + text.replace("'", "''") + "'"


@functools.lru_cache(maxsize=1)
def _writer_for(pid: int):
    """One in-memory DuckDB connection per process for the rows it writes (a new connection
    per row costs more than the row's COPY). Keyed by the process id, so a forked child opens
    its own."""
    import duckdb

    return duckdb.connect(":memory:"), threading.Lock()


def write_run(directory: str | Path, row: Mapping[str, tuple[str, Any]]) -> Path:
    """Write ``row`` (:func:`run_row`) as ``directory/<run_id>.parquet``, atomically: DuckDB
    writes a temporary file in ``directory``, ``os.replace`` moves it onto the final name.
    Returns the file written."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    final = directory / f"{row['run_id'][1]}.parquet"
    fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=directory)
    os.close(fd)
    cols = ", ".join(f"CAST(? AS {typ}) AS {_ident(name)}" for name, (typ, _) in row.items())
    try:
        con, lock = _writer_for(os.getpid())
        with lock:
            con.execute(f"COPY (SELECT {cols}) TO {_literal(tmp)} (FORMAT parquet)",
                        [value for _, value in row.values()])
        os.replace(tmp, final)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return final


def _files_glob(directory: Path) -> str:
    return str(directory / "*.parquet")


def connect(directory: str | Path | None = None):
    """A DuckDB connection with the view ``runs`` over ``directory`` (default
    :func:`default_dir`). Raises ResultsError where it is no dir or holds no ``*.parquet``."""
    import duckdb

    directory = Path(directory) if directory is not None else default_dir()
    if not directory.is_dir():
        raise ResultsError(f"results.dir={directory} is not a directory: expected a results "
                           "dataset (the dir a run's results.dir names; default ./results)")
    if not any(directory.glob("*.parquet")):
        raise ResultsError(f"results.dir={directory} holds no *.parquet file: expected the "
                           "rows jobs write there (results.enabled=true)")
    con = duckdb.connect(":memory:")
    con.execute(f"CREATE VIEW runs AS SELECT * FROM read_parquet("
                f"{_literal(_files_glob(directory))}, union_by_name = true)")
    return con


def query(sql: str, directory: str | Path | None = None):
    """The answer to ``sql`` (``runs`` is the table) as a pandas DataFrame; ResultsError with
    DuckDB's message on one line for a query it rejects."""
    import duckdb

    con = connect(directory)
    try:
        return con.execute(sql).df()
    except duckdb.Error as exc:
        text = "; ".join(p.strip() for p in str(exc).splitlines() if p.strip())
        raise ResultsError(f"{type(exc).__name__}: {text}") from None
    finally:
        con.close()


def results(directory: str | Path | None = None):
    """Every run in the results dataset ``directory`` (default ``$VMSCTL_RESULTS_DIR`` or
    ``./results``) as a pandas DataFrame, one row per job, ordered by timestamp. An existing
    dir without rows gives an empty DataFrame; a missing dir raises ResultsError."""
    directory = Path(directory) if directory is not None else default_dir()
    if directory.is_dir() and not any(directory.glob("*.parquet")):
        import pandas as pd

        return pd.DataFrame()
    return query("SELECT * FROM runs ORDER BY timestamp, job_dir", directory)


def _warn(metrics: dict, message: str) -> None:
    """``message`` as a warning of the run (its metrics) and on stderr: never silent."""
    warnings = metrics.get("warnings")
    if not isinstance(warnings, list):
        warnings = metrics["warnings"] = list(warnings or ())
    warnings.append(message)
    print(f"vmsctl: warning: {message}", file=sys.stderr, flush=True)


def record_row(metrics: dict, container: dict, overrides: list[str], out_dir: Path,
               results: dict | None, base: str | Path, sweep_dir: str | Path | None = None,
               job_num: int | None = None, only_missing: bool = False) -> Path | None:
    """Write the job's row (:func:`vmsctl.jobs.results_db.run_row`) into ``results["dir"]``
    (relative: to ``base``) unless ``results["enabled"]`` is false. A write that fails is a
    warning appended to ``metrics["warnings"]`` (the job's result stands). ``only_missing``:
    write only where the job has no row yet (a resumed job). Returns the file or None."""
    results = results if isinstance(results, dict) else {}
    if results.get("enabled", True) is False:
        return None
    named = results.get("dir")
    if not isinstance(named, str) or not named or "${" in named:  # unresolved (invalid config)
        named = str(default_dir())
    rdir = Path(named).expanduser()
    if not rdir.is_absolute():
        rdir = Path(base) / rdir
    if only_missing and (rdir / run_file_name(out_dir)).is_file():
        return None
    try:
        row = run_row(metrics, container, overrides, out_dir, sweep_dir, job_num)
        return write_run(rdir, row)
    except Exception as exc:  # noqa: BLE001 - the job's own files are what counts
        _warn(metrics, f"results: the row of {out_dir} was not written to {rdir} "
                       f"({type(exc).__name__}: {exc})")
        return None
