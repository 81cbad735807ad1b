"""The verdict of each run's gain set, for Table 2 and claims.md (issue 26, item 3).

``benchmarks.tune.plant_gains`` records, per plant set (``uvms``, ``space``, ``space_capped``), each
law's verdict in ``benchmarks/plant_gains/<set>.json``: ``feasible`` or ``infeasible: <every
reason>`` (the sliding condition, the reference law's energy and saturation budget, losing
control at f = 0). A table that shows a law's numbers beside the others' without that verdict
compares a set that meets its conditions with one that does not. So:

- Table 2 (``benchmarks.sweep.aggregate.build_table``) has a ``gain_set`` column: the set's
  name, with ``(infeasible)`` where its record says so (:func:`gain_set_label`);
- claims.md (``benchmarks.sweep.claims.write_claims``) lists every infeasible set of the sweep
  with its reasons (:func:`infeasible_lines`).

A set without a record (the AIAUV's published ``paper`` gains, the tuned sets, a user's set)
shows its name alone.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

__all__ = ["RECORD_DIR", "set_verdict", "gain_set_label", "infeasible_lines"]

RECORD_DIR = Path(__file__).resolve().parent.parent / "plant_gains"


@lru_cache(maxsize=64)
def _record(path: str, mtime: float) -> dict:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return {}


def set_verdict(gain_set: str, law: str, record_dir: Path = RECORD_DIR) -> str | None:
    """The recorded verdict of ``law``'s set ``gain_set`` (``feasible`` / ``infeasible: ...``),
    or None where ``benchmarks/plant_gains/<gain_set>.json`` has none."""
    path = Path(record_dir) / f"{gain_set}.json"
    if not gain_set or not path.is_file():
        return None
    rec = _record(str(path), path.stat().st_mtime)
    try:
        return str(rec["laws"][law]["verdict"])
    except (KeyError, TypeError):
        return None


def _set_of(config: dict) -> tuple[str, str]:
    c = config.get("controller") or {}
    return str(c.get("gain_set") or ""), str(c.get("name") or "")


def gain_set_label(config: dict, record_dir: Path = RECORD_DIR) -> str:
    """``<set>`` or ``<set> (infeasible)`` for a job's resolved config."""
    name, law = _set_of(config)
    v = set_verdict(name, law, record_dir)
    return f"{name} (infeasible)" if v is not None and v.startswith("infeasible") else name


def infeasible_lines(jobs, record_dir: Path = RECORD_DIR) -> list[str]:
    """One Markdown bullet per (law, set) of ``jobs`` whose record says infeasible, with the
    recorded reasons; [] where none is."""
    seen, out = set(), []
    for j in jobs:
        name, law = _set_of(j.config)
        if (name, law) in seen:
            continue
        seen.add((name, law))
        v = set_verdict(name, law, record_dir)
        if v is not None and v.startswith("infeasible"):
            out.append(f"- **{law}**, gain set `{name}` "
                       f"(benchmarks/plant_gains/{name}.json): {v}")
    return out
