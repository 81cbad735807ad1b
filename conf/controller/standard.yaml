# The standard law (12): Garofalo & Ott (2020) extended to VMS.
# Gains K'_p, K'_d, K'_s (scalars times I, or one entry per task) come from the gain set
# selected by `gain_set`; add your own set with
# `+controller.gain_sets.mine={kp:2,kd:5,ks:8} controller.gain_set=mine`; `controller.kp=5` still overrides.
defaults:
  - schema_controller
  - _self_

name: standard
gain_set: paper
gain_sets:
  paper:  # the paper's values (Section 6)
    kp: 1.2
    kd: 200.0
    ks: 0.0
  tuned:  # benchmarks.tune on aiauv, scenario=paper, 30 trials, seed 0: feasible
    # (error 0.254 vs the paper gains' 1; (12) paper = 1); provenance: benchmarks/tuned/aiauv-standard/best.yaml
    kp: 2.883
    kd: 374.1
    ks: 0.0
kp: ${.gain_sets.${.gain_set}.kp}
kd: ${.gain_sets.${.gain_set}.kd}
ks: ${.gain_sets.${.gain_set}.ks}
eps: 0.01  # sat_eps of (15)
sv_tol: 0.01  # singular-value cut-off of the weighted pseudo-inverse
