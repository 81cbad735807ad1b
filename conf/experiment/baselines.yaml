# @package _global_
# The paper's four laws of Table 1 beside the baselines (docs/baselines.md) under the paper's
# conditions (40 % error in M and C, only linear D known, f = 1, 20 s, steady state after 5 s,
# 1 ms RK4, the same allocation and limits).
#   python -m benchmarks.run -m experiment=baselines [hydra/launcher=warm] [hydra.sweep.dir=DIR]
# At the end, DIR holds table2.{csv,md,tex} and the figures of experiment=table2, and
# baselines.{csv,md,tex} (Table 2's metrics plus per-task RMS, input total variation, time in
# saturation, energy, evaluation time) and error_energy.{png,pdf} (benchmarks.compare).
defaults:
  - override /model_error: paper
  - override /disturbance: paper
  - override /scenario: paper
  - override /sim: default
  - override /plant: aiauv

hydra:
  sweeper:
    params:
      controller: standard,hydrodynamic,smc,csma,sta,gsta,osc,osc_successive,tpik
  callbacks:
    compare:
      _target_: benchmarks.sweep.compare.CompareCallback
