# @package _global_
# Robustness map: per law, a grid of model-error magnitude e (the controller's M and C scaled
# by 1 + e, the paper's single factor; e = 0.4 is the paper's point) x disturbance magnitude
# (f = value in every component, the paper's f = 1) on the short scenario.
#   python -m benchmarks.run -m experiment=robustness hydra/launcher=warm [hydra.sweep.dir=DIR]
# 4 laws x 5 x 5 = 100 runs of 7 s. At the end DIR holds robustness.{csv,md,tex},
# margins.{csv,md}, heatmap.{png,pdf} (benchmarks/robustness.py). Re-running the same command
# into the same DIR resumes (finished cells are skipped). Other axes: add e.g.
# `controller.sv_tol=0.005,0.01,0.02` (a column of the tables, a panel row of the heatmap).
defaults:
  - override /model_error: paper
  - override /disturbance: paper
  - override /scenario: short
  - override /sim: default
  - override /plant: aiauv
  - override /sensing: exact

model_error:
  coriolis_scale: ${model_error.inertia_scale}  # one factor on M and C, as the paper's
quiet: true

hydra:
  sweeper:
    params:
      controller: standard,hydrodynamic,smc,csma
      model_error.inertia_scale: 1.0,1.2,1.4,1.6,1.8
      disturbance.value: 0.0,0.5,1.0,2.0,4.0
  callbacks:
    aggregate:
      kind: robustness
