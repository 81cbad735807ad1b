# @package _global_
# The continuous rank rules against the paper's hard cut-off: the four laws under the paper's
# conditions (20 s) with controller.rank_rule=hard,damped,smooth. damped/smooth run the numpy
# reference with central-difference derivatives (about 10x slower than hard).
#   python -m benchmarks.run -m experiment=rank_rule hydra/launcher=joblib [hydra.sweep.dir=DIR]
# 12 runs; DIR holds table2.{csv,md,tex} with a controller.rank_rule column and the figures.
defaults:
  - override /model_error: paper
  - override /disturbance: paper
  - override /scenario: paper
  - override /sim: default
  - override /plant: aiauv
  - override /sensing: exact

quiet: true

hydra:
  sweeper:
    params:
      controller: standard,hydrodynamic,smc,csma
      controller.rank_rule: hard,damped,smooth
