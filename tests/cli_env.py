"""The warnings the CLIs under test may show, named (issue 27 item 7).

The CLI tests run ``python -m benchmarks.*`` in subprocesses. They do not hide warnings
(formerly ``PYTHONWARNINGS=ignore``): :func:`warnings_env` sets ``PYTHONWARNINGS`` so that every
warning is an error, except the ones in :data:`ACCEPTED`, each named by its category and the
start of its message, the same list as ``filterwarnings`` in pyproject.toml's pytest config
(tests/test_warnings_config.py keeps the two equal).
"""

from __future__ import annotations

#: (action, message start, category): the warnings the project accepts, and why
ACCEPTED: tuple[tuple[str, str, str], ...] = (
    # MLflow 3.18's SQL tracking store (a SQLite URI: +tracking=mlflow, vmsctl.run) uses a
    # SQLAlchemy loader strategy SQLAlchemy 2.1 deprecates (an SADeprecationWarning); MLflow's
    # own code, not ours
    ("ignore", "The ``noload`` loader strategy is deprecated", "DeprecationWarning"),
)


def pythonwarnings() -> str:
    """``PYTHONWARNINGS``'s value: ``error`` and one ``ignore:<message>:<category>`` per
    accepted warning (the message as Python's -W option reads it: a literal prefix)."""
    return ",".join(["error", *(f"{a}:{m}:{c}" for a, m, c in ACCEPTED)])


def warnings_env(env: dict) -> dict:
    """``env`` with ``PYTHONWARNINGS`` (:func:`pythonwarnings`) and ``MPLBACKEND=Agg``."""
    return dict(env, PYTHONWARNINGS=pythonwarnings(), MPLBACKEND="Agg")
