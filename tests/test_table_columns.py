"""Every override that changes the experiment is a table column and a figure label or
subtitle (issue 18, item 2), from job dirs written by hand (no simulation)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import yaml

from benchmarks.gate import regress
from benchmarks.sweep import aggregate as agg
from benchmarks.sweep import figures as figs


def _job(root: Path, num: int, law: str, overrides: list[str], pos: float) -> None:
    d = root / str(num)
    (d / ".hydra").mkdir(parents=True)
    cfg = {"controller": {"name": law}, "model_error": {"name": "paper"},
           "disturbance": {"name": "paper"}, "scenario": {"transient": 0.1}}
    (d / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
    (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
    m = {"controller": law, "status": "ok", "pos_mean_cm": pos, "warnings": []}
    (d / "metrics.json").write_text(json.dumps(m))
    pd.DataFrame({"t": [0.0, 0.1], "ee_pos_err": [0.1, 0.05], "thrust_l1": [1.0, 2.0]}).to_csv(
        d / "timeseries.csv.gz", index=False)


def test_a_shared_task_stack_is_a_column_and_a_subtitle(tmp_path):
    tasks = "scenario.tasks=[ee_position,base_position,joints]"
    for i, law in enumerate(("standard", "csma")):
        _job(tmp_path, i, law, [f"controller={law}", "experiment=table2", tasks, "quiet=true",
                                "scenario=short", "hydra.sweep.dir=x"], 1.0 + i)
    jobs = agg.load_jobs(tmp_path)
    assert agg.experiment_keys(jobs) == ["controller", "scenario.tasks", "scenario"]
    df = agg.build_table(jobs)
    assert list(df.columns[:7]) == ["source", "controller", "equation", "model_error",
                                    "disturbance", "scenario.tasks", "scenario"]
    ours = df[df.source == "vmsctl"]
    assert list(ours["scenario.tasks"]) == ["ee_position, base_position, joints"] * 2
    assert list(ours["scenario"]) == ["short"] * 2
    assert "paper" not in set(df.source)  # scenario=short: the paper's rows are not beside it
    assert figs._common_overrides(jobs) == ("scenario.tasks=ee_position, base_position, joints, "
                                           "scenario=short")
    md = agg._markdown(df)
    assert "scenario.tasks" in md.splitlines()[0]
    # the gate keys rows on these columns: a table of another stack does not match the baseline
    other = df.copy()
    other.loc[other.source == "vmsctl", "scenario.tasks"] = "ee_pose, base_pose, joints"
    rep = regress.compare(df, other, metrics=["pos_mean_cm"])
    assert rep.exit_code == 1 and any(c.kind == "missing" for c in rep.rows)


def test_a_swept_stack_labels_the_lines(tmp_path):
    stacks = ("[ee_pose,base_pose,joints]", "[ee_position,base_position,joints]")
    for i, st in enumerate(stacks):
        _job(tmp_path, i, "csma", ["controller=csma", f"scenario.tasks={st}"], 1.0 + i)
    jobs = agg.load_jobs(tmp_path)
    labels = figs._labels(jobs)
    assert sorted(labels.values()) == [
        "csma (scenario.tasks=ee_pose, base_pose, joints)",
        "csma (scenario.tasks=ee_position, base_position, joints)"]
    df = agg.build_table(jobs)
    assert list(df[df.source == "vmsctl"]["scenario.tasks"]) == [
        "ee_pose, base_pose, joints", "ee_position, base_position, joints"]
    assert figs._common_overrides(jobs) == ""
