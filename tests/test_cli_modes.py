"""Hydra's run modes given together (``-m --cfg job``): one clear line, exit code 2."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from benchmarks.run import mode_conflict_message

ROOT = Path(__file__).resolve().parent.parent


def test_multirun_with_cfg_is_one_line_exit_2():
    p = subprocess.run([sys.executable, "-m", "benchmarks.run", "-m", "--cfg", "job",
                        "controller=csma"], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("vmsctl: error: --multirun and --cfg given together")
    assert "Traceback" not in p.stderr


def test_mode_conflict_message_names_the_flags():
    assert mode_conflict_message(["--multirun", "-c", "job", "x=1"]).startswith(
        "--multirun and --cfg given together")
    assert mode_conflict_message(["-i", "--run"]).startswith("--info and --run given")
