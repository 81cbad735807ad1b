# @package _global_
# The continuous rank rules against the paper's hard cut-off: the four laws under the paper's
# model error and f on the short scenario (7 s: it holds the hydrodynamic law's excursion at
# t = 2.5 s) with controller.rank_rule=hard,damped,smooth, in the paper's setting (the
# controller evaluated at every RK4 stage, sim=default): every rule runs the compiled fused
# path and callback with analytic rates (vmsctl/kernels/weighted.py), so damped/smooth cost
# about 1.3x the hard rule per simulated second (they ran numpy + central differences at
# ~0.04x real time before, with a 1 kHz hold).
#   python -m benchmarks.run -m experiment=rank_rule hydra/launcher=warm [hydra.sweep.dir=DIR]
# 12 runs; DIR holds table2.{csv,md,tex} with a controller.rank_rule column and the figures.
defaults:
  - override /model_error: paper
  - override /disturbance: paper
  - override /scenario: short
  - override /sim: default
  - override /plant: aiauv
  - override /sensing: exact

quiet: true

hydra:
  sweeper:
    params:
      controller: standard,hydrodynamic,smc,csma
      controller.rank_rule: hard,damped,smooth
