"""The files of one job: ``metrics.json``, ``timeseries.csv.gz`` and ``frames.npz``, written
atomically (a temporary file in the same dir, then ``os.replace``), so a reader never sees half
a file; ``metrics.json`` is written last, so its presence means the job finished.

Shared by ``python -m benchmarks.run`` (:func:`benchmarks.run.run_job`) and the Python front
door (:func:`vmsctl.run` with ``output_dir=``): both write the same files the same way.
"""

from __future__ import annotations

import gzip
import json
import os
import tempfile
from pathlib import Path

from vmsctl import provenance

__all__ = ["METRIC_KEYS", "RESULT_FILES", "write_atomic", "write_json_atomic",
           "write_timeseries", "write_frames", "remove_stale_temporaries", "failed_metrics",
           "finish_metrics"]

#: The keys docs/outputs.md promises in every metrics.json (``provenance`` is added on top).
METRIC_KEYS = ("controller", "status", "pos_mean_cm", "pos_max_cm", "pos_std_mm", "ori_mean",
               "ori_max", "ori_std", "energy_thrusters", "energy_joints")
#: the files a job writes (their temporaries are ``.NAME.*.tmp``)
RESULT_FILES = ("metrics.json", "timeseries.csv.gz", "frames.npz")


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_FILE_MODE = 0o666 & ~_umask()  # what open() would give; mkstemp's own is 0o600


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same dir and ``os.replace``.

    An existing ``path`` stays intact until the new content is complete and on disk; a write
    that fails removes its temporary file (one killed by SIGKILL leaves a ``.NAME.*.tmp``,
    removed by the next job in that dir)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, _FILE_MODE)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json_atomic(path: Path, obj: dict) -> None:
    """``obj`` as indented JSON (non-finite numbers as null) via :func:`write_atomic`."""
    text = json.dumps(provenance.jsonable(obj), indent=2, allow_nan=False) + "\n"
    write_atomic(path, text.encode("utf-8"))


def write_timeseries(path: Path, series) -> None:
    """``timeseries.csv.gz``: ``series`` (a :class:`vmsctl.sim.timeseries.TimeSeries`, or a
    DataFrame) as ``DataFrame.to_csv(index=False)`` text, gzip-compressed at level 1 (a 20 s
    paper job's 2.5 MB of text: 0.03 s and 1.09 MB, against 0.15 s and 1.01 MB at level 6;
    issue 17)."""
    text = series.to_csv() if hasattr(series, "rows") else series.to_csv(index=False)
    write_atomic(path, gzip.compress(text.encode("utf-8"), compresslevel=1, mtime=0))


def write_frames(path: Path, frames: dict | None) -> None:
    """``frames.npz`` of a run with ``sim.video_fps > 0`` (:mod:`vmsctl.sim.recording`); without
    frames, a stale file of an earlier config is removed."""
    if frames is None:
        path.unlink(missing_ok=True)
        return
    from vmsctl.sim.recording import to_npz_bytes

    write_atomic(path, to_npz_bytes(frames))


def remove_stale_temporaries(out_dir: Path) -> None:
    """Temporary files of an earlier write into ``out_dir`` that was killed."""
    for name in RESULT_FILES:
        for tmp in Path(out_dir).glob(f".{name}.*.tmp"):
            try:
                tmp.unlink()
            except OSError:
                pass


def failed_metrics(container: dict, message: str) -> dict:
    """The metrics of a job that produced no result: NaN for :data:`METRIC_KEYS`, status
    ``failed`` and ``message``."""
    nan = float("nan")
    m = {k: nan for k in METRIC_KEYS}
    m.update(controller=(container.get("controller") or {}).get("name"), status="failed",
             message=message)
    return m


def finish_metrics(metrics: dict, container: dict, overrides: list[str], out_dir: Path | None,
                   wall: float) -> dict:
    """Add what every metrics.json carries on top of the run's metrics (in place; returned):
    ``wall_time`` (where the run set none), ``overrides``, ``output_dir`` and ``provenance``
    (:func:`vmsctl.provenance.collect`)."""
    metrics.setdefault("wall_time", wall)
    metrics["overrides"] = list(overrides)
    metrics["output_dir"] = None if out_dir is None else str(out_dir)
    metrics["provenance"] = provenance.collect(container, container.get("seed"), wall)
    return metrics
