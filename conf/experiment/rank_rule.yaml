# @package _global_
# The continuous rank rules against the paper's hard cut-off: the four laws under the paper's
# model error and f on the short scenario (7 s: it holds the hydrodynamic law's excursion at
# t = 2.5 s) with controller.rank_rule=hard,damped,smooth, all with a 1 kHz zero-order hold
# (sim=sampled): damped/smooth run the numpy reference with central-difference derivatives,
# about 7x slower per evaluation than the compiled hard rule, and the hold evaluates once per
# step instead of at every RK4 stage.
#   python -m benchmarks.run -m experiment=rank_rule hydra/launcher=joblib [hydra.sweep.dir=DIR]
# 12 runs; DIR holds table2.{csv,md,tex} with a controller.rank_rule column and the figures.
defaults:
  - override /model_error: paper
  - override /disturbance: paper
  - override /scenario: short
  - override /sim: sampled
  - override /plant: aiauv
  - override /sensing: exact

quiet: true

hydra:
  sweeper:
    params:
      controller: standard,hydrodynamic,smc,csma
      controller.rank_rule: hard,damped,smooth
