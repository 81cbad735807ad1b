# @package _global_
# The paper's Table 2: the four laws of Table 1 under the paper's conditions (40 % error in M
# and C, f = 1, 20 s, steady state after 5 s, 1 ms RK4).
#   python -m benchmarks.run -m experiment=table2 [hydra.sweep.dir=DIR]
# At the end, DIR holds table2.{csv,md,tex}, fig1.{png,pdf}, fig2.{png,pdf}, energy.png and
# claims.{csv,md} (the paper's claims checked, benchmarks/claims.py, docs/claims.md).
defaults:
  - override /model_error: paper
  - override /disturbance: paper
  - override /scenario: paper
  - override /sim: default
  - override /plant: aiauv

hydra:
  sweeper:
    params:
      controller: standard,hydrodynamic,smc,csma
