# @package _global_
# Monte Carlo: per law, N seeds of model_error=random (every mass, inertia, COM, buoyancy,
# known damping and actuator gain perturbed, +-40 %; weight and buoyancy +-2 %) with sensing
# noise (1 mm, 1 mrad; 1 mm/s, 1 mrad/s) under the paper's f = 1, on the short scenario.
# The seed drives the model error and the noise (model_error.seed = sensing.seed = seed).
#   python -m benchmarks.run -m experiment=montecarlo hydra/launcher=warm [hydra.sweep.dir=DIR]
# 4 laws x 10 seeds = 40 runs of 7 s (more seeds: seed='range(0,50)'). At the end DIR holds
# montecarlo.{csv,md}, montecarlo_runs.csv, montecarlo.{png,pdf} (benchmarks/robustness.py),
# stats.{csv,md}, pairwise.{csv,md}, stats.{png,pdf} (benchmarks/stats.py, docs/statistics.md)
# and claims.{csv,md} judged on the intervals (benchmarks/claims.py).
defaults:
  - override /model_error: random
  - override /disturbance: paper
  - override /scenario: short
  - override /sim: default
  - override /plant: aiauv
  - override /sensing: noisy

quiet: true

hydra:
  sweeper:
    params:
      controller: standard,hydrodynamic,smc,csma
      seed: range(0,10)
  callbacks:
    aggregate:
      kind: montecarlo
