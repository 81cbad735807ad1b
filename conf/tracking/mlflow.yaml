# @package _global_
# +tracking=mlflow: log each job to MLflow, one MLflow run per job, the sweep as the experiment
# (benchmarks.tracking.MlflowCallback; docs/tracking.md; needs the extra: pip install -e '.[track]').
#   python -m benchmarks.run -m experiment=table2 +tracking=mlflow tracking.uri=http://127.0.0.1:5000
tracking:
  backend: mlflow
  uri: null  # null: sqlite:///<working dir>/mlflow.db (artifacts in mlartifacts/ beside it)
  experiment: null  # null: the sweep dir (a multirun), vmsctl (a single run)
  timeout_s: 10  # per HTTP request (MLFLOW_HTTP_REQUEST_TIMEOUT, unless set)
  retries: 0  # HTTP retries (MLFLOW_HTTP_REQUEST_MAX_RETRIES, unless set)
  artifacts: true  # metrics.json, timeseries.csv.gz, .hydra/*.yaml, figures and videos

hydra:
  callbacks:
    tracking:
      _target_: benchmarks.sweep.tracking.MlflowCallback
