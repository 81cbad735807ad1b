# Primary config of the vmsctl harness (python -m benchmarks.run [overrides]).
#
# The schema is vmsctl.config.ExperimentConf, registered in Hydra's ConfigStore as
# `config_schema` (benchmarks/__init__.py): a misspelt key or a wrong type is rejected.
# One config group per swept axis; the defaults are the paper's conditions (Section 6) with
# the CSMA law (16). `experiment=table2` sweeps the four laws of Table 1.
defaults:
  - config_schema
  - controller: csma
  - model_error: paper
  - disturbance: paper
  - scenario: paper
  - sim: default
  - plant: aiauv
  - sensing: exact
  - _self_
  - experiment: null

seed: 0
quiet: false  # true: no progress lines on stderr
results:  # each job's row in one Parquet dataset (vmsctl/results_db.py, docs/results-sql.md)
  enabled: true
  dir: ${oc.env:VMSCTL_RESULTS_DIR,results}  # relative: to the command's working dir

hydra:
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  callbacks:
    report:
      # report.html in the sweep dir; first here so that Hydra, which runs the multirun-end
      # callbacks in reverse order, runs it after every other one (their files are in it)
      _target_: benchmarks.sweep.report.ReportCallback
    aggregate:
      # At the end of a multirun: table2.{csv,md,tex}, fig1/fig2/energy figures in the sweep dir.
      _target_: benchmarks.sweep.aggregate.AggregateCallback
      fail_on_diverged: false  # true: diverged/lost runs fail the sweep (exit 1) like failed jobs
    progress:
      # one stderr line per percent of the jobs: runs/min, ETA (benchmarks.sweep.progress)
      _target_: benchmarks.sweep.progress.ProgressCallback
