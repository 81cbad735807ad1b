# @package _global_
# How much of Table 2's ordering the singular-value cut-off decides: the four laws under the
# paper's conditions (20 s) at three cut-offs (the paper's 0.01 in the middle).
#   python -m benchmarks.run -m experiment=sv_tol hydra/launcher=warm [hydra.sweep.dir=DIR]
# 12 runs; DIR holds table2.{csv,md,tex} with a controller.sv_tol column and the figures.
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
      controller.sv_tol: 0.005,0.01,0.02
