# The sliding-mode law (14): (13) minus K_s sgn(s).
# Gains K'_p, K'_d, K'_s (scalars times I, or one entry per task) come from the gain set
# selected by `gain_set`; add your own set with
# `+controller.gain_sets.mine={kp:2,kd:5,ks:8} controller.gain_set=mine`; `controller.kp=5` still overrides.
defaults:
  - schema_controller
  - _self_

name: smc
gain_set: paper
gain_sets:
  paper:  # the paper's values (Section 6)
    kp: 3.0
    kd: 3.0
    ks: 5.0
  tuned:  # benchmarks.tune on aiauv, scenario=paper, 30 trials, seed 0: NO feasible trial: the least infeasible one
    # (error 0.56 vs the paper gains' 0.189; (12) paper = 1); provenance: benchmarks/tuned/aiauv-smc/best.yaml
    kp: 2.151
    kd: 14.93
    ks: 2.49
kp: ${.gain_sets.${.gain_set}.kp}
kd: ${.gain_sets.${.gain_set}.kd}
ks: ${.gain_sets.${.gain_set}.ks}
eps: 0.01  # sat_eps of (15)
sv_tol: 0.01  # singular-value cut-off of the weighted pseudo-inverse
