# @package _global_
# One cell of the cross-plant claims matrix (benchmarks/cross_plant.py, docs/results.md): the
# four laws of Table 1 on the plant and scenario given on the command line, under the paper's
# model error (40 % in M and C), 1 ms RK4, exact sensing; the disturbance is the one the
# configuration selects (the scenario's f) unless the command line says `disturbance=none`
# (f = 0). The driver sweeps the gain sets as well:
#   python -m benchmarks.run -m experiment=cross_plant plant=uvms scenario=uvms_short \
#       controller.gain_set=uvms,tuned [disturbance=none] [hydra.sweep.dir=DIR]
# At the end DIR holds table2.{csv,md,tex}, the figures and claims.{csv,md} (one group per
# gain set). All cells, and the page: python -m benchmarks.cross_plant [--short].
defaults:
  - override /model_error: paper
  - override /sim: default
  - override /sensing: exact

quiet: true

hydra:
  sweeper:
    params:
      controller: standard,hydrodynamic,smc,csma
